// Time parametrisation of a whole plan (trajectory.hpp): a plan's set-points traversed without
// stopping, within the drive limits, faster than stop-and-go and above the velocity bound.

#include <gtest/gtest.h>

#include "plan_fixture.hpp"
#include "serpentine/trajectory.hpp"
#include "stream_checks.hpp"

namespace serpentine {
namespace {

TEST(Trajectory, PlanSetPointsWithoutStoppingWithinTheDriveLimits) {
  const Plan plan = test::make_plan(50);
  const Eigen::MatrixXd w = plan.target.cast<double>().transpose();
  const Eigen::VectorXd v = plan.limits.max_velocity.cast<double>();
  const Eigen::VectorXd a = plan.limits.max_acceleration.cast<double>();
  for (const double period : {1e-3, 1e-2}) {
    const Trajectory t =
        time_parametrise(plan.limits.max_velocity, plan.limits.max_acceleration, w, {period, 0, 16, 0.97});
    test::StreamRun run;
    run.positions = t.positions, run.velocities = t.velocities, run.duration = t.duration;
    test::expect_within_limits(run, w, v, a, period);
    EXPECT_EQ(t.stops, 0);
    EXPECT_LT(t.duration, plan.duration.sum() / 2) << "stop-and-go " << plan.duration.sum() << " s";
    double bound = 0;
    for (Eigen::Index i = 0; i < w.rows(); ++i)
      bound = std::max(bound,
                       (w.row(i).tail(w.cols() - 1) - w.row(i).head(w.cols() - 1)).cwiseAbs().sum() / v[i]);
    EXPECT_GT(t.duration, bound);
    // ... and near it: one speed-up and one slow-down (V / A) more, within the margin's 3 %.
    EXPECT_LT(t.duration, 1.1 * (bound + (v.array() / a.array()).maxCoeff()));
    // Samples come every period until the axes are at rest.
    EXPECT_NEAR(t.positions.cols() - 1, std::ceil(t.duration / period), 1.0);
  }
}

TEST(Trajectory, OneSetPointAndBadInput) {
  const Eigen::VectorXd v = Eigen::VectorXd::Constant(2, 100), a = Eigen::VectorXd::Constant(2, 1000);
  const Eigen::MatrixXd one = Eigen::Vector2d(3, 4);
  const Trajectory t = time_parametrise(v, a, one);
  EXPECT_EQ(t.positions.cols(), 1);
  EXPECT_EQ(t.duration, 0.0);
  EXPECT_THROW(time_parametrise(v, a, Eigen::MatrixXd(2, 0)), std::invalid_argument);
  Eigen::MatrixXd bad = Eigen::MatrixXd::Zero(2, 3);
  bad(1, 2) = std::nan("");
  try {
    time_parametrise(v, a, bad);
    ADD_FAILURE() << "accepted a NaN";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "time_parametrise: set-point 2 is not finite");
  }
  EXPECT_THROW(time_parametrise(Eigen::VectorXd::Constant(3, 1.0), a, bad), std::invalid_argument);
}

}  // namespace
}  // namespace serpentine
