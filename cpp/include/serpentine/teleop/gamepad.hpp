#pragma once
// Gamepads through the Linux input API, as pure functions of the bytes a read(2) returns:
// the joystick API (/dev/input/jsN, `struct js_event`, 8 bytes) and evdev (/dev/input/eventN,
// `struct input_event`, 24 bytes on 64-bit Linux). Both are native-endian kernel structs; the
// decoders take their fields at the kernel's offsets, so nothing here includes a Linux header.
// A GamepadState applies events through a configurable map (which axis is yaw, pitch and feed,
// which button is the dead-man, quick stop and aim), with a dead zone, and gives the Command of
// the moment. It is sans-IO and allocation-free: the device reader owns the file descriptor.
//
// Default map (`GamepadMap::xbox_js()` / `xbox_evdev()`): an Xbox-layout pad as Linux's xpad
// and hid-microsoft drivers expose it (Xbox 360 / One / Series pads, and the many pads with an
// X-input mode: Logitech F310/F710, 8BitDo): left stick x -> yaw (right turns the tip right),
// left stick y -> pitch (up turns the tip up), right stick y -> feed (up advances), right bumper
// RB held -> enable (the dead-man), B -> quick stop, left bumper LB held -> aim.
//   joystick API: axes 0 left x, 1 left y, 3 right x, 4 right y (2 and 5 the triggers);
//                 buttons 0 A, 1 B, 2 X, 3 Y, 4 LB, 5 RB, 6 back, 7 start.
//   evdev:        ABS_X 0, ABS_Y 1, ABS_RX 3, ABS_RY 4; BTN_SOUTH 0x130 (A), BTN_EAST 0x131 (B),
//                 BTN_TL 0x136 (LB), BTN_TR 0x137 (RB).
// Stick axes report -32768 .. 32767 with y positive down, hence the inverted y axes and yaw (the
// planner's yaw > 0 turns the tip to -x, left).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "serpentine/teleop/command.hpp"

namespace serpentine::teleop {

// -- the kernel's records ---------------------------------------------------------------------

/// `struct js_event` of linux/joystick.h.
struct JsEvent {
  std::uint32_t time_ms = 0;  ///< the driver's timestamp, ms
  std::int16_t value = 0;     ///< axis -32767 .. 32767, button 0 / 1
  std::uint8_t type = 0;      ///< js_button | js_axis, or'ed with js_init for the initial state
  std::uint8_t number = 0;    ///< axis or button number
};
constexpr std::size_t js_event_size = 8;
constexpr std::uint8_t js_button = 0x01, js_axis = 0x02, js_init = 0x80;

/// `struct input_event` of linux/input.h on a 64-bit kernel ABI (two 64-bit timeval fields).
struct InputEvent {
  std::int64_t sec = 0, usec = 0;
  std::uint16_t type = 0;  ///< ev_syn, ev_key, ev_abs, ...
  std::uint16_t code = 0;  ///< ABS_* or BTN_*
  std::int32_t value = 0;  ///< axis position, or key 0 up / 1 down / 2 repeat
};
constexpr std::size_t input_event_size = 24;
constexpr std::uint16_t ev_syn = 0x00, ev_key = 0x01, ev_abs = 0x03;

/// Decodes the 8 bytes of one js_event.
inline JsEvent decode_js_event(const std::uint8_t* bytes) noexcept {
  JsEvent e;
  std::memcpy(&e.time_ms, bytes, 4);
  std::memcpy(&e.value, bytes + 4, 2);
  e.type = bytes[6];
  e.number = bytes[7];
  return e;
}

/// Decodes the 24 bytes of one input_event.
inline InputEvent decode_input_event(const std::uint8_t* bytes) noexcept {
  InputEvent e;
  std::memcpy(&e.sec, bytes, 8);
  std::memcpy(&e.usec, bytes + 8, 8);
  std::memcpy(&e.type, bytes + 16, 2);
  std::memcpy(&e.code, bytes + 18, 2);
  std::memcpy(&e.value, bytes + 20, 4);
  return e;
}

/// The bytes of a js_event (for tests and for recording what a device sent).
inline void encode_js_event(const JsEvent& e, std::uint8_t* bytes) noexcept {
  std::memcpy(bytes, &e.time_ms, 4);
  std::memcpy(bytes + 4, &e.value, 2);
  bytes[6] = e.type;
  bytes[7] = e.number;
}

/// The bytes of an input_event.
inline void encode_input_event(const InputEvent& e, std::uint8_t* bytes) noexcept {
  std::memcpy(bytes, &e.sec, 8);
  std::memcpy(bytes + 8, &e.usec, 8);
  std::memcpy(bytes + 16, &e.type, 2);
  std::memcpy(bytes + 18, &e.code, 2);
  std::memcpy(bytes + 20, &e.value, 4);
}

// -- the map ----------------------------------------------------------------------------------

/// One stick axis: its number (js) or ABS code (evdev), its raw range and direction.
struct AxisBinding {
  int code = -1;            ///< -1: not bound (reads 0)
  bool invert = false;      ///< the command is minus the normalised value
  double minimum = -32768;  ///< raw value at full deflection one way
  double maximum = 32767;   ///< ... and the other
};

/// Which axes and buttons make the command, and the dead zone.
struct GamepadMap {
  AxisBinding yaw, pitch, feed;
  int enable = -1, quick_stop = -1, aim = -1;  ///< button number (js) or BTN code (evdev); -1 none
  double dead_zone = 0.1;  ///< |normalised value| below this reads 0; the rest is rescaled to [0, 1]

