#pragma once
// The online executor of manual navigation (docs/design.md §14): each control period one operator
// command becomes at most one planner motion, and the arrangement it reaches becomes the axis
// targets of a waypoint for the set-point stream, due one period later. Sans-IO like the
// Controller: commands and times in, waypoints and events out; no device, bus or clock inside.
//
//   feed > 0          advance feed * tip_speed * period mm, the tip steered by yaw and pitch
//                     relative to the distal frame (Planner::steer_relative) by up to
//                     `steer_angle(m, rates)` at full deflection: held, that bends the path into
//                     an arc of curvature 2 * angle / L_N, which the tip at full feed runs with
//                     the rate of turn `turn_rate` (the curvature, not the rate, is what the stick
//                     sets, so a slower feed draws the same curve); memoryless, so a step refused
//                     at a joint limit is steered out of by steering the other way;
//   feed < 0          retract along the history: |feed| * tip_speed * period mm of tip travel
//                     per period are banked, and whole history entries are stepped back while
//                     the bank holds their tip travel (the planner retracts by entries);
//   feed = 0, aim     aim the distal section: it turns by yaw and pitch * aim_rate * period;
//   enable false      nothing moves (and the period it is released, the stream is told to halt).
//
// Every motion keeps the planner's invariants (the planner refuses what would break one). The
// executor adds the drives' limits: the step's targets must lie within the software position
// limits, and no axis may need more than its maximum velocity to reach them in one period (an
// advance that would is retried once at the step the slowest axis allows). A refusal leaves the
// planner exactly as before (an advance or aim taken and found too fast is stepped back, which
// restores it), holds the arm (no waypoint) and is reported with the planner's reason; the next
// command is taken as usual, so the operator steers out of it.
//
// Input that is more than two periods old halts the arm (the device or pipe stopped sending),
// as does a lost input (`lost`); quick stop latches. Allocation-free per period: every buffer
// is sized by the constructor, which also reserves the planner's storage for `max_steps` steps.

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "serpentine/kinematics.hpp"
#include "serpentine/motion.hpp"
#include "serpentine/planner.hpp"
#include "serpentine/teleop/command.hpp"

