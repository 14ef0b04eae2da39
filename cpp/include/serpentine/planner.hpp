#pragma once
// The geometric follow-the-leader planner (docs/design.md §5). The tip is the last point of the
// path; every joint behind it is placed by a sphere/path intersection (path.hpp); the angles
// follow from the joint points by the analytic inverse. A step either keeps every invariant
// and limit or is refused with a status that names what it would break, leaving the planner
// exactly as it was. Steps are noexcept and allocate nothing: all storage is reserved up front
// and a full buffer is a refusal (`Status::capacity`), grown only by an explicit `reserve`.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "serpentine/kinematics.hpp"
#include "serpentine/path.hpp"

namespace serpentine {

enum class Status : int {
  ok = 0,
  angle_limit,     ///< a joint angle (or total bend) beyond its limit
  rail_exit,       ///< the base joint would pass the rail exit
  stroke,          ///< the base displacement would leave [0, rail stroke]
  unreachable,     ///< the path behind a joint holds no point at its section length
  invalid_input,   ///< a non-finite or non-positive step, a zero direction, ...
  capacity,        ///< the reserved path, undo or history storage is full
  history,         ///< retract: not that many steps in the history
  backward,        ///< the tip would move back (90 deg or more from the distal direction)
  out_of_reach,    ///< follow: a target farther from the rail's stroke than the arm is long
  too_many_steps,  ///< follow: the targets take more steps than max_follow_steps
};

inline const char* status_name(Status s) {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::angle_limit:
      return "angle limit";
    case Status::rail_exit:
      return "rail exit";
    case Status::stroke:
      return "rail stroke";
    case Status::unreachable:
      return "unreachable";
    case Status::invalid_input:
      return "invalid input";
    case Status::capacity:
      return "capacity";
    case Status::history:
      return "history";
    case Status::backward:
      return "backward";
    case Status::out_of_reach:
      return "out of reach";
    case Status::too_many_steps:
      return "too many steps";
  }
  return "?";
}

/// The shortest tip move a step makes, mm: the length tolerance of the invariants (docs/design.md §5).
/// A shorter move is refused (`invalid_input`); follow treats a target closer than this to the
/// tip as reached, so that it never appends a step of rounding length whose direction is noise.
constexpr double min_step = 1e-9;

/// The most steps one follow may take, refused up front (`too_many_steps`): a bound on its work
/// and memory (the Python layer keeps every arrangement: `serpentine follow` holds about 1.7 kB
/// per step at N = 6, so 1.7 GB at the bound). A feasible path moves the base along the rail by
/// about the tip's travel, so the default 1.5 m stroke takes 300 steps at 5 mm and 150000 at
/// 0.01 mm (10 feed encoder counts).
constexpr double max_follow_steps = 1e6;

/// The relative slack of `leg_steps`: rounding in a leg's length (a few ulp of the coordinates)
/// must not add a step, so a ratio within this of a whole number counts as that number; a step
/// may therefore exceed `step` by this fraction of it.
constexpr double leg_step_slack = 1e-9;

/// Steps a leg of `distance` mm takes at `step` mm: ceil(distance / step), the ratio taken within
/// `leg_step_slack` of a whole number as that number; 0 for a leg shorter than `min_step`. A whole
/// number as a double, since a bad step (1e-300) may ask for more than any integer type holds.
inline double leg_steps(double distance, double step) noexcept {
  if (!(distance >= min_step)) return 0.0;
  return std::max(1.0, std::ceil(distance / step * (1.0 - leg_step_slack)));
}

/// How far `target` lies beyond the reach of the rail and the arm, mm (<= 0 when within it): its
/// distance from the base joint's stretch of rail (base 0 .. stroke) less the arm length. A
/// target beyond it cannot be reached however the arm bends.
inline double reach_excess(const Manipulator& m, const Vec3& target) noexcept {
  const Vec3 back = base_point(m, 0.0);
  const double along = std::clamp(target.y() - back.y(), 0.0, m.rail_stroke);
  return (target - base_point(m, along)).norm() - m.arm_length();
}

