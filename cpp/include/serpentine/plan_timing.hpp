#pragma once
// When a plan's motion passes each of its steps (the plan file's time_s column and its
// motion_duration_s, design §8): computed here for the writer, and again by the reader, which
// refuses a file whose times disagree.
//
// Stop and go, step k ends when the durations of steps 1 .. k have passed. Continuously, the
// times are those of the set-point stream (setpoint_stream.hpp) fed the way the Controller's
// plan mode feeds it (CSP_API.md): the start is where the axes are, and before every SYNC
// period every step the window has room for is pushed (end() after the last); step k is passed
// at the end of the period in which the stream passes its targets. A repeated step is passed
// with the one it repeats. The window (`capacity`) matters: the stream only brakes for the end
// of what it holds, so a small window is slower than time_parametrise's whole-plan one.
//
// Setup-time code: it allocates and throws std::invalid_argument on bad options.

#include <Eigen/Core>
#include <stdexcept>
#include <string>

#include "serpentine/motion.hpp"
#include "serpentine/setpoint_stream.hpp"

namespace serpentine {

struct PlanTiming {
  Eigen::VectorXd time;  ///< s, per step: when the motion passes it (step 0: 0)
  double duration = 0;   ///< s: when the motion is at rest on the last step
};

/// Stop and go: the step durations summed.
inline PlanTiming stop_and_go_timing(const Eigen::VectorXd& duration) {
  PlanTiming out;
  out.time.resize(duration.size());
  double t = 0;
  for (Eigen::Index k = 0; k < duration.size(); ++k) out.time[k] = t += duration[k];
  out.duration = t;
  return out;
}

/// Continuous: the stream with `options` through the rows of `target` (steps x axes, counts),
/// within `limits`' velocities and accelerations. At most `most_periods` periods (a guard
/// against a motion that would take days: std::invalid_argument beyond it).
inline PlanTiming continuous_timing(const DriveLimits& limits, const CountMatrix& target,
                                    const StreamOptions& options, long most_periods = 100000000) {
  const Eigen::Index steps = target.rows(), axes = target.cols();
  PlanTiming out;
  out.time = Eigen::VectorXd::Zero(steps);
  if (steps == 0) return out;
  const Eigen::VectorXd start = target.row(0).transpose().cast<double>();
  SetpointStream stream(limits.max_velocity, limits.max_acceleration, start, options);
  // waypoint[k]: the stream's index of step k's targets (a repeated step shares the one before).
  Eigen::VectorXi waypoint = Eigen::VectorXi::Zero(steps);
  int pushed = 0;  // waypoints held or passed, the start not counted
  Eigen::Index next = 1, passed = 1;
  Eigen::VectorXd targets(axes), position(axes), velocity(axes);
  bool ended = false;
  for (long n = 0;; ++n) {
    const Eigen::Index fed = next;
    while (next < steps) {
      targets = target.row(next).transpose().cast<double>();
      const StreamStatus status = stream.push(targets);
      if (status == StreamStatus::full) break;
      if (status == StreamStatus::ok) ++pushed;
      waypoint[next++] = pushed;
    }
    if (next == fed && next < steps && n > 0 && !stream.moving())
      throw std::invalid_argument("the stream is full and at rest: a window of " +
                                  std::to_string(options.capacity) + " waypoints never moves");
    if (next == steps && !ended) stream.end(), ended = true;
    while (passed < steps && waypoint[passed] == 0) out.time[passed++] = 0;  // repeats of the start
    if (passed == steps && stream.idle()) break;
    if (n == most_periods)
      throw std::invalid_argument("the continuous motion does not end within " +
                                  std::to_string(most_periods) + " periods");
    stream.next(position, velocity);
    const int reached = pushed - stream.pending();
    while (passed < steps && waypoint[passed] <= reached) out.time[passed++] = stream.time();
  }
  out.duration = stream.rest_time();
  return out;
}

}  // namespace serpentine
