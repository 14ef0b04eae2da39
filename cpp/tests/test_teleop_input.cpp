// Operator input: the input-log reader and writer (docs/design.md §14) and the Linux joystick / evdev
// decoders with the gamepad map.
#include <gtest/gtest.h>

#include <sstream>

#include "serpentine/teleop/gamepad.hpp"
#include "serpentine/teleop/input_log.hpp"

using namespace serpentine::teleop;

namespace {

/// The error a bad line gets, as the reader's second line (the first is good).
InputLogError refusal(const std::string& line) {
  InputLogReader reader("log");
  reader.read_line(R"({"t": 0, "yaw": 0, "pitch": 0, "feed": 0, "enable": false})");
  try {
    reader.read_line(line);
  } catch (const InputLogError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << line;
  return InputLogError("", 0, "");
}

}  // namespace

TEST(InputLog, ReadsTheDesignsLine) {
  InputLogReader reader;
  const Command c = reader.read_line(R"({"t": 0.05, "yaw": -0.5, "pitch": 1, "feed": 0.25, "enable": true})");
  EXPECT_EQ(c.t, 0.05);
  EXPECT_EQ(c.yaw, -0.5);
  EXPECT_EQ(c.pitch, 1.0);
  EXPECT_EQ(c.feed, 0.25);
  EXPECT_TRUE(c.enable);
  EXPECT_FALSE(c.quick_stop);
  EXPECT_FALSE(c.aim);
  const Command b = reader.read_line(
      R"({"t": 0.1, "yaw": 0, "pitch": 0, "feed": 0, "enable": true, "aim": true, "quick_stop": false})");
  EXPECT_TRUE(b.aim);
  EXPECT_FALSE(b.quick_stop);
  EXPECT_EQ(reader.line(), 2);
}

TEST(InputLog, WriterRoundTripsExactly) {
  Command c;
  c.t = 12.345678901234567;
  c.yaw = 1.0 / 3.0;
  c.pitch = -0.1;
  c.feed = 1e-17;
  c.enable = true;
  c.aim = true;
  const std::string line = input_log_line(c);
  EXPECT_EQ(line.find("quick_stop"), std::string::npos) << line;  // only pressed buttons
  InputLogReader reader;
  const Command back = reader.read_line(line);
  EXPECT_EQ(back.t, c.t);
  EXPECT_EQ(back.yaw, c.yaw);
  EXPECT_EQ(back.pitch, c.pitch);
  EXPECT_EQ(back.feed, c.feed);
  EXPECT_EQ(back.enable, c.enable);
  EXPECT_EQ(back.aim, c.aim);
  EXPECT_EQ(back.quick_stop, c.quick_stop);
}

TEST(InputLog, EveryBadLineIsRefusedWithLineKeyAndWhatIsAllowed) {
  struct Case {
    std::string line, key, words;
  };
  const Case cases[] = {
      {R"({"t": 1, "yaw": 1.5, "pitch": 0, "feed": 0, "enable": true})", "yaw",
       "expected a number in [-1, 1]"},
      {R"({"t": 1, "yaw": 0, "pitch": "up", "feed": 0, "enable": true})", "pitch",
       "\"up\": expected a number"},
      {R"({"t": 1, "yaw": 0, "pitch": 0, "feed": -1.01, "enable": true})", "feed", "[-1, 1]"},
      {R"({"t": 1, "yaw": 0, "pitch": 0, "feed": 0})", "enable", "is missing: expected true or false"},
      {R"({"t": 1, "yaw": 0, "pitch": 0, "feed": 0, "enable": 1})", "enable", "expected true or false"},
      {R"({"yaw": 0, "pitch": 0, "feed": 0, "enable": true})", "t", "is missing"},
      {R"({"t": -1, "yaw": 0, "pitch": 0, "feed": 0, "enable": true})", "t", "goes back: expected t >= 0"},
      {R"({"t": 1, "yaw": 0, "pitch": 0, "feed": 0, "enable": true, "speed": 2})", "speed",
       "not an input-log key: expected one of t, yaw, pitch, feed, enable, quick_stop, aim"},
      {R"({"t": 1, "yaw": 0, "yaw": 0.5, "pitch": 0, "feed": 0, "enable": true})", "yaw", "appears twice"},
      {R"({"t": 1, "yaw": 0, "pitch": 0, "feed": 0, "enable": true, "aim": "yes"})", "aim", "true or false"},
      {R"([1, 2])", "", "expected one JSON object"},
      {R"({"t": 1, "yaw": 0,)", "", "not JSON"},
      {"", "", "not JSON"},
  };
  for (const Case& c : cases) {
    const InputLogError e = refusal(c.line);
    EXPECT_EQ(e.line(), 2) << c.line;
    EXPECT_EQ(e.key(), c.key) << c.line;
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("log line 2: ", 0), 0u) << what;
    EXPECT_NE(what.find(c.words), std::string::npos) << what;
    if (!c.key.empty()) {
      EXPECT_NE(what.find("key \"" + c.key + "\""), std::string::npos) << what;
    }
  }
}

