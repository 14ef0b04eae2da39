#pragma once
// A set-point stream for continuous motion (docs/design.md §15): an online source (a
// plan, the teleop executor) extends it waypoint by waypoint with the absolute targets of
// every axis (counts, as `arrangement_targets` makes them); every control period it yields one
// set-point per axis (cyclic synchronous position, 0x607A every SYNC), continuous in velocity,
// within every axis' velocity and acceleration limits, passing through every waypoint, and
// always able to stop within those limits at the end of what it has been given.
//
// API (all of it noexcept and allocation-free after construction):
//   SetpointStream s(max_velocity, max_acceleration, start, options);  // limits in counts/s,
//                                  // counts/s^2 (DriveLimits); start = where the axes are now
//   s.push(targets)   -> StreamStatus   // one more waypoint; `full` when `options.capacity`
//                                       // waypoints are held (push again after next())
//   s.end()           // no more waypoints for now: the last one becomes reachable (a stop);
//                     // later pushes start a new run from it (the axes stop there first)
//   s.halt()          // decelerate along the path as hard as the limits allow, from this
//                     // period on; the waypoints not reached are kept (so a full stream
//                     // stays full while halted)
//   s.resume()        // after halt(): continue along the path from where the axes stopped
//   s.next(position, velocity)  // advance one period: the set-points (counts, as doubles:
//                     // round them for 0x607A) and the axis velocities (counts/s, for 0x60B1)
//   s.moving(), s.halted(), s.pending(), s.time(), s.rest_time(), s.reset(start)
//
// Look-ahead. A waypoint's tangent depends on the waypoint after it (trajectory_path.hpp), so
// the path up to waypoint k is final once waypoint k+1 has been pushed (or end() called): the
// stream plans to stop at the last waypoint whose path is final and replans (one backward pass
// over the window) each time the window grows. It never moves along path that could still
// change, and it is always on a trajectory that stops within the limits where the final path
// ends: when the source falls silent the axes come to rest at the last final waypoint, with
// no limit broken. A source that wants the arm not to slow down pushes waypoints far enough
// ahead: the braking distance at speed v is about v^2 / (2 A) of the busiest axis.
//
// Method. Time-optimal path parametrisation by reachability analysis on a grid (the phase
// plane of trajectory_phase_plane.hpp): `grid` points per segment; a backward pass from the end
// of the final path gives, at every grid point, the largest s-dot^2 from which the rest can
// still be brought to rest; the forward pass, one grid interval at a time as the axes get
// there, takes the largest path acceleration that stays under that bound (bang-bang: the
// time-optimal choice for these constraints). The path acceleration is constant over a grid
// interval, so position, velocity and the path speed are continuous; the axis accelerations
// jump at grid points (no jerk limit). The limits are checked at the grid points; between them
// the path's derivatives change a little, which `margin` (the share of every limit the plan
// uses, 0.97 by default) absorbs (test_setpoint_stream.cpp checks the true limits on every
// sample). A change (push, end, halt, resume) re-anchors the current grid interval at the
// current position and speed, so it takes effect within the period.
//
// Halt. The hardest braking along the path that every axis' acceleration allows (the lower
// end of the phase-plane acceleration range), started at the current point; the axes stop
// on the path, in a distance of about v^2 / (2 A) of the busiest axis.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "serpentine/trajectory_path.hpp"
#include "serpentine/trajectory_phase_plane.hpp"