/// What a step did, or why it was refused.
struct StepResult {
  Status status = Status::ok;
  int step = 0;           ///< index in the history the step has (or would have had)
  int joint = 0;          ///< 1-based joint at fault (joint 1 sits at the base; 0 = none)
  Axis axis = Axis::yaw;  ///< for angle_limit
  double value = 0.0;     ///< the offending value: rad for angles, mm for lengths
  double limit = 0.0;     ///< the limit it breaks, same unit
  int target = -1;        ///< follow: the target being approached (-1 = none)
  bool ok() const noexcept { return status == Status::ok; }
};

namespace detail {
/// A step count for people: whole below 1e15, else in exponent form.
inline std::string count_text(double n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, n < 1e15 ? "%.0f" : "%.3g", n);
  return buf;
}
}  // namespace detail

/// The refusal in words: step, joint, axis, value and limit.
inline std::string describe(const StepResult& r) {
  char buf[320];
  const double deg = 180.0 / pi;
  switch (r.status) {
    case Status::ok:
      std::snprintf(buf, sizeof buf, "step %d: ok", r.step);
      break;
    case Status::angle_limit:
      std::snprintf(buf, sizeof buf,
                    "step %d refused: joint %d %s would be %.4f deg, beyond its limit %.4f deg", r.step,
                    r.joint, r.axis == Axis::bend ? "total bend" : axis_name(r.axis), r.value * deg,
                    r.limit * deg);
      break;
    case Status::rail_exit:
      std::snprintf(
          buf, sizeof buf,
          "step %d refused: the base joint would pass the rail exit by %.4f mm (the tip can travel at "
          "most the arm length, %.4f mm, beyond the rail exit)",
          r.step, r.value, r.limit);
      break;
    case Status::stroke:
      std::snprintf(
          buf, sizeof buf,
          "step %d refused: the base displacement would be %.4f mm, outside the rail stroke [0, %.4f] mm",
          r.step, r.value, r.limit);
      break;
    case Status::unreachable:
      std::snprintf(
          buf, sizeof buf,
          "step %d refused: joint %d cannot be placed: the path behind it has no point %.4f mm away", r.step,
          r.joint, r.limit);
      break;
    case Status::invalid_input:
      std::snprintf(buf, sizeof buf,
                    "step %d refused: invalid input %g (steps must be finite and > 0, directions finite and "
                    "non-zero, angles finite, and the tip must move at least %g mm)",
                    r.step, r.value, min_step);
      break;
    case Status::out_of_reach:
      std::snprintf(buf, sizeof buf,
                    "follow refused: target %d is %.1f mm beyond the reach of the rail and the arm (the tip "
                    "reaches at most the arm length, %.1f mm, from the rail between base 0 and its stroke)",
                    r.target, r.value, r.limit);
      break;
    case Status::too_many_steps:
      std::snprintf(buf, sizeof buf,
                    "follow refused: the targets take %s steps, more than the %s one follow may take "
                    "(take a larger step, or follow the targets in parts)",
                    detail::count_text(r.value).c_str(), detail::count_text(r.limit).c_str());
      break;
    case Status::capacity:
      std::snprintf(buf, sizeof buf, "step %d refused: the reserved %s storage (%.0f entries) is full",
                    r.step,
                    r.value == 0   ? "path"
                    : r.value == 1 ? "undo"
                                   : "history",
                    r.limit);
      break;
    case Status::backward:
      std::snprintf(buf, sizeof buf,
                    "step %d refused: the tip would move back, %.1f deg from the distal direction (at most "
                    "90 deg); retract goes back along the path",
                    r.step, r.value * deg);
      break;
    case Status::history:
      std::snprintf(buf, sizeof buf, "cannot retract %.0f steps: the history holds %.0f", r.value, r.limit);
      break;
  }
  return buf;
}

