#pragma once
// Time parametrisation of a whole plan (docs/design.md §15): from the axis set-points of a
// sequence of arrangements (counts, as `arrangement_targets` makes them) and every axis'
// velocity and acceleration limits, the axis set-points of every control period of a motion
// that passes through every arrangement without stopping, continuous in velocity, within the
// limits, and close to time-optimal.
//
// It is the set-point stream (setpoint_stream.hpp) given the whole plan at once: with every
// set-point in its window, its backward pass covers the whole path, so the result is the
// time-optimal traversal of that path up to the grid and the margin (a trajectory only ever
// brakes where the end of the path, or a limit ahead, requires it). The path is the C1
// Hermite curve of trajectory_path.hpp: it passes exactly through every set-point, and between
// two set-points every axis moves monotonically between their values (the arm passes from one
// arrangement to the next; bench/run.py measures how far its joints stray from the
// follow-the-leader path between them: the Hermite curve is within a few micrometres of the
// straight line in axis space that plan steps take).
//
// Measured (helix of the prototype, 200 set-points, 1 ms period, grid 16, margin 0.97; bench/run.py
// and tests/test_trajectory.py): 19.68 s, 1.031 x the optimum of toppra 0.6 (19.09 s, cubic
// spline through the same set-points, 2001 grid points; the ratio is the margin: with
// margin 1 it is about 1.00); stop-and-go takes 61.24 s. No stop mid-path; every joint within
// 0.038 mm of the follow-the-leader path. About 0.2 s of computation for the whole helix.
//
// Setup-time code: it allocates the result and throws std::invalid_argument on bad input.

#include <Eigen/Core>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "serpentine/setpoint_stream.hpp"

namespace serpentine {

/// The set-points of every control period of a continuous motion.
struct Trajectory {
  double period = 0.0;         ///< s between samples
  Eigen::MatrixXd positions;   ///< axes x samples, counts; sample 0 = the first set-point
  Eigen::MatrixXd velocities;  ///< axes x samples, counts/s
  double duration = 0.0;       ///< s: when the axes come to rest on the last set-point
  /// Samples n with 0 < n < last where every axis is at rest: stops mid-path (0 for a plan
  /// without a reversal of every axis at once).
  int stops = 0;
  /// s, per set-point: the end of the period in which the axes passed it (0 for the first, and
  /// for a set-point equal to the one before it, that one's); the Controller's continuous mode
  /// completes step k a SYNC or two after its pass_time[k] (controller_stream.hpp).
  std::vector<double> pass_time;
};

/// The trajectory through the columns of `setpoints` (axes x K, counts), within `max_velocity`
/// (counts/s) and `max_acceleration` (counts/s^2) of every axis, sampled every `options.period`
/// (`options.capacity` is ignored: the whole plan is the window). Repeated set-points are
/// passed once; a single set-point gives one sample at rest.
template <class V, class A>
Trajectory time_parametrise(const V& max_velocity, const A& max_acceleration,
                            const Eigen::MatrixXd& setpoints, StreamOptions options = {}) {
  if (setpoints.cols() < 1) throw std::invalid_argument("time_parametrise: expected at least one set-point");
  for (Eigen::Index k = 0; k < setpoints.cols(); ++k)
    if (!setpoints.col(k).allFinite()) {
      std::ostringstream why;
      why << "time_parametrise: set-point " << k << " is not finite";
      throw std::invalid_argument(why.str());
    }
  options.capacity = static_cast<int>(std::max<Eigen::Index>(2, setpoints.cols() + 1));
  SetpointStream stream(max_velocity, max_acceleration, setpoints.col(0), options);
  std::vector<Eigen::Index> waypoint(static_cast<std::size_t>(setpoints.cols()), 0);  // of each set-point
  Eigen::Index pushed = 0;
  for (Eigen::Index k = 1; k < setpoints.cols(); ++k) {
    if (stream.push(setpoints.col(k)) == StreamStatus::ok) ++pushed;
    waypoint[static_cast<std::size_t>(k)] = pushed;
  }
  stream.end();
  std::vector<double> passed_at(static_cast<std::size_t>(pushed) + 1, 0.0);  // of each waypoint
  Eigen::Index passed = 0;
  const Eigen::Index axes = setpoints.rows();
  std::vector<double> p(setpoints.col(0).data(), setpoints.col(0).data() + axes), v(axes, 0.0);
  Eigen::VectorXd position(axes), velocity(axes);
  Trajectory out;
  out.period = options.period;
  constexpr long most_periods = 100000000;  // a guard: a motion that long is a fault
  for (long n = 0; !stream.idle(); ++n) {
    if (n == most_periods) throw std::runtime_error("time_parametrise: no end after 1e8 periods");
    stream.next(position, velocity);
    for (; passed < pushed - stream.pending(); ++passed)
      passed_at[static_cast<std::size_t>(passed) + 1] = stream.time();
    if (!stream.moving() && !stream.idle()) ++out.stops;
    p.insert(p.end(), position.data(), position.data() + axes);
    v.insert(v.end(), velocity.data(), velocity.data() + axes);
  }
  const Eigen::Index samples = static_cast<Eigen::Index>(p.size()) / axes;
  out.positions = Eigen::Map<Eigen::MatrixXd>(p.data(), axes, samples);
  out.velocities = Eigen::Map<Eigen::MatrixXd>(v.data(), axes, samples);
  out.duration = stream.rest_time();
  for (const Eigen::Index w : waypoint) out.pass_time.push_back(passed_at[static_cast<std::size_t>(w)]);
  return out;
}

}  // namespace serpentine