namespace serpentine {

struct StreamOptions {
  double period = 1e-3;  ///< s: the control (SYNC) period, one set-point each
  int capacity = 64;     ///< waypoints held at once (the look-ahead window); >= 2
  int grid = 16;         ///< phase-plane grid points per segment; >= 1
  double margin = 0.97;  ///< share of every velocity and acceleration limit the plan uses, (0, 1]
};

enum class StreamStatus : int {
  ok = 0,
  duplicate,   ///< the waypoint equals the last one: nothing to add (not an error)
  full,        ///< `capacity` waypoints are held: push it again after next()
  wrong_size,  ///< not one target per axis
  non_finite,  ///< a NaN or infinite target
  // Said by the Controller's push_waypoint (controller.hpp), never by the stream itself:
  out_of_limits,  ///< a target outside the axis' software position limits (0x607D)
  not_streaming,  ///< the controller takes no waypoints now (bring-up, finishing, stopped)
};

inline const char* status_name(StreamStatus status) noexcept {
  switch (status) {
    case StreamStatus::ok:
      return "ok";
    case StreamStatus::duplicate:
      return "waypoint equals the last one";
    case StreamStatus::full:
      return "stream full: capacity waypoints held";
    case StreamStatus::wrong_size:
      return "waypoint size differs from the number of axes";
    case StreamStatus::non_finite:
      return "non-finite waypoint target";
    case StreamStatus::out_of_limits:
      return "waypoint target outside the software position limits";
    case StreamStatus::not_streaming:
      return "the controller is not streaming (bring-up, finishing or stopped)";
  }
  return "?";
}

class SetpointStream {
 public:
  /// Limits in counts/s and counts/s^2 (> 0 and finite, one per axis); `start` = where the axes
  /// are, at rest. Throws std::invalid_argument naming the value at fault.
  template <class V, class A>
  SetpointStream(const V& max_velocity, const A& max_acceleration,
                 const Eigen::Ref<const Eigen::VectorXd>& start, const StreamOptions& options = {})
      : options_(options), axes_(start.size()) {
    std::ostringstream why;
    if (max_velocity.size() != axes_ || max_acceleration.size() != axes_)
      why << "limits: expected " << axes_ << " velocities and accelerations (one per axis of start), got "
          << max_velocity.size() << " and " << max_acceleration.size();
    for (Eigen::Index i = 0; i < max_velocity.size() && why.tellp() == 0; ++i)
      if (!(static_cast<double>(max_velocity[i]) > 0 && std::isfinite(static_cast<double>(max_velocity[i]))))
        why << "max_velocity[" << i << "] = " << max_velocity[i] << ": expected a finite value > 0 counts/s";
    for (Eigen::Index i = 0; i < max_acceleration.size() && why.tellp() == 0; ++i)
      if (!(static_cast<double>(max_acceleration[i]) > 0 &&
            std::isfinite(static_cast<double>(max_acceleration[i]))))
        why << "max_acceleration[" << i << "] = " << max_acceleration[i]
            << ": expected a finite value > 0 counts/s^2";
    if (why.tellp() == 0 && axes_ < 1) why << "start: expected at least one axis";
    if (why.tellp() == 0 && !start.allFinite()) why << "start: expected finite positions";
    if (why.tellp() == 0 && !(options.period > 0 && std::isfinite(options.period)))
      why << "period = " << options.period << ": expected a finite time > 0 s";
    if (why.tellp() == 0 && options.capacity < 2)
      why << "capacity = " << options.capacity << ": expected at least 2 waypoints";
    if (why.tellp() == 0 && (options.grid < 1 || options.grid > 4096))
      why << "grid = " << options.grid << ": expected 1 .. 4096 points per segment";
    if (why.tellp() == 0 && !(options.margin > 0 && options.margin <= 1))
      why << "margin = " << options.margin << ": expected 0 < margin <= 1";
    if (why.tellp() != 0) throw std::invalid_argument("set-point stream: " + why.str());
    top_velocity_.resize(axes_);
    velocity_.resize(axes_);
    acceleration_.resize(axes_);
    for (Eigen::Index i = 0; i < axes_; ++i) {
      top_velocity_[i] = static_cast<double>(max_velocity[i]);
      velocity_[i] = options.margin * static_cast<double>(max_velocity[i]);
      acceleration_[i] = options.margin * static_cast<double>(max_acceleration[i]);
    }
    const int w = options.capacity, g = options.grid;
    points_ = Eigen::MatrixXd::Zero(axes_, w);
    segments_.resize(w);
    for (PathSegment& s : segments_) {
      s.start = s.end = s.start_tangent = s.end_tangent = Eigen::VectorXd::Zero(axes_);
    }
    rest_start_.assign(w, 0);
    grid_.reserve(static_cast<std::size_t>(w) * g);
    for (int i = 0; i < w * g; ++i) grid_.emplace_back(axes_);
    bound_.assign(static_cast<std::size_t>(w) * g, 0.0);
    cap_.assign(static_cast<std::size_t>(w) * g, 0.0);
    here_ = phase_plane::PointLimits(axes_);
    slope_ = curvature_ = end_slope_ = end_curvature_ = peak_ = Eigen::VectorXd::Zero(axes_);
    mid_slope_ = mid_curvature_ = Eigen::VectorXd::Zero(axes_);
    chord_ = previous_chord_ = sample_position_ = Eigen::VectorXd::Zero(axes_);
    reset(start);
  }