struct PlannerOptions {
  std::size_t path_capacity = 1 << 12;     ///< path points reserved
  std::size_t history_capacity = 1 << 12;  ///< arrangements reserved
  bool track_deviation = false;            ///< record the chord deviation of every section per step
};

class Planner {
 public:
  /// Straight on the rail with the base at 0; the path starts one arm length behind the base.
  explicit Planner(const Manipulator& model, PlannerOptions options = {})
      : m_(model), n_(model.sections()), options_(options) {
    validate(m_);
    loc_.resize(n_ + 1);
    trial_loc_.resize(n_ + 1);
    joints_.resize(n_ + 1, 3);
    trial_joints_.resize(n_ + 1, 3);
    cosines_.resize(n_, 4);
    trial_cosines_.resize(n_, 4);
    cosines_.col(0).setOnes();  // straight: cos 0 = 1, sin 0 = 0
    cosines_.col(1).setZero();
    cosines_.col(2).setOnes();
    cosines_.col(3).setZero();
    cos_limits_.resize(n_, 3);
    limit_cosines(m_, cos_limits_);
    angles_.setZero(n_, 2);
    reserve(std::max<std::size_t>(options.path_capacity, 2),
            std::max<std::size_t>(options.history_capacity, 1));
    const Vec3 a0 = base_point(m_, 0.0);
    const Vec3 tip = a0 + Vec3(0.0, m_.arm_length(), 0.0);
    path_.push(a0 - Vec3(0.0, m_.arm_length(), 0.0));
    path_.push(tip);
    rail_exit_ = 1;
    const double span = (tip - path_[0]).y();
    double y = 0.0;
    for (int j = 0; j <= n_; ++j) {
      loc_[j] = {0, (y + m_.arm_length()) / span};
      if (j < n_) y += m_.lengths[j];
    }
    loc_[n_] = path_.end();
    for (int j = 0; j <= n_; ++j) joints_.row(j) = path_.at(loc_[j]).transpose();
    base_ = 0.0;
    record(-1);
  }

  /// Grows the reserved storage (allocates; never called by a step): path points, history
  /// entries and the undo room for path tails that aims cut off (default: as many as the path).
  /// Every new byte is written once here, so that no step pays for a first-touch page fault.
  void reserve(std::size_t path_points, std::size_t history_entries, std::size_t undo_points = 0) {
    path_.reserve(path_points);
    undo_.reserve(std::max(undo_points, path_points));
    const auto rows = static_cast<Eigen::Index>(history_entries), old = hist_base_.size();
    if (rows > old) {
      hist_cosines_.conservativeResize(rows, 4 * n_);
      hist_base_.conservativeResize(rows);
      hist_segment_.conservativeResize(rows, n_ + 1);
      hist_t_.conservativeResize(rows, n_ + 1);
      hist_counts_.conservativeResize(rows, 4);
      hist_deviation_.conservativeResize(rows, n_);
      hist_cosines_.bottomRows(rows - old).setZero();
      hist_base_.tail(rows - old).setZero();
      hist_segment_.bottomRows(rows - old).setZero();
      hist_t_.bottomRows(rows - old).setZero();
      hist_counts_.bottomRows(rows - old).setZero();
      hist_deviation_.bottomRows(rows - old).setZero();
    }
  }