namespace serpentine::teleop {

/// Rates at full deflection and the control period.
struct Rates {
  double period = 0.05;          ///< s: one command, one motion, one waypoint
  double tip_speed = 20.0;       ///< mm/s of tip travel at |feed| = 1
  double turn_rate = pi / 60.0;  ///< rad/s (3 deg/s): turn of the travel direction at |yaw| = |feed| = 1
  double aim_rate = pi / 18.0;   ///< rad/s (10 deg/s): turn of the distal section while aiming
};

/// The feed drive's maximum speed, mm/s: the base moves along the rail by about the tip's
/// travel, so no tip speed beyond it can be followed.
inline double feed_speed_limit(const Manipulator& m, const DriveLimits& limits) noexcept {
  return static_cast<double>(limits.max_velocity[m.feed_axis()]) / std::abs(counts_per_mm(m, m.feed_axis()));
}

/// The steering angle of a step at full yaw or pitch, relative to the distal direction, rad: the
/// one whose steady arc (curvature 2 angle / L_N) the tip runs at tip_speed with turn_rate.
/// At the defaults on the prototype, 13.9 deg: an arc of radius L / (2 sin 13.9 deg) = 385 mm, with
/// joints bent 27.8 deg, just inside the 30 deg limits (357 mm).
inline double steer_angle(const Manipulator& m, const Rates& rates) noexcept {
  return rates.turn_rate * m.lengths[m.sections() - 1] / (2.0 * rates.tip_speed);
}

/// Empty when `rates` can be flown on `m` with `limits`, else what is wrong and what is allowed.
inline std::string validation_error(const Manipulator& m, const DriveLimits& limits, const Rates& rates) {
  std::ostringstream out;
  const double feed_max = feed_speed_limit(m, limits);
  if (!(std::isfinite(rates.period) && rates.period >= 1e-3 && rates.period <= 1.0))
    out << "period = " << rates.period << " s: expected 0.001 .. 1 s";
  else if (!(std::isfinite(rates.tip_speed) && rates.tip_speed > 0 && rates.tip_speed <= feed_max))
    out << "tip_speed = " << rates.tip_speed << " mm/s: expected > 0 and at most the feed drive's "
        << feed_max << " mm/s (the base follows the tip)";
  else if (!(std::isfinite(rates.turn_rate) && rates.turn_rate > 0 &&
             rates.turn_rate * rates.period < pi / 4))
    out << "turn_rate = " << rates.turn_rate << " rad/s: expected > 0 and below " << pi / 4 / rates.period
        << " rad/s (45 deg per period)";
  else if (!(std::isfinite(rates.aim_rate) && rates.aim_rate > 0 && rates.aim_rate * rates.period < pi / 4))
    out << "aim_rate = " << rates.aim_rate << " rad/s: expected > 0 and below " << pi / 4 / rates.period
        << " rad/s (45 deg per period)";
  return out.str();
}

/// What the arm did in one period.
enum class Motion : int { none = 0, advance, aim, retract };

/// What the operator should be told about a period (`Event::none` most of the time).
enum class Event : int {
  none = 0,
  refused,          ///< the motion asked for was refused: `why` says by what
  released,         ///< the dead-man was released: the arm halts
  stale,            ///< no fresh sample for more than two periods: the arm halts
  input_lost,       ///< the input device or pipe is gone: the arm halts, the session ends
  quick_stop,       ///< the quick-stop button: quick stop, the session ends
  invalid_command,  ///< a command with a non-finite or out-of-range value: the arm halts
};

inline const char* event_name(Event e) noexcept {
  switch (e) {
    case Event::none:
      return "none";
    case Event::refused:
      return "refused";
    case Event::released:
      return "released";
    case Event::stale:
      return "stale";
    case Event::input_lost:
      return "input_lost";
    case Event::quick_stop:
      return "quick_stop";
    case Event::invalid_command:
      return "invalid_command";
  }
  return "?";
}

inline const char* motion_name(Motion m) noexcept {
  switch (m) {
    case Motion::none:
      return "none";
    case Motion::advance:
      return "advance";
    case Motion::aim:
      return "aim";
    case Motion::retract:
      return "retract";
  }
  return "?";
}

/// Why a motion was refused.
enum class Refusal : int {
  none = 0,
  planner,         ///< the planner refused the step: `step` holds its reason
  position_limit,  ///< a target beyond its axis' software position limit: `axes`
  axis_speed,      ///< an axis would need more than its maximum velocity: `speed_ratio`, `axis`
};

/// The outcome of one period.
struct PeriodResult {
  double time = 0.0;  ///< s: the period's start (`now`)
  Motion motion = Motion::none;
  Event event = Event::none;
  Refusal why = Refusal::none;
  bool waypoint = false;     ///< the arm moved: `Executor::targets()` is due at time + period
  bool halt = false;         ///< stop the stream at the last waypoint (no motion follows)
  int steps = 0;             ///< history entries added (advance, aim: 1) or removed (retract)
  StepResult step;           ///< the planner's result for the motion tried
  MotionResult axes;         ///< for a position-limit refusal: the axis and its status
  int axis = -1;             ///< for an axis-speed refusal: the fastest axis
  double speed_ratio = 0.0;  ///< largest axis move over what its maximum velocity allows in a period
};

/// Words for a period's event (allocates: for the operator's screen and the history's events).
inline std::string describe(const PeriodResult& r) {
  std::ostringstream out;
  switch (r.event) {
    case Event::none:
      out << motion_name(r.motion);
      break;
    case Event::refused:
      out << motion_name(r.motion) << " refused: ";
      if (r.why == Refusal::planner)
        out << serpentine::describe(r.step);
      else if (r.why == Refusal::position_limit)
        out << "axis " << r.axes.axis << " " << status_name(r.axes.status);
      else
        out << "axis " << r.axis << " would need " << r.speed_ratio << " times its maximum velocity";
      out << "; the arm holds";
      break;
    case Event::released:
      out << "the dead-man (enable) was released: the arm halts";
      break;
    case Event::stale:
      out << "no input for more than two periods: the arm halts until fresh input arrives";
      break;
    case Event::input_lost:
      out << "the input is gone (device unplugged or pipe closed): the arm halts, the session ends";
      break;
    case Event::quick_stop:
      out << "quick stop pressed: quick stop, the session ends";
      break;
    case Event::invalid_command:
      out << "invalid command (yaw, pitch and feed must be finite and in [-1, 1]): the arm halts";
      break;
  }
  return out.str();
}

class Executor {
 public:
  /// Flies `start` (a planner, possibly with a history to retract along) on drives with `limits`.
  /// Setup-time: throws std::invalid_argument for bad rates or limits, or a start whose targets
  /// lie beyond the software position limits.
  Executor(const Planner& start, const DriveLimits& limits, const Rates& rates, int max_steps = 1 << 15)
      : planner_(start), limits_(limits), rates_(rates), ws_(start.model()) {
    const Manipulator& m = planner_.model();
    std::string error = serpentine::validation_error(m, limits_);
    if (error.empty()) error = validation_error(m, limits_, rates_);
    if (error.empty() && max_steps < 1)
      error = "max_steps = " + std::to_string(max_steps) + ": expected >= 1";
    if (!error.empty()) throw std::invalid_argument("teleop: " + error);
    const auto steps = static_cast<std::size_t>(max_steps);
    planner_.reserve(planner_.path().size() + steps + 2, planner_.history_size() + steps + 1,
                     std::max(planner_.undo_capacity(), planner_.path().size() + steps + 2));
    targets_.setZero(m.axes());
    trial_.setZero(m.axes());
    start_.setZero(m.axes());
    const MotionResult at =
        arrangement_targets(m, limits_, ws_, planner_.angles(), planner_.base(), targets_);
    if (!at.ok())
      throw std::invalid_argument(std::string("teleop: the start's axis ") + std::to_string(at.axis) +
                                  " is " + status_name(at.status));
    // Tip travel of every history entry so far, for retract (the entries since the last aim
    // hold their joint points; one before it is taken as the tip travel of that aim).
    travel_.reserve(static_cast<std::size_t>(planner_.history_size()) + steps + 1);
    travel_.push_back(0.0);
    Points before(m.sections() + 1, 3), after(m.sections() + 1, 3);
    for (int i = 1; i < planner_.history_size(); ++i) {
      planner_.history_joints(i - 1, before);
      planner_.history_joints(i, after);
      travel_.push_back((after.row(m.sections()) - before.row(m.sections())).norm());
    }
    session_start_ = planner_.history_size() - 1;
  }