  /// Forget every waypoint: the axes are at rest at `start` (same size as at construction).
  void reset(const Eigen::Ref<const Eigen::VectorXd>& start) noexcept {
    newest_ = 0, fixed_end_ = 0, segment_ = 0, grid_end_ = 1;
    points_.col(0) = start;
    rest_start_[0] = 1;
    ended_ = true;  // the start is a point of rest: the first segment starts from it
    halting_ = false, moving_ = false;
    u0_ = 0.0, x0_ = 0.0, x1_ = 0.0, tau_ = 0.0, duration_ = 0.0, step_ = 0.0, acceleration_s_ = 0.0;
    time_ = 0.0, rest_time_ = 0.0;
  }

  int axes() const noexcept { return static_cast<int>(axes_); }
  const StreamOptions& options() const noexcept { return options_; }

  /// One more waypoint: absolute targets of every axis, counts.
  StreamStatus push(const Eigen::Ref<const Eigen::VectorXd>& targets) noexcept {
    if (targets.size() != axes_) return StreamStatus::wrong_size;
    if (!targets.allFinite()) return StreamStatus::non_finite;
    const double h = path::segment_length(point(newest_), targets, top_velocity_);
    if (!(h > 0.0)) return StreamStatus::duplicate;
    if (newest_ - segment_ + 1 >= options_.capacity) return StreamStatus::full;
    const std::int64_t j = newest_;  // the new segment, from waypoint j to j + 1
    ++newest_;
    points_.col(slot(newest_)) = targets;
    PathSegment& s = segment(j);
    s.start = point(j);
    s.end = targets;
    s.length = h;
    chord_ = (s.end - s.start) / h;
    if (ended_) {
      s.start_tangent = chord_;
      rest_start_[slot(j)] = 1;
    } else {
      // Waypoint j is interior now: its tangent finishes segment j - 1.
      PathSegment& before = segment(j - 1);
      previous_chord_ = (before.end - before.start) / before.length;
      path::interior_tangent(previous_chord_, before.length, chord_, h, before.end_tangent);
      s.start_tangent = before.end_tangent;
      rest_start_[slot(j)] = 0;
      fix(j - 1);
    }
    ended_ = false;
    return StreamStatus::ok;
  }

  /// No more waypoints for now: the path to the last one is made final (ending along its
  /// chord), so the axes run to it and stop there.
  void end() noexcept {
    if (ended_) return;
    PathSegment& s = segment(newest_ - 1);
    s.end_tangent = (s.end - s.start) / s.length;
    ended_ = true;
    fix(newest_ - 1);
  }

  /// Brake along the path as hard as the limits allow, from now on.
  void halt() noexcept {
    if (halting_) return;
    halting_ = true;
    if (moving_) reanchor();
  }

  /// After halt(): go on along the path (the waypoints not yet reached are still there).
  void resume() noexcept {
    if (!halting_) return;
    halting_ = false;
    if (moving_) reanchor();
  }

  /// Advance one period; `position` gets the set-points (counts) and `velocity` the axis
  /// velocities (counts/s) at the end of it. Both must have one entry per axis.
  void next(Eigen::Ref<Eigen::VectorXd> position, Eigen::Ref<Eigen::VectorXd> velocity) noexcept {
    double left = options_.period;
    // Every pass either ends in this period or finishes a grid interval, of which the window
    // holds at most capacity * grid; the bound only guards against a non-advancing interval.
    const std::int64_t passes = static_cast<std::int64_t>(options_.capacity) * options_.grid + 4;
    for (std::int64_t pass = 0; pass < passes; ++pass) {
      if (!moving_ && !start_interval()) break;
      if (tau_ + left < duration_) {
        tau_ += left;
        left = 0.0;
        break;
      }
      left -= duration_ - tau_;
      arrive();
      if (!moving_) rest_time_ = time_ + (options_.period - left);
    }
    time_ += options_.period;
    sample(position, velocity);
  }

  bool moving() const noexcept { return moving_; }
  /// At rest after halt() (until resume()).
  bool halted() const noexcept { return halting_ && !moving_; }
  bool halting() const noexcept { return halting_; }
  /// Waypoints pushed and not yet passed (the one the axes run towards included).
  int pending() const noexcept { return static_cast<int>(newest_ - segment_) - (u0_ >= 1.0 ? 1 : 0); }
  /// At rest with nothing final left to drive along (every final waypoint reached).
  bool idle() const noexcept { return !moving_ && (segment_ >= fixed_end_) && !halting_; }
  /// Stream time, s: periods advanced times the period.
  double time() const noexcept { return time_; }
  /// The instant the axes last came to rest, s of stream time (0 before they first moved).
  double rest_time() const noexcept { return rest_time_; }