  const Manipulator& model() const noexcept { return m_; }
  const Path& path() const noexcept { return path_; }
  int rail_exit() const noexcept { return rail_exit_; }
  const std::vector<PathLocation>& locations() const noexcept { return loc_; }
  /// Joint angles now (N x 2). Taken from the cosines on first use after a step (the step
  /// itself needs no arctangent), so the reference is valid until the next step.
  const Angles& angles() const noexcept {
    if (!angles_current_) {
      cosines_to_angles(cosines_, angles_);
      angles_current_ = true;
    }
    return angles_;
  }
  const Points& joints() const noexcept { return joints_; }
  double base() const noexcept { return base_; }
  Vec3 tip() const noexcept { return joints_.row(n_).transpose(); }
  /// Distal section direction (unit).
  Vec3 tip_direction() const noexcept {
    return (joints_.row(n_) - joints_.row(n_ - 1)).transpose() / m_.lengths[n_ - 1];
  }
  /// Chord deviation of every section now (mm), computed on demand.
  Eigen::VectorXd section_deviation() const {
    Eigen::VectorXd d(n_);
    for (int j = 1; j <= n_; ++j) d[j - 1] = chord_deviation(path_, loc_[j - 1], loc_[j]);
    return d;
  }

  int history_size() const noexcept { return history_size_; }
  std::size_t history_capacity() const noexcept { return static_cast<std::size_t>(hist_base_.size()); }
  std::size_t undo_size() const noexcept { return undo_.size(); }
  std::size_t undo_capacity() const noexcept { return undo_.capacity(); }
  /// Path segments the joint searches have looked at since the start: the work of the steps,
  /// which stays bounded per step however long the path grows.
  long segments_visited() const noexcept { return segments_visited_; }
  /// Angles (N x 2), base and (if tracked) section deviations of history entry i.
  void history_angles(int i, Eigen::Ref<Angles> out) const noexcept {
    cosines_to_angles(Eigen::Map<const JointCosines>(hist_cosines_.row(i).data(), n_, 4), out);
  }
  double history_base(int i) const noexcept { return hist_base_[i]; }
  auto history_deviation(int i) const noexcept { return hist_deviation_.row(i); }
  /// Joint points of history entry i, exactly as they were on the path. Valid for the entries
  /// recorded since the last aim (an aim re-lays the path those before it may refer to).
  void history_joints(int i, Eigen::Ref<Points> out) const noexcept {
    for (int j = 0; j <= n_; ++j) out.row(j) = path_.at({hist_segment_(i, j), hist_t_(i, j)}).transpose();
  }

  // -- the modes of docs/design.md §5.3 -------------------------------------------------------------

  /// Mode 1: advance `step` mm along the distal section's direction.
  StepResult advance(double step) noexcept {
    if (!(std::isfinite(step) && step > 0)) return invalid(step);
    return move_tip_to(tip() + step * tip_direction());
  }

  /// Mode 2: advance `step` mm in `direction` (base frame, any non-zero length).
  StepResult steer(const Vec3& direction, double step) noexcept {
    const double norm = direction.stableNorm();
    if (!(std::isfinite(norm) && norm > 0)) return invalid(norm);
    if (!(std::isfinite(step) && step > 0)) return invalid(step);
    return move_tip_to(tip() + (step / norm) * direction);
  }

  /// Mode 2 as a joystick gives it: yaw/pitch (rad) relative to the distal frame, then `step` mm.
  StepResult steer_relative(double yaw, double pitch, double step) noexcept {
    if (!(std::isfinite(yaw) && std::isfinite(pitch))) return invalid(std::isfinite(yaw) ? pitch : yaw);
    return steer(tip_frame_ * detail::joint_direction(yaw, pitch), step);
  }

  /// The primitive of every advancing mode: the tip moves to `target` (appended to the path)
  /// and every joint slides along the path behind it.
  StepResult move_tip_to(const Vec3& target) noexcept { return move_tip_to(target, false); }