  /// One control period starting at `now` with the newest command the input gave (sampled at
  /// c.t <= now). Never allocates.
  PeriodResult period(const Command& c, double now) noexcept {
    PeriodResult r;
    r.time = now;
    if (state_ == State::ended) {
      r.halt = true;
      return r;
    }
    if (!valid(c)) return halt(r, Event::invalid_command, State::idle);
    if (c.quick_stop) return halt(r, Event::quick_stop, State::ended);
    if (now - c.t > 2.0 * rates_.period * (1.0 + 1e-9)) return halt(r, Event::stale, State::stale);
    if (!c.enable) return halt(r, Event::released, State::idle);
    state_ = State::live;
    if (c.feed > 0) {
      retreat_bank_ = 0.0;
      advance(c, r);
    } else if (c.feed < 0) {
      retract(c, r);
    } else {
      retreat_bank_ = 0.0;
      if (c.aim && (c.yaw != 0 || c.pitch != 0)) aim(c, r);
    }
    return r;
  }

  /// The input is gone (a device unplugged, a pipe closed): halt; the session ends.
  PeriodResult lost(double now) noexcept {
    PeriodResult r;
    r.time = now;
    if (state_ == State::ended) {
      r.halt = true;
      return r;
    }
    return halt(r, Event::input_lost, State::ended);
  }

  /// Axis targets (counts) of the arrangement the arm is at or moving to: the last waypoint.
  const Counts& targets() const noexcept { return targets_; }
  const Planner& planner() const noexcept { return planner_; }
  const Rates& rates() const noexcept { return rates_; }
  const DriveLimits& limits() const noexcept { return limits_; }
  /// History index of the arrangement the session started from.
  int session_start() const noexcept { return session_start_; }
  /// True after quick stop or a lost input: nothing moves any more.
  bool ended() const noexcept { return state_ == State::ended; }
  /// Tip travel of history entry i (from entry i - 1), mm.
  double travel(int i) const noexcept { return travel_[static_cast<std::size_t>(i)]; }

 private:
  enum class State { idle, live, stale, ended };

  /// The event is told once, when the state changes to it (quick stop and a lost input always).
  PeriodResult& halt(PeriodResult& r, Event e, State next) noexcept {
    const bool change = next != state_ || next == State::ended || e == Event::invalid_command;
    if (change) {
      r.event = e;
      r.halt = true;
    }
    state_ = next;
    retreat_bank_ = 0.0;
    return r;
  }

  void advance(const Command& c, PeriodResult& r) noexcept {
    r.motion = Motion::advance;
    const double angle = steer_angle(planner_.model(), rates_);
    double step = c.feed * rates_.tip_speed * rates_.period;
    for (int attempt = 0; attempt < 2; ++attempt) {
      const Vec3 tip = planner_.tip();
      r.step = planner_.steer_relative(c.yaw * angle, c.pitch * angle, step);
      if (!r.step.ok()) {
        r.event = Event::refused, r.why = Refusal::planner;
        return;
      }
      if (accept(r, (planner_.tip() - tip).norm())) return;
      if (r.why != Refusal::axis_speed || attempt == 1) return;
      step *= 0.999 / r.speed_ratio;  // the step the slowest axis allows, with a margin
      r.event = Event::none, r.why = Refusal::none;
    }
  }