 private:
  int slot(std::int64_t index) const noexcept { return static_cast<int>(index % options_.capacity); }
  Eigen::MatrixXd::ColXpr point(std::int64_t index) noexcept { return points_.col(slot(index)); }
  PathSegment& segment(std::int64_t index) noexcept { return segments_[slot(index)]; }
  std::size_t grid_slot(std::int64_t segment, int g) const noexcept {
    return static_cast<std::size_t>(slot(segment)) * options_.grid + g;
  }
  double bound_at(std::int64_t segment, int g) const noexcept {
    if (g == options_.grid) ++segment, g = 0;
    if (segment >= fixed_end_) return 0.0;
    return bound_[grid_slot(segment, g)];
  }

  // Segment j's path is final: its grid points' limits, then the backward pass.
  void fix(std::int64_t j) noexcept {
    const PathSegment& s = segment(j);
    const int g_count = options_.grid;
    const double step = s.length / g_count;
    for (int g = 0; g < g_count; ++g) {
      interval_limits(s, static_cast<double>(g) / g_count, static_cast<double>(g + 1) / g_count, step,
                      grid_[grid_slot(j, g)]);
      cap_[g + 1 < g_count ? grid_slot(j, g + 1) : grid_slot(j + 1, 0)] =
          phase_plane::end_velocity_bound(peak_, velocity_);
    }
    fixed_end_ = j + 1;
    backward();
    if (moving_) reanchor();
  }

  // The phase-plane limits of the interval [from, to] of `s` (length `step` in s).
  void interval_limits(const PathSegment& s, double from, double to, double step,
                       phase_plane::PointLimits& out) noexcept {
    path::evaluate(s, from, nullptr, &slope_, &curvature_);
    path::evaluate(s, 0.5 * (from + to), nullptr, &mid_slope_, &mid_curvature_);
    path::evaluate(s, to, nullptr, &end_slope_, &end_curvature_);
    path::peak_slope(s, from, to, peak_);
    phase_plane::point_limits(slope_, curvature_, mid_slope_, mid_curvature_, end_slope_, end_curvature_,
                              peak_, step, velocity_, acceleration_, out);
  }

  // From the end of the final path (at rest) back to the end of the current grid interval.
  void backward() noexcept {
    const int g_count = options_.grid;
    double next = 0.0;  // at the end of the final path
    for (std::int64_t j = fixed_end_ - 1; j >= segment_; --j) {
      const double step = segment(j).length / g_count;
      const int g_low = j == segment_ ? grid_end_ : 0;
      for (int g = g_count - 1; g >= g_low; --g) {
        double b =
            std::min(phase_plane::stoppable_x(grid_[grid_slot(j, g)], step, next), cap_[grid_slot(j, g)]);
        if (g == 0 && rest_start_[slot(j)] && j != segment_) b = 0.0;
        bound_[grid_slot(j, g)] = b;
        next = b;
      }
    }
  }

  // The current point (segment_, u at tau_) becomes the start of the current interval, with the
  // current speed, and the interval to grid point grid_end_ is planned again from there.
  void reanchor() noexcept {
    const double ds = std::min(step_, std::sqrt(x0_) * tau_ + 0.5 * acceleration_s_ * tau_ * tau_);
    const double speed = std::max(0.0, std::sqrt(x0_) + acceleration_s_ * tau_);
    u0_ = std::min(u0_ + ds / segment(segment_).length, static_cast<double>(grid_end_) / options_.grid);
    x0_ = speed * speed;
    tau_ = 0.0;
    moving_ = false;
    start_interval();
  }