 private:
  /// move_tip_to; `straight_on`: the target continues the last path segment's line (see Path::push).
  StepResult move_tip_to(const Vec3& target, bool straight_on) noexcept {
    const int step = history_size_;
    if (!target.allFinite()) return invalid(target.norm());
    const Vec3 move = target - tip();
    if (!(move.norm() >= min_step)) return invalid(move.norm());
    // Forward only: a tip moving back would fold the path onto itself. Going back is retract.
    if (!(move.dot(tip_direction()) > 0.0)) {
      const double angle = std::atan2(move.cross(tip_direction()).norm(), move.dot(tip_direction()));
      return {Status::backward, step, n_, Axis::yaw, angle, pi / 2};
    }
    if (path_.full()) return full(0);
    if (history_full()) return full(2);
    const std::size_t old_size = path_.size();
    path_.push(target, straight_on);
    const int trial_exit = extended_rail_exit(rail_exit_, static_cast<int>(old_size));
    trial_loc_[n_] = path_.end();
    trial_joints_.row(n_) = target.transpose();
    for (int j = n_ - 1; j >= 0; --j) {
      trial_loc_[j] = loc_[j];
      const Vec3 centre = trial_joints_.row(j + 1).transpose();
      if (!place_behind(path_, centre, trial_loc_[j + 1], m_.lengths[j], trial_loc_[j], &segments_visited_)) {
        path_.truncate(old_size);
        return {Status::unreachable, step, j + 1, Axis::yaw, 0.0, m_.lengths[j]};  // joint j+1 sits at a_j
      }
      trial_joints_.row(j) = path_.at(trial_loc_[j]).transpose();
    }
    const StepResult checked = check_trial(step, trial_exit);
    if (!checked.ok()) {
      path_.truncate(old_size);
      return checked;
    }
    commit(trial_exit);
    return {Status::ok, step};
  }

 public:
  /// Mode 4: turn the distal section about its joint (joint N) to point along `direction`; the
  /// path is re-laid from joint N along the new direction (the cut-off tail is kept so that
  /// retract restores it).
  StepResult aim(const Vec3& direction) noexcept {
    const int step = history_size_;
    const double norm = direction.stableNorm();
    if (!(std::isfinite(norm) && norm > 0)) return invalid(norm);
    const PathLocation cut = loc_[n_ - 1];
    const std::size_t tail = path_.size() - static_cast<std::size_t>(cut.segment + 1);
    if (path_.size() + 2 > path_.capacity()) return full(0);
    if (undo_.size() + tail > undo_.capacity()) return full(1);
    if (history_full()) return full(2);
    trial_joints_ = joints_;
    trial_joints_.row(n_) = joints_.row(n_ - 1) + (m_.lengths[n_ - 1] / norm) * direction.transpose();
    joints_to_cosines(trial_joints_, trial_cosines_, trial_tip_frame_);
    const LimitViolation v = check_limits(m_, cos_limits_, trial_cosines_);
    if (!v.ok()) return {Status::angle_limit, step, v.joint, v.axis, v.value, v.limit};

    for (std::size_t i = static_cast<std::size_t>(cut.segment + 1); i < path_.size(); ++i)
      undo_.push(path_[i]);
    path_.truncate(cut.segment + 1);
    int exit = std::min(rail_exit_, cut.segment);
    const Vec3 joint = trial_joints_.row(n_ - 1).transpose();
    const bool split = cut.t > 0.0;
    if (split) {
      path_.push(joint);
      exit = extended_rail_exit(exit, static_cast<int>(path_.size()) - 1);
    }
    path_.push(trial_joints_.row(n_).transpose());
    exit = extended_rail_exit(exit, static_cast<int>(path_.size()) - 1);
    // Joints on the split segment keep their points: their t scales to the shorter segment.
    for (int j = 0; j < n_; ++j) {
      trial_loc_[j] = loc_[j];
      if (split && loc_[j].segment == cut.segment) trial_loc_[j].t = j == n_ - 1 ? 1.0 : loc_[j].t / cut.t;
    }
    trial_loc_[n_] = path_.end();
    for (int j = 0; j <= n_; ++j) trial_joints_.row(j) = path_.at(trial_loc_[j]).transpose();
    commit(exit, cut.segment + 1);
    return {Status::ok, step};
  }