TEST(InputLog, ReadsAWholeLogAndNamesTheBadLine) {
  std::istringstream good(
      "{\"t\": 0, \"yaw\": 0, \"pitch\": 0, \"feed\": 1, \"enable\": true}\r\n"
      "{\"t\": 0.05, \"yaw\": 0, \"pitch\": 0, \"feed\": 1, \"enable\": true}\n");
  EXPECT_EQ(read_input_log(good).size(), 2u);
  std::istringstream bad(
      "{\"t\": 0, \"yaw\": 0, \"pitch\": 0, \"feed\": 1, \"enable\": true}\n"
      "{\"t\": 0.05, \"yaw\": 0, \"pitch\": 0, \"feed\": 1, \"enable\": true}\n"
      "{\"t\": 0.1, \"yaw\": 0, \"pitch\": 0, \"feed\": 2, \"enable\": true}\n");
  try {
    read_input_log(bad, "session.jsonl");
    FAIL() << "accepted";
  } catch (const InputLogError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("session.jsonl line 3: key \"feed\""), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(read_input_log_file("/nonexistent/input.jsonl"), InputLogError);
}

TEST(Joystick, DecodesTheKernelsRecords) {
  // struct js_event {__u32 time; __s16 value; __u8 type; __u8 number;} on a little-endian host.
  const std::uint8_t js[8] = {0x10, 0x27, 0x00, 0x00, 0x01, 0x80, 0x02, 0x04};
  const JsEvent e = decode_js_event(js);
  EXPECT_EQ(e.time_ms, 10000u);
  EXPECT_EQ(e.value, -32767);
  EXPECT_EQ(e.type, js_axis);
  EXPECT_EQ(e.number, 4);
  std::uint8_t back[8];
  encode_js_event(e, back);
  EXPECT_EQ(std::memcmp(back, js, 8), 0);
  // struct input_event {struct timeval time; __u16 type; __u16 code; __s32 value;}: 24 bytes.
  std::uint8_t ev[24] = {};
  ev[0] = 5;                                                   // sec
  ev[8] = 0x20, ev[9] = 0x4e;                                  // usec 20000
  ev[16] = 0x03;                                               // EV_ABS
  ev[18] = 0x01;                                               // ABS_Y
  ev[20] = 0x00, ev[21] = 0x80, ev[22] = 0xff, ev[23] = 0xff;  // -32768
  const InputEvent i = decode_input_event(ev);
  EXPECT_EQ(i.sec, 5);
  EXPECT_EQ(i.usec, 20000);
  EXPECT_EQ(i.type, ev_abs);
  EXPECT_EQ(i.code, 1);
  EXPECT_EQ(i.value, -32768);
}

TEST(Joystick, TheDefaultMapFliesTheArm) {
  GamepadState pad(GamepadMap::xbox_js());
  Command c = pad.command(0.0);
  EXPECT_EQ(c.yaw, 0.0);  // centred sticks read 0 (inside the dead zone)
  EXPECT_EQ(c.feed, 0.0);
  EXPECT_FALSE(c.enable);
  std::uint8_t bytes[4 * 8];
  encode_js_event({0, 1, js_button | js_init, 5}, bytes);       // RB held: enable
  encode_js_event({1, -32767, js_axis, 4}, bytes + 8);          // right stick full up: advance
  encode_js_event({2, 32767, js_axis, 0}, bytes + 16);          // left stick full right
  encode_js_event({3, -32767, js_axis, 1}, bytes + 24);         // left stick full up
  EXPECT_EQ(pad.apply_js_bytes(bytes, sizeof bytes - 3), 24u);  // a partial record waits
  pad.apply_js_bytes(bytes + 24, 8);
  c = pad.command(1.5);
  EXPECT_EQ(c.t, 1.5);
  EXPECT_TRUE(c.enable);
  EXPECT_NEAR(c.feed, 1.0, 1e-4);
  EXPECT_NEAR(c.yaw, -1.0, 1e-4);   // right: the planner's yaw < 0
  EXPECT_NEAR(c.pitch, 1.0, 1e-4);  // up
  encode_js_event({4, 0, js_button, 5}, bytes);
  pad.apply_js_bytes(bytes, 8);
  EXPECT_FALSE(pad.command(2).enable);
}

TEST(Joystick, EvdevDefaultMapAndAutorepeat) {
  GamepadState pad(GamepadMap::xbox_evdev());
  pad.apply(InputEvent{0, 0, ev_key, 0x137, 1});     // BTN_TR down
  pad.apply(InputEvent{0, 0, ev_key, 0x137, 2});     // autorepeat: still down
  pad.apply(InputEvent{0, 0, ev_abs, 0x04, 32767});  // right stick down: retract
  pad.apply(InputEvent{0, 0, ev_key, 0x136, 1});     // LB: aim
  pad.apply(InputEvent{0, 0, ev_syn, 0, 0});
  const Command c = pad.command(0);
  EXPECT_TRUE(c.enable);
  EXPECT_TRUE(c.aim);
  EXPECT_NEAR(c.feed, -1.0, 1e-9);
  pad.apply(InputEvent{0, 0, ev_key, 0x131, 1});  // B: quick stop
  EXPECT_TRUE(pad.command(0).quick_stop);
}

TEST(Joystick, DeadZoneIsContinuous) {
  const AxisBinding b{0, false, -100, 100};
  EXPECT_EQ(deflection(b, 9, 0.1), 0.0);
  EXPECT_EQ(deflection(b, -10, 0.1), 0.0);
  EXPECT_NEAR(deflection(b, 10.0001, 0.1), 0.0, 1e-5);
  EXPECT_NEAR(deflection(b, 55, 0.1), 0.5, 1e-12);
  EXPECT_NEAR(deflection(b, -100, 0.1), -1.0, 1e-12);
  EXPECT_NEAR(deflection(b, 500, 0.1), 1.0, 1e-12);  // beyond the range: clamped
  const AxisBinding trigger{2, false, 0, 255};       // a trigger: 0 .. 255
  EXPECT_NEAR(deflection(trigger, 255, 0.0), 1.0, 1e-12);
  EXPECT_NEAR(deflection(trigger, 0, 0.0), -1.0, 1e-12);
}