  // Plans the interval from (segment_, u0_) with x0_ to grid point grid_end_; false when the
  // axes cannot move (end of the final path, or halted at rest).
  bool start_interval() noexcept {
    const int g_count = options_.grid;
    if (grid_end_ > g_count || u0_ >= 1.0) {  // at the end of segment_: on to the next one
      if (segment_ + 1 > fixed_end_) return false;
      ++segment_, grid_end_ = 1, u0_ = 0.0;
    }
    if (segment_ >= fixed_end_) return false;
    if (halting_ && x0_ <= 0.0) return false;
    const PathSegment& s = segment(segment_);
    const double u_end = static_cast<double>(grid_end_) / g_count;
    step_ = (u_end - u0_) * s.length;
    if (!(step_ > 0.0)) {  // already at the grid point
      u0_ = u_end, ++grid_end_;
      return start_interval();
    }
    interval_limits(s, u0_, u_end, step_, here_);
    const phase_plane::AccelerationRange range = phase_plane::acceleration_range(here_, x0_);
    const double next_bound = bound_at(segment_, grid_end_);
    double a;
    if (halting_) {
      a = range.lo;
    } else {
      const double to_bound = (next_bound - x0_) / (2.0 * step_);
      a = std::max(std::min(range.hi, to_bound), range.lo);
    }
    double x1 = x0_ + 2.0 * step_ * a;
    u1_ = u_end;
    if (!halting_) x1 = std::min(x1, next_bound);
    if (!(x1 > 0.0)) {
      x1 = 0.0;
      if (halting_) {  // stops inside the interval, after x0 / (2 |a|)
        const double stop = std::isfinite(a) && a < 0.0 ? x0_ / (-2.0 * a) : 0.0;
        step_ = std::min(step_, stop);
        u1_ = u0_ + step_ / s.length;
      }
    }
    x1_ = x1;
    const double speeds = std::sqrt(x0_) + std::sqrt(x1_);
    if (!(speeds > 0.0) || !(step_ > 0.0)) {
      if (halting_) x0_ = 0.0;
      return false;
    }
    acceleration_s_ = (x1_ - x0_) / (2.0 * step_);
    duration_ = 2.0 * step_ / speeds;
    tau_ = 0.0;
    moving_ = true;
    return true;
  }

  // The end of the current interval is reached.
  void arrive() noexcept {
    moving_ = false;
    tau_ = 0.0;
    x0_ = x1_;
    const bool at_grid = u1_ >= static_cast<double>(grid_end_) / options_.grid;
    u0_ = at_grid ? static_cast<double>(grid_end_) / options_.grid : u1_;
    if (at_grid) ++grid_end_;
    step_ = 0.0, acceleration_s_ = 0.0, duration_ = 0.0;
    if (x0_ > 0.0 || !halting_) moving_ = start_interval();
  }

  void sample(Eigen::Ref<Eigen::VectorXd> position, Eigen::Ref<Eigen::VectorXd> velocity) noexcept {
    std::int64_t j = segment_;
    double u = u0_, speed = 0.0;
    if (moving_) {
      const double ds = std::min(step_, std::sqrt(x0_) * tau_ + 0.5 * acceleration_s_ * tau_ * tau_);
      speed = std::max(0.0, std::sqrt(x0_) + acceleration_s_ * tau_);
      u = std::min(u0_ + ds / segment(j).length, u1_);
    }
    if (j >= fixed_end_) {  // at rest on a waypoint beyond the final path
      position = point(j);
      velocity.setZero();
      return;
    }
    path::evaluate(segment(j), u, &sample_position_, &slope_, nullptr);
    position = sample_position_;
    velocity = slope_ * speed;
  }

  StreamOptions options_;
  Eigen::Index axes_;
  Eigen::VectorXd top_velocity_;                // the limits themselves: the parameter's unit
  Eigen::VectorXd velocity_, acceleration_;     // the share of them the plan uses
  Eigen::MatrixXd points_;                      // waypoints, a ring of `capacity` columns
  std::vector<PathSegment> segments_;           // segment j from waypoint j to j + 1, same ring
  std::vector<char> rest_start_;                // segment j starts from rest (a run's first)
  std::vector<phase_plane::PointLimits> grid_;  // grid points of the segments, same ring
  std::vector<double> bound_;                   // largest stoppable s-dot^2 at each grid point
  std::vector<double> cap_;  // the velocity bound on s-dot^2 there from the interval ending there
  phase_plane::PointLimits here_;
  Eigen::VectorXd slope_, curvature_, mid_slope_, mid_curvature_, end_slope_, end_curvature_, peak_;
  Eigen::VectorXd chord_, previous_chord_, sample_position_;
  std::int64_t newest_ = 0;     // absolute index of the newest waypoint
  std::int64_t fixed_end_ = 0;  // segments before it are final
  std::int64_t segment_ = 0;    // the segment the axes are on
  int grid_end_ = 1;            // grid index (1 .. grid) the current interval ends at
  bool ended_ = true, halting_ = false, moving_ = false;
  double u0_ = 0.0, u1_ = 0.0;         // local parameter of the interval's start and end
  double x0_ = 0.0, x1_ = 0.0;         // s-dot^2 there
  double step_ = 0.0;                  // the interval's length in s
  double acceleration_s_ = 0.0;        // s-ddot over it
  double duration_ = 0.0, tau_ = 0.0;  // s: its length in time and how far into it
  double time_ = 0.0, rest_time_ = 0.0;
};

}  // namespace serpentine