  /// Mode 5: step back `steps` entries of the history, restoring path, joints and angles.
  StepResult retract(int steps) noexcept {
    if (steps < 0 || steps > history_size_ - 1)
      return {Status::history,
              history_size_,
              0,
              Axis::yaw,
              static_cast<double>(steps),
              static_cast<double>(history_size_ - 1)};
    for (int s = 0; s < steps; ++s) {
      const int cur = history_size_ - 1, prev = cur - 1;
      const int undo_cur = static_cast<int>(hist_counts_(cur, 2)),
                undo_prev = static_cast<int>(hist_counts_(prev, 2));
      if (undo_cur > undo_prev) {  // an aim: put the cut-off tail back
        path_.truncate(static_cast<std::size_t>(hist_counts_(cur, 3)));
        for (int i = undo_prev; i < undo_cur; ++i) path_.push(undo_[i]);
        undo_.truncate(undo_prev);
      }
      path_.truncate(static_cast<std::size_t>(hist_counts_(prev, 0)));
      history_size_ = cur;
    }
    load(history_size_ - 1);
    return {Status::ok, history_size_ - 1};
  }

  /// Mode 3: pass through every target in turn, landing exactly on each. A leg of length d
  /// (from where the tip is to the next target) takes n = leg_steps(d, step) equal steps of d / n
  /// mm, so targets spaced at a multiple of the step leave no sliver step behind; a target closer
  /// than `min_step` to the tip counts as reached (no step). Refused up front, before any step:
  /// a non-finite target, a target beyond the reach of the rail and the arm (`out_of_reach`), and
  /// more steps in all than `max_follow_steps` (`too_many_steps`). Then it stops at the first
  /// refused step, which names the step and (`target`) the target being approached.
  /// `target_index` says which target that was and `steps_taken` how many steps were committed.
  StepResult follow(const Eigen::Ref<const Points>& targets, double step, int& target_index,
                    int& steps_taken) noexcept {
    FollowCursor cursor;
    const StepResult r = follow(targets, step, cursor);
    target_index = cursor.target;
    steps_taken = static_cast<int>(cursor.steps_taken);
    return r;
  }

  /// Where a follow stands between the slices of it that `follow(targets, step, cursor, ...)`
  /// takes (a caller may run a long follow in slices, to show progress or to stop it).
  struct FollowCursor {
    int target = 0;                 ///< the target being approached (targets.rows() when done)
    long steps_taken = 0;           ///< steps committed by this follow so far
    double total_steps = 0;         ///< steps the whole follow takes (known once it has started)
    bool started = false;           ///< the up-front checks are done
    long leg_step = 0;              ///< steps of the current leg taken
    long leg_steps = -1;            ///< steps the current leg takes (-1: the leg has not started)
    Vec3 leg_start = Vec3::Zero();  ///< where the tip was when the current leg started
    bool done(const Eigen::Ref<const Points>& targets) const noexcept { return target >= targets.rows(); }
  };

  /// Mode 3 in slices: takes at most `max_steps` more steps of the follow that `cursor` holds
  /// (a new cursor starts one), returning ok when the slice is done; `cursor.done(targets)` says
  /// whether the follow is. The targets and step must be the same for every slice.
  StepResult follow(const Eigen::Ref<const Points>& targets, double step, FollowCursor& cursor,
                    long max_steps = std::numeric_limits<long>::max()) noexcept {
    if (!cursor.started) {
      if (!(std::isfinite(step) && step > 0)) return invalid(step);
      const StepResult checked = check_follow(targets, step, cursor);
      if (!checked.ok()) return checked;
      cursor.started = true;
    }
    for (long budget = max_steps; !cursor.done(targets); ++cursor.target, cursor.leg_steps = -1) {
      const Vec3 target = targets.row(cursor.target).transpose();
      if (cursor.leg_steps < 0) {
        cursor.leg_start = tip();
        cursor.leg_step = 0;
        cursor.leg_steps = static_cast<long>(leg_steps((target - cursor.leg_start).norm(), step));
      }
      const Vec3 gap = target - cursor.leg_start;
      while (cursor.leg_step < cursor.leg_steps) {
        if (budget-- <= 0) return {Status::ok, history_size_ - 1};
        const long k = cursor.leg_step + 1;
        // Each point from the leg's start (no drift), the last exactly the target.
        const Vec3 point = k == cursor.leg_steps
                               ? target
                               : Vec3(cursor.leg_start + (static_cast<double>(k) / cursor.leg_steps) * gap);
        StepResult r = move_tip_to(point, k > 1);  // the leg's inner points lie on one line
        if (!r.ok()) {
          r.target = cursor.target;
          return r;
        }
        cursor.leg_step = k;
        ++cursor.steps_taken;
      }
    }
    return {Status::ok, history_size_ - 1};
  }

