#pragma once
// Runs a set-point stream over a sequence of waypoints and checks what it yields, period by
// period: the true limits (not the planned share of them) on the velocities it reports and on
// the finite differences of its set-points, velocity continuity, the path passing through
// every waypoint, and the end at rest on the last waypoint.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "serpentine/setpoint_stream.hpp"

namespace serpentine::test {

struct StreamRun {
  Eigen::MatrixXd positions;   // axes x samples (sample 0 = the start, before the first period)
  Eigen::MatrixXd velocities;  // same
  double duration = 0.0;       // rest_time() at the end
  int stops = 0;               // periods at rest between the first move and the end
};

/// Pushes every column of `waypoints` after the first (the start), then end(), and runs the
/// stream until it is idle (at most `max_periods`).
inline StreamRun run_stream(SetpointStream& stream, const Eigen::MatrixXd& waypoints,
                            long max_periods = 2000000) {
  const Eigen::Index axes = waypoints.rows();
  std::vector<double> p, v;
  Eigen::VectorXd position = waypoints.col(0), velocity = Eigen::VectorXd::Zero(axes);
  const auto keep = [&] {
    p.insert(p.end(), position.data(), position.data() + axes);
    v.insert(v.end(), velocity.data(), velocity.data() + axes);
  };
  keep();
  Eigen::Index next = 1;
  StreamRun run;
  bool started = false;
  for (long period = 0; period < max_periods; ++period) {
    while (next < waypoints.cols()) {
      const StreamStatus status = stream.push(waypoints.col(next));
      if (status == StreamStatus::full) break;
      EXPECT_TRUE(status == StreamStatus::ok || status == StreamStatus::duplicate) << status_name(status);
      ++next;
    }
    if (next == waypoints.cols()) stream.end();
    stream.next(position, velocity);
    keep();
    if (stream.moving()) started = true;
    if (started && !stream.moving() && !stream.idle()) ++run.stops;
    if (next == waypoints.cols() && stream.idle()) break;
  }
  const Eigen::Index samples = static_cast<Eigen::Index>(p.size()) / axes;
  run.positions = Eigen::Map<Eigen::MatrixXd>(p.data(), axes, samples);
  run.velocities = Eigen::Map<Eigen::MatrixXd>(v.data(), axes, samples);
  run.duration = stream.rest_time();
  return run;
}

/// Every check of the file's header; `slack` is the relative excess allowed over a limit.
inline void expect_within_limits(const StreamRun& run, const Eigen::MatrixXd& waypoints,
                                 const Eigen::VectorXd& max_velocity, const Eigen::VectorXd& max_acceleration,
                                 double period, double slack = 1e-9) {
  const Eigen::Index axes = waypoints.rows(), samples = run.positions.cols();
  ASSERT_GE(samples, 1);
  int reported = 0;
  for (Eigen::Index n = 0; n < samples; ++n) {
    for (Eigen::Index i = 0; i < axes; ++i) {
      const double v = run.velocities(i, n);
      if (std::abs(v) > max_velocity[i] * (1 + slack) && reported++ < 5)
        ADD_FAILURE() << "axis " << i << " sample " << n << ": velocity " << v << " over " << max_velocity[i];
      if (n == 0) continue;
      const double dp = (run.positions(i, n) - run.positions(i, n - 1)) / period;
      if (std::abs(dp) > max_velocity[i] * (1 + slack) + 1e-9 && reported++ < 5)
        ADD_FAILURE() << "axis " << i << " sample " << n << ": finite-difference velocity " << dp;
      const double dv = (run.velocities(i, n) - run.velocities(i, n - 1)) / period;
      if (std::abs(dv) > max_acceleration[i] * (1 + slack) + 1e-9 && reported++ < 5)
        ADD_FAILURE() << "axis " << i << " sample " << n << ": acceleration " << dv << " over "
                      << max_acceleration[i];
      // Continuity: the mean velocity over the period lies between the end velocities, up to
      // the acceleration's share (a velocity jump would break it).
      const double lo = std::min(run.velocities(i, n), run.velocities(i, n - 1));
      const double hi = std::max(run.velocities(i, n), run.velocities(i, n - 1));
      const double tolerance = max_acceleration[i] * period / 4 + 1e-6 * (1 + std::abs(dp));
      if ((dp < lo - tolerance || dp > hi + tolerance) && reported++ < 5)
        ADD_FAILURE() << "axis " << i << " sample " << n << ": mean velocity " << dp << " outside [" << lo
                      << ", " << hi << "]";
      if (n >= 2) {
        const double dd =
            (run.positions(i, n) - 2 * run.positions(i, n - 1) + run.positions(i, n - 2)) / (period * period);
        if (std::abs(dd) >
                max_acceleration[i] * (1 + slack) + 1e-6 * std::abs(run.positions(i, n)) / period &&
            reported++ < 5)
          ADD_FAILURE() << "axis " << i << " sample " << n << ": second difference " << dd;
      }
    }
  }
  // Ends at rest exactly on the last waypoint.
  for (Eigen::Index i = 0; i < axes; ++i) {
    EXPECT_EQ(run.positions(i, samples - 1), waypoints(i, waypoints.cols() - 1)) << "axis " << i;
    EXPECT_EQ(run.velocities(i, samples - 1), 0.0) << "axis " << i;
  }
  // Passes through every waypoint, in order: the chord between two samples strays from the
  // path by at most A period^2 / 8 per axis.
  const double reach = (max_acceleration * period * period / 8).norm() * (1 + 1e-6) + 1e-9;
  Eigen::Index from = 0;
  for (Eigen::Index k = 0; k < waypoints.cols(); ++k) {
    const Eigen::VectorXd w = waypoints.col(k);
    const double scale = 1e-12 * (1 + w.cwiseAbs().maxCoeff());
    bool found = false;
    for (Eigen::Index n = from; n + 1 < samples && !found; ++n) {
      const Eigen::VectorXd a = run.positions.col(n), b = run.positions.col(n + 1);
      const Eigen::VectorXd ab = b - a;
      const double t = ab.squaredNorm() > 0 ? std::clamp((w - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
      if ((a + t * ab - w).norm() <= reach + scale) found = true, from = n;
    }
    if (samples == 1) found = (run.positions.col(0) - w).norm() <= scale;
    EXPECT_TRUE(found) << "waypoint " << k << " not passed (in order) within " << reach;
  }
}

}  // namespace serpentine::test