  void aim(const Command& c, PeriodResult& r) noexcept {
    r.motion = Motion::aim;
    const Mat3 frame = tip_rotation(planner_.model(), planner_.angles());
    const double turn = rates_.aim_rate * rates_.period;
    const Vec3 tip = planner_.tip();
    r.step = planner_.aim(frame * detail::joint_direction(c.yaw * turn, c.pitch * turn));
    if (!r.step.ok()) {
      r.event = Event::refused, r.why = Refusal::planner;
      return;
    }
    accept(r, (planner_.tip() - tip).norm());
  }

  /// After a committed advance or aim: its targets within the position limits and reachable in
  /// one period, else the step is taken back (exactly) and refused.
  bool accept(PeriodResult& r, double tip_travel) noexcept {
    const Manipulator& m = planner_.model();
    r.axes = arrangement_targets(m, limits_, ws_, planner_.angles(), planner_.base(), trial_);
    if (r.axes.ok()) {
      r.speed_ratio = speed_ratio(r.axis);
      if (r.speed_ratio <= 1.0) {
        targets_.swap(trial_);
        travel_.push_back(tip_travel);
        r.waypoint = true, r.steps = 1;
        return true;
      }
      r.why = Refusal::axis_speed;
    } else {
      r.why = Refusal::position_limit;
    }
    r.event = Event::refused;
    planner_.retract(1);
    return false;
  }

  void retract(const Command& c, PeriodResult& r) noexcept {
    r.motion = Motion::retract;
    const double per_period = -c.feed * rates_.tip_speed * rates_.period;
    retreat_bank_ += per_period;
    const Manipulator& m = planner_.model();
    trial_ = targets_;
    Counts& start = scratch_start();
    while (planner_.history_size() > 1 && retreat_bank_ >= travel_.back() * (1.0 - 1e-9)) {
      const int previous = planner_.history_size() - 2;
      planner_.history_angles(previous, angles_);
      r.axes = arrangement_targets(m, limits_, ws_, angles_, planner_.history_base(previous), trial_);
      if (!r.axes.ok()) {
        r.event = Event::refused, r.why = Refusal::position_limit;
        break;
      }
      const double ratio = ratio_between(start, trial_, r.axis);
      if (ratio > 1.0) {
        if (r.steps == 0) r.event = Event::refused, r.why = Refusal::axis_speed, r.speed_ratio = ratio;
        break;
      }
      r.speed_ratio = ratio;
      r.step = planner_.retract(1);
      retreat_bank_ -= travel_.back();
      travel_.pop_back();
      targets_ = trial_;
      ++r.steps;
    }
    if (r.steps > 0) {
      r.waypoint = true;
      r.event = Event::none, r.why = Refusal::none;
    } else if (planner_.history_size() <= 1) {
      r.step = planner_.retract(1);  // the planner's own refusal: not that many steps
      r.event = Event::refused, r.why = Refusal::planner;
    }
    // A bank that cannot be spent (speed, limits, the start) does not grow without end.
    retreat_bank_ = std::min(retreat_bank_, travel_.back() + per_period);
    if (planner_.history_size() <= 1) retreat_bank_ = 0.0;
  }

  Counts& scratch_start() noexcept {
    start_ = targets_;
    return start_;
  }

  double ratio_between(const Counts& from, const Counts& to, int& axis) const noexcept {
    double worst = 0.0;
    for (Eigen::Index a = 0; a < to.size(); ++a) {
      const double need = static_cast<double>(std::abs(to[a] - from[a])) /
                          (static_cast<double>(limits_.max_velocity[a]) * rates_.period);
      if (need > worst) worst = need, axis = static_cast<int>(a);
    }
    return worst;
  }

  double speed_ratio(int& axis) const noexcept { return ratio_between(targets_, trial_, axis); }

  Planner planner_;
  DriveLimits limits_;
  Rates rates_;
  MotionWorkspace ws_;
  Counts targets_, trial_, start_;
  Angles angles_ = Angles::Zero(planner_.model().sections(), 2);
  std::vector<double> travel_;
  double retreat_bank_ = 0.0;
  int session_start_ = 0;
  State state_ = State::idle;
};

}  // namespace serpentine::teleop
