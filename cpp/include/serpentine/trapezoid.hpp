#pragma once
// The motion profile of one CiA 402 drive in profile position mode (docs/design.md §7, §10.2):
// the one place its maths lives. `profile_duration` is what the planner synchronises with (a
// rest-to-rest trapezoid, acceleration = deceleration); `TrapezoidProfile` is the same shape from
// any start state (a running move replaced, a halt, a quick stop with its own deceleration), as
// the drive simulator runs it; `trapezoid_travel` evaluates the planner's shape at a time, for
// whoever needs the ideal motion of a step (following error, the demo's ideal drives).
// Closed-form in time, so that results do not depend on how often they are sampled.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace serpentine {

/// How long a drive takes to move `distance` counts from rest to rest with profile velocity
/// `velocity` and acceleration = deceleration `acceleration`: d/v + v/a, or 2 sqrt(d/a) when
/// the move is too short to reach v. 0 for no move; infinity when it could never end.
inline double profile_duration(std::int64_t distance, std::int64_t velocity,
                               std::int64_t acceleration) noexcept {
  const double d = static_cast<double>(distance < 0 ? -distance : distance);
  if (d == 0) return 0.0;
  if (velocity <= 0 || acceleration <= 0) return std::numeric_limits<double>::infinity();
  const double v = static_cast<double>(velocity), a = static_cast<double>(acceleration);
  return d * a >= v * v ? d / v + v / a : 2.0 * std::sqrt(d / a);
}

/// Where a profile is at one instant.
struct MotionSample {
  double position = 0;
  double velocity = 0;
  bool done = true;
};

// Piecewise constant acceleration from a start state; at most four pieces (stop an opposing
// motion, then accelerate, cruise, decelerate). Evaluated in closed form at any time.
class TrapezoidProfile {
 public:
  void hold(double position) noexcept {
    begin(0, position, 0.0);
    end_position_ = position;
  }

  /// From (position, velocity) at `start_ns` to rest at `target`, within |v| <= v_max.
  void plan_move(std::int64_t start_ns, double position, double velocity, double target, double v_max,
                 double accel, double decel) noexcept {
    begin(start_ns, position, velocity);
    end_position_ = target;
    double distance = target - position;
    if (distance == 0 && velocity == 0) return;
    double direction = distance > 0 ? 1.0 : distance < 0 ? -1.0 : -sign(velocity);
    double toward = direction * velocity;  // speed toward the target; < 0 means moving away
    double remaining = std::abs(distance);
    if (toward < 0 || toward * toward / (2 * decel) > remaining) {
      // Moving away, or too fast to stop in time: stop first, then start over from rest.
      const double t = std::abs(velocity) / decel;
      push(t, -sign(velocity) * decel);
      position += velocity * t / 2;
      distance = target - position;
      if (distance == 0) return;
      direction = distance > 0 ? 1.0 : -1.0;
      toward = 0;
      remaining = std::abs(distance);
    }
    double peak, first_distance;
    if (toward > v_max) {  // v_max was lowered under a running move: slow down to it
      peak = v_max;
      push((toward - v_max) / decel, -direction * decel);
      first_distance = (toward * toward - v_max * v_max) / (2 * decel);
    } else {
      const double full = (v_max * v_max - toward * toward) / (2 * accel) + v_max * v_max / (2 * decel);
      peak =
          full <= remaining
              ? v_max
              : std::sqrt((remaining + toward * toward / (2 * accel)) / (1 / (2 * accel) + 1 / (2 * decel)));
      push((peak - toward) / accel, direction * accel);
      first_distance = (peak * peak - toward * toward) / (2 * accel);
    }
    const double cruise = std::max(0.0, remaining - first_distance - peak * peak / (2 * decel));
    if (peak > 0) push(cruise / peak, 0.0);
    push(peak / decel, -direction * decel);
  }

  /// From (position, velocity) at `start_ns` to rest as fast as `decel` allows.
  void plan_stop(std::int64_t start_ns, double position, double velocity, double decel) noexcept {
    begin(start_ns, position, velocity);
    const double t = std::abs(velocity) / decel;
    push(t, -sign(velocity) * decel);
    end_position_ = position + velocity * t / 2;
  }

  MotionSample at(std::int64_t now_ns) const noexcept {
    if (count_ == 0 || now_ns - start_ns_ >= duration_ns_) return {end_position_, 0.0, true};
    return after(static_cast<double>(std::max<std::int64_t>(0, now_ns - start_ns_)) * 1e-9);
  }

  /// `t` s after the start (clamped to the end; exactly at the end only from `at(end_ns())` on).
  MotionSample after(double t) const noexcept {
    double p = p0_, v = v0_;
    for (std::size_t i = 0; i < count_; ++i) {
      const Segment& s = segments_[i];
      if (t <= s.duration || i + 1 == count_) {
        t = std::min(t, s.duration);
        return {p + v * t + 0.5 * s.acceleration * t * t, v + s.acceleration * t, false};
      }
      p += v * s.duration + 0.5 * s.acceleration * s.duration * s.duration;
      v += s.acceleration * s.duration;
      t -= s.duration;
    }
    return {end_position_, 0.0, true};
  }

  /// Seconds from the start to rest.
  double duration() const noexcept { return duration_s_; }

  std::int64_t start_ns() const noexcept { return start_ns_; }
  std::int64_t end_ns() const noexcept { return start_ns_ + duration_ns_; }
  double end_position() const noexcept { return end_position_; }

 private:
  struct Segment {
    double duration;  // s
    double acceleration;
  };
  static double sign(double x) noexcept { return x > 0 ? 1.0 : x < 0 ? -1.0 : 0.0; }
  void begin(std::int64_t start_ns, double position, double velocity) noexcept {
    start_ns_ = start_ns;
    p0_ = position;
    v0_ = velocity;
    count_ = 0;
    duration_s_ = 0;
    duration_ns_ = 0;
  }
  void push(double duration, double acceleration) noexcept {
    if (!(duration > 0) || count_ == segments_.size()) return;
    segments_[count_++] = {duration, acceleration};
    duration_s_ += duration;
    duration_ns_ = static_cast<std::int64_t>(std::ceil(duration_s_ * 1e9));
  }

  std::int64_t start_ns_ = 0;
  double p0_ = 0, v0_ = 0;
  std::array<Segment, 4> segments_{};
  std::size_t count_ = 0;
  double duration_s_ = 0;
  std::int64_t duration_ns_ = 0;
  double end_position_ = 0;
};

/// Signed counts covered `t` s after the start of the rest-to-rest profile whose duration is
/// `profile_duration(distance, velocity, acceleration)`: 0 before the start, `distance` from its end
/// on (and, for a profile that could never end, 0 throughout).
inline double trapezoid_travel(std::int64_t distance, std::int64_t velocity, std::int64_t acceleration,
                               double t) noexcept {
  if (distance == 0 || velocity <= 0 || acceleration <= 0 || !(t > 0)) return 0.0;
  const double a = static_cast<double>(acceleration);
  TrapezoidProfile profile;
  profile.plan_move(0, 0.0, 0.0, static_cast<double>(distance), static_cast<double>(velocity), a, a);
  // At the planner's end (which may differ from the sum of the pieces in the last bit) it is there.
  const double end = std::min(profile.duration(), profile_duration(distance, velocity, acceleration));
  return t >= end ? static_cast<double>(distance) : profile.after(t).position;
}

}  // namespace serpentine