  /// Steps follow(targets, step) takes from the tip now: the sum of leg_steps over its legs (a
  /// whole number as a double; NaN for a non-finite target or step).
  double follow_steps(const Eigen::Ref<const Points>& targets, double step) const noexcept {
    double total = 0.0;
    Vec3 from = tip();
    for (Eigen::Index i = 0; i < targets.rows(); ++i) {
      const Vec3 target = targets.row(i).transpose();
      const double n = leg_steps((target - from).norm(), step);
      if (n > 0) from = target;  // a leg of no step leaves the tip where it is
      total += n;
    }
    return std::isfinite(step) && step > 0 && targets.allFinite() ? total
                                                                  : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  /// The up-front checks of a follow (every target finite and within reach, the step count
  /// within its bound); records the count in the cursor.
  StepResult check_follow(const Eigen::Ref<const Points>& targets, double step,
                          FollowCursor& cursor) const noexcept {
    for (Eigen::Index i = 0; i < targets.rows(); ++i) {
      const Vec3 target = targets.row(i).transpose();
      StepResult r = target.allFinite() ? StepResult{} : invalid(target.norm());
      const double excess = target.allFinite() ? reach_excess(m_, target) : 0.0;
      if (excess > min_step) r = {Status::out_of_reach, history_size_, 0, Axis::yaw, excess, m_.arm_length()};
      if (!r.ok()) {
        r.target = cursor.target = static_cast<int>(i);
        return r;
      }
    }
    cursor.total_steps = follow_steps(targets, step);
    if (cursor.total_steps > max_follow_steps)
      return {Status::too_many_steps, history_size_, 0, Axis::yaw, cursor.total_steps, max_follow_steps};
    return {Status::ok, history_size_ - 1};
  }

  StepResult invalid(double value) const noexcept {
    return {Status::invalid_input, history_size_, 0, Axis::yaw, value, 0.0};
  }
  /// A full buffer: 0 the path, 1 the undo room, 2 the history.
  StepResult full(int which) const noexcept {
    const std::size_t capacity = which == 0   ? path_.capacity()
                                 : which == 1 ? undo_.capacity()
                                              : history_capacity();
    return {Status::capacity,
            history_size_,
            0,
            Axis::yaw,
            static_cast<double>(which),
            static_cast<double>(capacity)};
  }
  bool history_full() const noexcept { return static_cast<Eigen::Index>(history_size_) >= hist_base_.size(); }

  bool on_rail_axis(const Vec3& p) const noexcept {
    constexpr double tolerance = 1e-9;
    return std::abs(p.x()) <= tolerance && std::abs(p.z() - m_.base_height) <= tolerance;
  }

  /// The rail exit after point `index` was appended: it moves on only while the path has never
  /// left the rail axis.
  int extended_rail_exit(int exit, int index) const noexcept {
    return exit == index - 1 && on_rail_axis(path_[index]) ? index : exit;
  }

  /// The checks of a trial arrangement: base on the rail part and within the stroke, angles
  /// within limits. Fills trial_cosines_.
  StepResult check_trial(int step, int trial_exit) noexcept {
    const PathLocation exit{trial_exit, 0.0};
    if (!at_or_behind(trial_loc_[0], exit)) {
      const double past = (path_.at(trial_loc_[0]) - path_[trial_exit]).norm();
      return {Status::rail_exit, step, 1, Axis::yaw, past, m_.arm_length()};
    }
    const double base = trial_joints_(0, 1) - base_point(m_, 0.0).y();
    constexpr double slack = 1e-9;
    if (!(base >= -slack && base <= m_.rail_stroke + slack))
      return {Status::stroke, step, 1, Axis::yaw, base, m_.rail_stroke};
    joints_to_cosines(trial_joints_, trial_cosines_, trial_tip_frame_);
    const LimitViolation v = check_limits(m_, cos_limits_, trial_cosines_);
    if (!v.ok()) return {Status::angle_limit, step, v.joint, v.axis, v.value, v.limit};
    return {Status::ok, step};
  }

  /// Makes the trial arrangement current and appends it to the history. `cut` is the path size
  /// an aim cut the path back to (-1 for other steps).
  void commit(int exit, int cut = -1) noexcept {
    loc_.swap(trial_loc_);
    joints_.swap(trial_joints_);
    cosines_.swap(trial_cosines_);
    angles_current_ = false;
    tip_frame_ = trial_tip_frame_;
    base_ = joints_(0, 1) - base_point(m_, 0.0).y();
    rail_exit_ = exit;
    record(cut);
  }

  void record(int cut) noexcept {
    const int i = history_size_++;
    hist_cosines_.row(i) = Eigen::Map<const Eigen::RowVectorXd>(cosines_.data(), 4 * n_);
    hist_base_[i] = base_;
    for (int j = 0; j <= n_; ++j) {
      hist_segment_(i, j) = loc_[j].segment;
      hist_t_(i, j) = loc_[j].t;
    }
    hist_counts_(i, 0) = static_cast<int>(path_.size());
    hist_counts_(i, 1) = rail_exit_;
    hist_counts_(i, 2) = static_cast<int>(undo_.size());
    hist_counts_(i, 3) = cut;
    if (options_.track_deviation)
      for (int j = 1; j <= n_; ++j) hist_deviation_(i, j - 1) = chord_deviation(path_, loc_[j - 1], loc_[j]);
    else
      hist_deviation_.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
  }

  void load(int i) noexcept {
    cosines_ = Eigen::Map<const JointCosines>(hist_cosines_.row(i).data(), n_, 4);
    angles_current_ = false;
    base_ = hist_base_[i];
    for (int j = 0; j <= n_; ++j) {
      loc_[j] = {hist_segment_(i, j), hist_t_(i, j)};
      joints_.row(j) = path_.at(loc_[j]).transpose();
    }
    rail_exit_ = hist_counts_(i, 1);
    tip_frame_ = tip_rotation(m_, angles());
  }

  Manipulator m_;
  int n_;
  PlannerOptions options_;
  Path path_;
  Path undo_;  // path tails cut off by aim, for retract (a stack of points)
  long segments_visited_ = 0;
  int rail_exit_ = 1;  // index of the last path point on the rail axis

  std::vector<PathLocation> loc_, trial_loc_;
  Points joints_, trial_joints_;
  JointCosines cosines_, trial_cosines_;  // the angles as (cos a, sin a, cos t, sin t)
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> cos_limits_;
  mutable Angles angles_;  // cosines_ as angles, when angles_current_
  mutable bool angles_current_ = true;
  Mat3 tip_frame_ = Mat3::Identity(), trial_tip_frame_ = Mat3::Identity();  // R_N, for steering
  double base_ = 0.0;

  int history_size_ = 0;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> hist_cosines_;
  Eigen::VectorXd hist_base_;
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> hist_segment_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> hist_t_;
  Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>
      hist_counts_;  // path size, rail exit, undo size, cut
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> hist_deviation_;
};

}  // namespace serpentine
