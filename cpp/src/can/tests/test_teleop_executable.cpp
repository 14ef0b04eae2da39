// The parts of serpentine-can teleop around the controller: the input sources (an input log on
// the replay clock, a pipe, a gamepad through a FIFO standing in for /dev/input/js0), the
// record, and the history of a manual session (rows in and out as waypoints pass, retract's plan
// from them).

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>

#include "cli.hpp"
#include "heap_counter.hpp"
#include "history.hpp"
#include "serpentine/canopen/plan_set_points.hpp"
#include "serpentine/teleop/input_log.hpp"
#include "serpentine/teleop/replay.hpp"
#include "teleop_history.hpp"
#include "teleop_input.hpp"
#include "teleop_loop.hpp"
#include "timing.hpp"

using namespace serpentine;
using namespace serpentine::can;

namespace {

std::string temp_path(const std::string& name) {
  const char* dir = std::getenv("TMPDIR");
  std::string path =
      std::string(dir ? dir : "/tmp") + "/serpentine_teleop_" + std::to_string(getpid()) + "_" + name;
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((path + suffix).c_str());
  return path;
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// Waits (up to 2 s) until `input` gives a state other than none_yet / the one it had.
TeleopInput::State wait_state(TeleopInput& input, TeleopInput::State unlike, teleop::Command& c) {
  double now = 0;
  TeleopInput::State s = unlike;
  for (int i = 0; i < 400 && s == unlike; ++i) {
    s = input.sample(0, monotonic_ns(), now, c);
    if (s == unlike) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return s;
}

}  // namespace

TEST(TeleopInput, ALogIsFlownOnTheReplayClockPeriodForPeriod) {
  const std::string path = temp_path("log.jsonl");
  write_text(path,
             "{\"t\": 10.0, \"yaw\": 0, \"pitch\": 0, \"feed\": 1, \"enable\": true}\n"
             "{\"t\": 10.07, \"yaw\": 0.5, \"pitch\": 0, \"feed\": 1, \"enable\": true}\n"
             "{\"t\": 10.3, \"yaw\": 0, \"pitch\": 0, \"feed\": 0, \"enable\": false}\n");
  std::string error;
  auto input = TeleopInput::open(path, nullptr, 0.05, error);
  ASSERT_TRUE(input) << error;
  EXPECT_FALSE(input->live());
  // The same periods as teleop::replay: an executor-free check of what each period is given.
  const std::vector<teleop::Command> log = teleop::read_input_log_file(path);
  const long periods = teleop::replay_periods(log, 0.05);
  std::size_t i = 0;
  for (long k = 0; k < periods; ++k) {
    const double expected_now = teleop::period_start(10.0, k, 0.05);
    while (i + 1 < log.size() && log[i + 1].t <= expected_now + teleop::replay_slack * 0.05) ++i;
    double now = 0;
    teleop::Command c;
    ASSERT_EQ(input->sample(k, 0, now, c), TeleopInput::State::fresh) << k;
    EXPECT_EQ(now, expected_now);
    EXPECT_EQ(c.t, log[i].t) << k;
  }
  double now = 0;
  teleop::Command c;
  EXPECT_EQ(input->sample(periods, 0, now, c), TeleopInput::State::ended);
  // A bad log is refused with its line and key.
  write_text(path, "{\"t\": 0, \"yaw\": 2, \"pitch\": 0, \"feed\": 0, \"enable\": true}\n");
  EXPECT_FALSE(TeleopInput::open(path, nullptr, 0.05, error));
  EXPECT_NE(error.find("line 1: key \"yaw\""), std::string::npos) << error;
  EXPECT_FALSE(TeleopInput::open(temp_path("missing.jsonl"), nullptr, 0.05, error));
  EXPECT_NE(error.find("expected FILE.jsonl, -"), std::string::npos) << error;
}

TEST(TeleopInput, APipeGivesItsLinesAsTheyComeAndIsGoneWhenClosed) {
  const std::string path = temp_path("fifo");
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  int writer = -1;
  std::thread w([&] { writer = ::open(path.c_str(), O_WRONLY); });
  std::string error;
  auto input = TeleopInput::open(path, nullptr, 0.05, error);
  w.join();  // the reader's open blocks until a writer opens
  ASSERT_TRUE(input) << error;
  ASSERT_GE(writer, 0);
  EXPECT_EQ(input->kind(), TeleopInput::Kind::pipe);
  input->start(monotonic_ns());
  teleop::Command c;
  EXPECT_EQ(wait_state(*input, TeleopInput::State::fresh, c), TeleopInput::State::none_yet);
  const std::string line = "{\"t\": 99, \"yaw\": 0, \"pitch\": 0.25, \"feed\": 1, \"enable\": true}\n";
  ASSERT_EQ(::write(writer, line.data(), line.size()), static_cast<ssize_t>(line.size()));
  ASSERT_EQ(wait_state(*input, TeleopInput::State::none_yet, c), TeleopInput::State::fresh);
  EXPECT_EQ(c.pitch, 0.25);
  EXPECT_TRUE(c.enable);
  EXPECT_LT(c.t, 5.0);  // stamped with its arrival on the session clock, not the writer's t
  ::close(writer);
  ASSERT_EQ(wait_state(*input, TeleopInput::State::fresh, c), TeleopInput::State::gone);
  EXPECT_NE(std::string(input->why()).find("the pipe was closed"), std::string::npos) << input->why();
  input->stop();
  std::remove(path.c_str());
}

TEST(TeleopInput, AGamepadThroughTheJoystickApiAndItsUnplugging) {
  const std::string path = temp_path("js0");
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  const int keep = ::open(path.c_str(), O_RDWR | O_NONBLOCK);  // so the device's open does not block
  std::string error;
  auto input = TeleopInput::open("js:" + path, nullptr, 0.05, error);
  ASSERT_TRUE(input) << error;
  EXPECT_EQ(input->kind(), TeleopInput::Kind::js);
  const int writer = ::open(path.c_str(), O_WRONLY);
  ::close(keep);
  input->start(monotonic_ns());
  std::uint8_t bytes[16];
  teleop::encode_js_event({0, 32767, teleop::js_axis, 4}, bytes);    // right stick y down: retreat
  teleop::encode_js_event({0, 1, teleop::js_button, 5}, bytes + 8);  // RB: enable
  ASSERT_EQ(::write(writer, bytes, sizeof bytes), 16);
  teleop::Command c;
  double now = 0;
  for (int i = 0;
       i < 400 && !(input->sample(0, monotonic_ns(), now, c) == TeleopInput::State::fresh && c.enable); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_TRUE(c.enable);
  EXPECT_EQ(c.feed, -1.0);
  const double t_first = c.t;
  std::this_thread::sleep_for(std::chrono::milliseconds(60));  // a held stick sends nothing ...
  input->sample(0, monotonic_ns(), now, c);
  EXPECT_GT(c.t, t_first + 0.03);
  EXPECT_LE(
      now - c.t,
      0.05);  // on the clock the periods run on: fresh  // ... and stays fresh while the device is there
  ::close(writer);  // unplugged
  ASSERT_EQ(wait_state(*input, TeleopInput::State::fresh, c), TeleopInput::State::gone);
  input->stop();
  std::remove(path.c_str());
}

TEST(TeleopRecord, WritesEachSampleOnceAndReadsBackBitForBit) {
  const std::string path = temp_path("record.jsonl");
  TeleopRecord record;
  std::string error;
  ASSERT_TRUE(record.open(path, error)) << error;
  teleop::Command a;
  a.t = 0.1 + 0.2, a.yaw = -1.0 / 3.0, a.pitch = 1e-300, a.feed = 0.7, a.enable = true, a.aim = true;
  teleop::Command b = a;
  b.t = 0.35, b.quick_stop = true, b.aim = false;
  record.write(a);
  record.write(a);  // used again the next period: once
  record.write(b);
  ASSERT_TRUE(record.close(error)) << error;
  EXPECT_EQ(record.lines(), 2u);
  const std::vector<teleop::Command> back = teleop::read_input_log_file(path);
  ASSERT_EQ(back.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const teleop::Command& w = i ? b : a;
    const teleop::Command& r = back[static_cast<std::size_t>(i)];
    EXPECT_EQ(r.t, w.t);
    EXPECT_EQ(r.yaw, w.yaw);
    EXPECT_EQ(r.pitch, w.pitch);
    EXPECT_EQ(r.feed, w.feed);
    EXPECT_EQ(r.enable, w.enable);
    EXPECT_EQ(r.quick_stop, w.quick_stop);
    EXPECT_EQ(r.aim, w.aim);
  }
}

TEST(TeleopHistory, RowsFollowThePlannerHistoryAndRetractFliesThemBack) {
  const Manipulator m = Manipulator::prototype();
  Planner planner(m);
  Plan start;
  std::string error;
  ASSERT_TRUE(start_plan(m, planner.angles(), planner.base(), start, error)) << error;
  const std::string path = temp_path("teleop.db");
  auto history = History::open(path, error);
  ASSERT_TRUE(history) << error;
  HistoryRun run = history_run(start, "teleop test", "plan");
  run.session = "teleop";
  ASSERT_TRUE(history->begin_run(run, false, true, error)) << error;
  EXPECT_EQ(history->meta("session"), "teleop");
  TeleopWaypoints waypoints(m, 16);
  MotionWorkspace ws(m);
  Counts targets(m.axes());
  const auto at = [&](int k) {
    ASSERT_TRUE(arrangement_targets(m, start.limits, ws, planner.angles(), planner.base(), targets).ok());
    waypoints.set(k, planner, targets);
  };
  at(0);
  TeleopHistoryWriter writer(history.get(), waypoints, -1, monotonic_ns());
  writer.start();
  const auto reach = [&](int k) {
    writer.submit(k, monotonic_ns());
    writer.wait_for(k);
  };
  reach(0);                       // the start: row 0
  for (int k = 1; k <= 4; ++k) {  // four advances, bending up: rows 1..4
    ASSERT_TRUE(planner.steer_relative(0.0, 0.1, 5.0).ok());
    at(k);
  }
  reach(4);  // passed together: every row in order
  EXPECT_EQ(writer.top(), 4);
  ASSERT_TRUE(planner.retract(2).ok());  // one period retracting two entries: rows 3, 4 out
  at(5);
  reach(5);
  EXPECT_EQ(writer.top(), 2);
  teleop::PeriodResult refused;
  refused.event = teleop::Event::refused, refused.motion = teleop::Motion::advance;
  refused.why = teleop::Refusal::planner, refused.step.status = Status::angle_limit;
  writer.event(refused, 2);
  writer.event(refused, 2);
  writer.finish();
  EXPECT_FALSE(writer.failed());
  std::vector<HistoryRow> rows;
  ASSERT_TRUE(history->rows(rows, error)) << error;
  ASSERT_EQ(rows.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    Angles a(m.sections(), 2);
    planner.history_angles(i, a);
    EXPECT_EQ(rows[static_cast<std::size_t>(i)].step, i);
    EXPECT_EQ(rows[static_cast<std::size_t>(i)].base_mm, planner.history_base(i));
    ASSERT_EQ(rows[static_cast<std::size_t>(i)].angles.size(), 2u * m.sections());
    EXPECT_EQ(rows[static_cast<std::size_t>(i)].angles[2], a(1, 0));
    EXPECT_EQ(rows[static_cast<std::size_t>(i)].angles[3], a(1, 1));
  }
  std::vector<HistoryEvent> events;
  ASSERT_TRUE(history->events(events, error)) << error;
  int refusals = 0;
  for (const HistoryEvent& e : events)
    if (e.kind == "teleop_refused") {
      ++refusals;
      EXPECT_EQ(e.step, 2);
      EXPECT_NE(e.detail.find("refused"), std::string::npos) << e.detail;
    }
  EXPECT_GE(refusals, 1);
  // What retract flies: the rows' arrangements, back to the start.
  Plan flown, legs;
  ASSERT_TRUE(teleop_rows_plan(start, rows, flown, error)) << error;
  std::vector<HistoryWriter::Action> actions;
  ASSERT_TRUE(build_retract_plan(flown, rows, legs, actions, error)) << error;
  ASSERT_EQ(legs.steps(), 3);
  EXPECT_EQ(legs.target.row(2), start.target.row(0));
  EXPECT_EQ(actions[1].delete_step, 2);
  EXPECT_EQ(actions[2].delete_step, 1);
  rows[1].angles.pop_back();
  EXPECT_FALSE(teleop_rows_plan(start, rows, flown, error));
  EXPECT_NE(error.find("row for step 1"), std::string::npos) << error;
}

namespace {

// A session of `log` on in-process simulated drives in simulated time, as serpentine-can teleop
// --dry-run runs it (no history: the writer only prints). Returns the loop's report; the
// allocations the loop made (every thread's) in `allocations`.
struct DrySession {
  LoopReport report;
  std::vector<std::int32_t> feed;  ///< the feed drive's actual position at every SYNC (10 ms)
  std::uint64_t allocations = 0;
  long moves = 0;
  TeleopPeriods::End end = TeleopPeriods::End::none;
  int top = -1;
};

DrySession fly_dry(const std::string& log_text) {
  const std::string path = temp_path("dry.jsonl");
  write_text(path, log_text);
  const Manipulator m = Manipulator::prototype();
  Planner planner(m);
  Plan start;
  std::string error;
  EXPECT_TRUE(start_plan(m, planner.angles(), planner.base(), start, error)) << error;
  teleop::Executor executor(planner, start.limits, teleop::Rates{}, 4096);
  auto input = TeleopInput::open(path, nullptr, 0.05, error);
  EXPECT_TRUE(input) << error;
  TeleopWaypoints waypoints(m, 4097);
  waypoints.set(0, executor.planner(), executor.targets());
  TeleopHistoryWriter writer(nullptr, waypoints, -1, 0);
  LoopObserver observer(writer, 4097);
  canopen::ControllerConfig config = controller_timing({});
  config.motion = canopen::MotionMode::continuous;
  config.online = true;
  canopen::Controller controller(canopen::set_point_table(start), config, &observer);
  observer.attach(controller);
  std::vector<std::int64_t> at(static_cast<std::size_t>(m.axes()));
  for (int a = 0; a < m.axes(); ++a) at[static_cast<std::size_t>(a)] = start.target(0, a);
  canopen::DriveNetwork network(simulated_drives(start, at));
  SimulatedBus bus(network);
  TeleopPeriods periods(executor, *input, waypoints, writer, nullptr, 50'000'000, true);
  // The periods, and the feed drive's position every 10 ms of simulated time (sized before).
  struct Watch final : CycleHook {
    TeleopPeriods& periods;
    canopen::DriveNetwork& network;
    std::vector<std::int32_t> feed;
    std::int64_t next = 0;
    Watch(TeleopPeriods& p, canopen::DriveNetwork& n) : periods(p), network(n) { feed.reserve(1 << 16); }
    void cycle(canopen::Controller& c, std::int64_t now) noexcept override {
      periods.cycle(c, now);
      if (now >= next && feed.size() < feed.capacity()) {
        feed.push_back(network[network.size() - 1].position_actual());
        next += 10'000'000;
      }
    }
  } watch(periods, network);
  LoopOptions options;
  options.virtual_time = true;
  options.hook = &watch;
  writer.start();
  Loop loop(controller, bus, writer, options);
  DrySession out;
  const std::uint64_t before = serpentine::test::heap_allocations.load();
  out.report = loop.run();
  out.allocations = serpentine::test::heap_allocations.load() - before;
  writer.finish();
  out.moves = periods.moves();
  out.end = periods.end();
  out.top = writer.top();
  out.feed = watch.feed;
  return out;
}

std::string steady_log(int samples, double pitch) {
  std::string text;
  for (int k = 0; k < samples; ++k)
    text += "{\"t\": " + std::to_string(k * 0.05) + ", \"yaw\": 0, \"pitch\": " + std::to_string(pitch) +
            ", \"feed\": 1, \"enable\": true}\n";
  return text;
}

}  // namespace

TEST(TeleopLoop, AnInputLogFliesOnTheOnlineControllerAndTheLoopAllocatesNothing) {
  // Events are formatted by the writer's thread (off the loop, but counted here too): a log
  // without any (held enable, no refusal) shows the loop itself allocates nothing.
  const DrySession s = fly_dry(steady_log(30, 0.3));
  EXPECT_EQ(s.report.status, canopen::ControllerStatus::completed);
  EXPECT_EQ(s.end, TeleopPeriods::End::log_ended);
  EXPECT_EQ(s.moves, 30 + 2);  // the last sample acts until it goes stale, two periods later
  EXPECT_EQ(s.top, s.moves);   // finish: the arm comes to rest on the last waypoint
  EXPECT_EQ(s.allocations, 0u);
}

TEST(TeleopLoop, AtAConstantStickTheFeedNeverStopsBetweenPeriods) {
  // Full feed, straight: 20 mm/s of tip travel = 20000 counts/s of the feed drive (1000 /mm).
  const DrySession s = fly_dry(steady_log(60, 0.0));
  ASSERT_EQ(s.report.status, canopen::ControllerStatus::completed);
  std::size_t first = 0;  // the first SYNC at which the feed moves
  while (first + 1 < s.feed.size() && s.feed[first + 1] == s.feed[first]) ++first;
  ASSERT_LT(first + 150, s.feed.size());
  double slowest = 1e9, fastest = 0;
  for (std::size_t i = first + 50; i < first + 250 && i + 1 < s.feed.size(); ++i) {  // 0.5 .. 2.5 s in
    const double v = (s.feed[i + 1] - s.feed[i]) / 0.01;
    slowest = std::min(slowest, v), fastest = std::max(fastest, v);
  }
  EXPECT_GT(slowest, 0.5 * 20000) << "the feed slowed between periods";
  EXPECT_LT(fastest, 1.2 * 20000);
}
