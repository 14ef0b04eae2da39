// The set-point stream (setpoint_stream.hpp): limits on every sample, through every waypoint,
// velocity continuity, look-ahead, halt, and degenerate input.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "heap_counter.hpp"
#include "serpentine/setpoint_stream.hpp"
#include "stream_checks.hpp"

namespace serpentine {
namespace {

using test::expect_within_limits;
using test::run_stream;

Eigen::VectorXd constant(int axes, double value) { return Eigen::VectorXd::Constant(axes, value); }

// A smooth curve in axis space (what a follow-the-leader plan gives): sinusoids of different
// phases and a ramp, sampled at `points` set-points.
Eigen::MatrixXd smooth_curve(int axes, int points, double amplitude) {
  Eigen::MatrixXd w(axes, points);
  for (int k = 0; k < points; ++k)
    for (int i = 0; i < axes; ++i)
      w(i, k) = i + 1 == axes ? 20.0 * amplitude * k / points
                              : amplitude * std::sin(2 * M_PI * k / points + 0.7 * i);
  return w;
}

TEST(SetpointStream, SmoothCurveWithinLimitsThroughEveryWaypoint) {
  const int axes = 19;
  const Eigen::VectorXd v = constant(axes, 40000), a = constant(axes, 200000);
  const Eigen::MatrixXd w = smooth_curve(axes, 200, 20000);
  for (const double period : {1e-3, 4e-3, 0.05}) {
    SetpointStream stream(v, a, w.col(0), {period, 32, 16, 0.97});
    const auto run = run_stream(stream, w);
    expect_within_limits(run, w, v, a, period);
    EXPECT_EQ(run.stops, 0) << "period " << period;
    // Never faster than the busiest axis at full speed, and not far from it (velocity bound).
    double bound = 0;
    for (int i = 0; i < axes; ++i)
      bound = std::max(bound, (w.row(i).tail(199) - w.row(i).head(199)).cwiseAbs().sum() / v[i]);
    EXPECT_GT(run.duration, bound);
    EXPECT_LT(run.duration, 1.3 * bound) << "period " << period;
  }
}

TEST(SetpointStream, RandomWaypointsWithinLimits) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> step(-3000, 3000);
  for (int trial = 0; trial < 20; ++trial) {
    const int axes = 1 + trial % 7;
    Eigen::VectorXd v(axes), a(axes);
    for (int i = 0; i < axes; ++i) v[i] = 1000 + 500 * i, a[i] = 5000 + 3000 * (trial % 3) * (i + 1);
    Eigen::MatrixXd w(axes, 12);
    w.col(0).setZero();
    for (int k = 1; k < 12; ++k)
      for (int i = 0; i < axes; ++i) w(i, k) = w(i, k - 1) + step(rng);
    const double period = trial % 2 ? 1e-3 : 1e-2;
    SetpointStream stream(v, a, w.col(0), {period, 4 + trial % 5, 1 + trial % 20, 0.97});
    const auto run = run_stream(stream, w);
    expect_within_limits(run, w, v, a, period);
  }
}

TEST(SetpointStream, OneSetPointAndRepeatedSetPoints) {
  const Eigen::VectorXd v = constant(3, 100), a = constant(3, 1000);
  Eigen::MatrixXd one(3, 1);
  one << 5, -7, 1e6;
  SetpointStream lone(v, a, one.col(0));
  const auto rest = run_stream(lone, one, 10);
  EXPECT_EQ(rest.duration, 0.0);
  EXPECT_TRUE((rest.positions.colwise() - one.col(0)).isZero(0));
  EXPECT_TRUE(rest.velocities.isZero(0));

  Eigen::MatrixXd repeated(3, 6);
  repeated << 0, 0, 10, 10, 10, 20,  //
      0, 0, 5, 5, 5, 0,              //
      1, 1, 1, 1, 1, 1;
  SetpointStream stream(v, a, repeated.col(0), {1e-3, 4, 8, 0.97});
  EXPECT_EQ(stream.push(repeated.col(1)), StreamStatus::duplicate);
  const auto run = run_stream(stream, repeated);
  expect_within_limits(run, repeated, v, a, 1e-3);
  EXPECT_EQ(run.stops, 0);
  // The axis that never moves stays exactly where it is.
  EXPECT_TRUE((run.positions.row(2).array() == 1.0).all());
  EXPECT_TRUE((run.velocities.row(2).array() == 0.0).all());
}

TEST(SetpointStream, HugeAndTinyDistances) {
  Eigen::MatrixXd huge(2, 4);
  huge << 0, 1e9, 1.5e9, 2e9,  //
      -2e9, -1e9, 0, 5e8;
  const Eigen::VectorXd fast = constant(2, 1e7), brisk = constant(2, 1e7);
  SetpointStream big(fast, brisk, huge.col(0), {0.01, 8, 16, 0.97});
  const auto far = run_stream(big, huge, 1000000);
  expect_within_limits(far, huge, fast, brisk, 0.01, 1e-6);
  EXPECT_GT(far.duration, 2.5e9 / 1e7);  // the busiest axis' travel at its top speed
  EXPECT_LT(far.duration, 1.15 * 2.5e9 / 1e7);

  const Eigen::VectorXd v = constant(2, 40000), a = constant(2, 200000);
  Eigen::MatrixXd tiny(2, 6);
  tiny << 0, 1, 2, 3, 3, 2,  //
      1e6, 1e6 + 1, 1e6, 1e6 + 1, 1e6 + 2, 1e6 + 2;
  SetpointStream small(v, a, tiny.col(0), {1e-3, 8, 16, 0.97});
  const auto near = run_stream(small, tiny);
  expect_within_limits(near, tiny, v, a, 1e-3, 1e-6);
}

TEST(SetpointStream, ReversalStopsTheAxisOnlyWhereItTurns) {
  const Eigen::VectorXd v = constant(1, 1000), a = constant(1, 10000);
  Eigen::MatrixXd w(1, 3);
  w << 0, 500, 0;
  SetpointStream stream(v, a, w.col(0));
  const auto run = run_stream(stream, w);
  expect_within_limits(run, w, v, a, 1e-3);
  // 500 counts out and back, each a rest-to-rest move: at least 2 (0.5 + 0.1) s.
  EXPECT_GT(run.duration, 1.2);
  EXPECT_LT(run.duration, 1.35);
}

// The stream never runs past the final path: without end() it stops at the waypoint before the
// last one pushed, within the limits, and goes on without a jump when more arrive.
TEST(SetpointStream, LooksAheadAndStopsWhenTheSourceFallsSilent) {
  const Eigen::VectorXd v = constant(2, 1000), a = constant(2, 5000);
  SetpointStream stream(v, a, Eigen::Vector2d(0, 0), {1e-3, 8, 8, 0.97});
  Eigen::VectorXd p(2), vel(2);
  ASSERT_EQ(stream.push(Eigen::Vector2d(100, 50)), StreamStatus::ok);
  for (int n = 0; n < 100; ++n) stream.next(p, vel);
  EXPECT_FALSE(stream.moving()) << "the first segment is not final before the next waypoint";
  EXPECT_EQ(p, Eigen::Vector2d(0, 0));
  ASSERT_EQ(stream.push(Eigen::Vector2d(200, 120)), StreamStatus::ok);
  Eigen::VectorXd last = p, last_v = vel;
  for (int n = 0; n < 3000; ++n) {
    stream.next(p, vel);
    EXPECT_LE(((vel - last_v) / 1e-3).cwiseAbs().maxCoeff(), 5000 * (1 + 1e-9));
    EXPECT_LE(((p - last) / 1e-3).cwiseAbs().maxCoeff(), 1000 * (1 + 1e-9));
    last = p, last_v = vel;
  }
  EXPECT_FALSE(stream.moving());
  EXPECT_EQ(p, Eigen::Vector2d(100, 50));
  EXPECT_EQ(stream.pending(), 1);
  stream.end();
  for (int n = 0; n < 3000; ++n) stream.next(p, vel);
  EXPECT_EQ(p, Eigen::Vector2d(200, 120));
  EXPECT_TRUE(stream.idle());
  EXPECT_EQ(stream.pending(), 0);
}

TEST(SetpointStream, HaltBrakesWithinTheLimitsOnThePathAndResumes) {
  const int axes = 3;
  const Eigen::VectorXd v = constant(axes, 40000), a = constant(axes, 200000);
  const Eigen::MatrixXd w = smooth_curve(axes, 40, 30000);
  SetpointStream stream(v, a, w.col(0), {1e-3, 64, 16, 0.97});
  for (int k = 1; k < w.cols(); ++k) ASSERT_EQ(stream.push(w.col(k)), StreamStatus::ok);
  stream.end();
  Eigen::VectorXd p(axes), vel(axes), last_v = Eigen::VectorXd::Zero(axes);
  for (int n = 0; n < 2000; ++n) stream.next(p, vel), last_v = vel;
  ASSERT_TRUE(stream.moving());
  const double speed = vel.cwiseAbs().maxCoeff();
  stream.halt();
  int periods = 0;
  while (stream.moving() && periods < 100000) {
    stream.next(p, vel);
    ++periods;
    EXPECT_LE(((vel - last_v) / 1e-3).cwiseAbs().maxCoeff(), 200000 * (1 + 1e-9));
    last_v = vel;
  }
  EXPECT_TRUE(stream.halted());
  EXPECT_TRUE(vel.isZero(0));
  // Braking at (nearly) the full deceleration of the busiest axis; on a curved path, a little longer.
  EXPECT_LE(periods * 1e-3, 1.6 * speed / 200000 + 2e-3);
  const Eigen::VectorXd stopped = p;
  for (int n = 0; n < 100; ++n) stream.next(p, vel);
  EXPECT_EQ(p, stopped) << "a halted stream holds";
  stream.resume();
  for (int n = 0; n < 100000 && !stream.idle(); ++n) stream.next(p, vel);
  EXPECT_EQ(p, w.col(w.cols() - 1));
}

TEST(SetpointStream, RefusesBadInputAndAllocatesNothingOnceBuilt) {
  const Eigen::VectorXd v = constant(2, 100), a = constant(2, 1000);
  EXPECT_THROW(SetpointStream(v, a, Eigen::VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_THROW(SetpointStream(Eigen::Vector2d(100, 0), a, Eigen::VectorXd::Zero(2)), std::invalid_argument);
  EXPECT_THROW(SetpointStream(v, a, Eigen::VectorXd::Zero(2), {0.0, 8, 8, 0.97}), std::invalid_argument);
  EXPECT_THROW(SetpointStream(v, a, Eigen::VectorXd::Zero(2), {1e-3, 1, 8, 0.97}), std::invalid_argument);
  EXPECT_THROW(SetpointStream(v, a, Eigen::VectorXd::Zero(2), {1e-3, 8, 8, 1.5}), std::invalid_argument);
  try {
    SetpointStream(v, Eigen::Vector2d(1000, -1), Eigen::VectorXd::Zero(2));
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_acceleration[1] = -1"), std::string::npos) << e.what();
  }
  SetpointStream stream(v, a, Eigen::VectorXd::Zero(2), {1e-3, 3, 8, 0.97});
  Eigen::VectorXd p(2), vel(2), target(2), wrong(3);
  const auto before = test::heap_allocations.load();
  EXPECT_EQ(stream.push(wrong), StreamStatus::wrong_size);
  target << std::nan(""), 0;
  EXPECT_EQ(stream.push(target), StreamStatus::non_finite);
  for (int k = 1; k < 200; ++k) {
    target << 10.0 * k, 5.0 * std::sin(k);
    while (stream.push(target) == StreamStatus::full) {
      if (stream.halted()) stream.resume();  // a halted stream holds its waypoints: full stays full
      stream.next(p, vel);
    }
    stream.next(p, vel);
    if (k % 50 == 0) stream.halt();
    if (k % 50 == 5) stream.resume();
  }
  stream.end();
  for (int n = 0; n < 100000 && !stream.idle(); ++n) stream.next(p, vel);
  EXPECT_EQ(test::heap_allocations.load(), before);
  EXPECT_EQ(p, target);
}

}  // namespace
}  // namespace serpentine