  /// The default for an Xbox-layout pad on the joystick API (see the top of this file).
  static GamepadMap xbox_js() {
    GamepadMap m;
    m.yaw = {0, true};
    m.pitch = {1, true};
    m.feed = {4, true};
    m.enable = 5, m.quick_stop = 1, m.aim = 4;
    return m;
  }
  /// The same pad on evdev.
  static GamepadMap xbox_evdev() {
    GamepadMap m;
    m.yaw = {0x00, true};
    m.pitch = {0x01, true};
    m.feed = {0x04, true};
    m.enable = 0x137, m.quick_stop = 0x131, m.aim = 0x136;
    return m;
  }
};

/// A raw axis value as a deflection in [-1, 1] with the dead zone applied: continuous, 0 inside
/// the zone, +-1 at the ends of the range.
inline double deflection(const AxisBinding& b, double raw, double dead_zone) noexcept {
  const double span = b.maximum - b.minimum;
  if (!(span > 0)) return 0.0;
  double v = std::clamp(2.0 * (raw - b.minimum) / span - 1.0, -1.0, 1.0);
  if (b.invert) v = -v;
  const double zone = std::clamp(dead_zone, 0.0, 0.99);
  const double magnitude = std::abs(v) <= zone ? 0.0 : (std::abs(v) - zone) / (1.0 - zone);
  return std::copysign(magnitude, v);
}

/// The pad's state as events arrive; `command(t)` reads it as one sample.
class GamepadState {
 public:
  explicit GamepadState(GamepadMap map) : map_(map) {
    const AxisBinding* axes[3] = {&map_.yaw, &map_.pitch, &map_.feed};
    for (int i = 0; i < 3; ++i) raw_[i] = 0.5 * (axes[i]->minimum + axes[i]->maximum);  // centred
  }

  /// A joystick-API event (initial-state events included).
  void apply(const JsEvent& e) noexcept {
    const std::uint8_t type = e.type & static_cast<std::uint8_t>(~js_init);
    if (type == js_axis) set_axis(e.number, e.value);
    if (type == js_button) set_button(e.number, e.value != 0);
  }

  /// An evdev event; EV_SYN and the other types change nothing.
  void apply(const InputEvent& e) noexcept {
    if (e.type == ev_abs) set_axis(e.code, e.value);
    if (e.type == ev_key && e.value != 2) set_button(e.code, e.value != 0);  // 2: autorepeat
  }

  /// Decodes and applies every whole record of `size` bytes read from a js device; returns the
  /// bytes used (a multiple of 8).
  std::size_t apply_js_bytes(const std::uint8_t* bytes, std::size_t size) noexcept {
    std::size_t used = 0;
    for (; used + js_event_size <= size; used += js_event_size) apply(decode_js_event(bytes + used));
    return used;
  }
  /// The same for an evdev device (records of 24 bytes).
  std::size_t apply_evdev_bytes(const std::uint8_t* bytes, std::size_t size) noexcept {
    std::size_t used = 0;
    for (; used + input_event_size <= size; used += input_event_size) apply(decode_input_event(bytes + used));
    return used;
  }

  /// The command the pad gives now, sampled at `t`.
  Command command(double t) const noexcept {
    Command c;
    c.t = t;
    c.yaw = deflection(map_.yaw, raw_[0], map_.dead_zone);
    c.pitch = deflection(map_.pitch, raw_[1], map_.dead_zone);
    c.feed = deflection(map_.feed, raw_[2], map_.dead_zone);
    c.enable = buttons_[0], c.quick_stop = buttons_[1], c.aim = buttons_[2];
    return c;
  }

  const GamepadMap& map() const noexcept { return map_; }

 private:
  void set_axis(int code, double value) noexcept {
    if (code == map_.yaw.code) raw_[0] = value;
    if (code == map_.pitch.code) raw_[1] = value;
    if (code == map_.feed.code) raw_[2] = value;
  }
  void set_button(int code, bool down) noexcept {
    if (code == map_.enable) buttons_[0] = down;
    if (code == map_.quick_stop) buttons_[1] = down;
    if (code == map_.aim) buttons_[2] = down;
  }

  GamepadMap map_;
  double raw_[3] = {0, 0, 0};
  bool buttons_[3] = {false, false, false};
};

}  // namespace serpentine::teleop
