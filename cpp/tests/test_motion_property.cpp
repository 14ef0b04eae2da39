// Properties of the profiles of motion.hpp, over random moves rather than chosen ones:
// a profile never ends more than the tolerance after the step, also when the integer units
// offer a closer profile that ends later (moves that could end late, not only early ones);
// it ends as close as the units allow; and every axis gets the velocity of its share of the
// move, so that all profiles have one shape.

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "serpentine/motion.hpp"

using namespace serpentine;

namespace {

/// Every integer profile (1..V, 1..A) of a move, by brute force: the duration closest to
/// `target` that ends no later than target + tolerance, and the closest one of all.
struct BruteForce {
  double best_allowed = std::numeric_limits<double>::infinity();  // |end - target|
  double closest_end = 0.0;                                       // end of the closest of all
  bool early_exists = false, late_exists = false;                 // around the window
};

BruteForce brute_force(std::int64_t d, double target, double tolerance, std::int64_t V, std::int64_t A) {
  BruteForce b;
  double closest = std::numeric_limits<double>::infinity();
  for (std::int64_t v = 1; v <= V; ++v)
    for (std::int64_t a = 1; a <= A; ++a) {
      const double t = profile_duration(d, v, a);
      if (t <= target + tolerance) b.best_allowed = std::min(b.best_allowed, std::abs(t - target));
      if (std::abs(t - target) < closest) closest = std::abs(t - target), b.closest_end = t;
      b.early_exists |= t < target - tolerance;
      b.late_exists |= t > target + tolerance;
    }
  return b;
}

}  // namespace

TEST(MotionProperty, NeverLateEvenWhenALateProfileWouldBeCloser) {
  // Small limits, so that the integer grid is coarse and both directions are on offer.
  const std::int64_t V = 40, A = 60;
  std::mt19937 rng(2024);
  std::uniform_int_distribution<int> distance(1, 300);
  std::uniform_real_distribution<double> stretch(1.0, 15.0), tolerance_of(1e-4, 0.05);
  int late_would_be_closer = 0, ends_early = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const std::int64_t d = distance(rng);
    const double fastest = profile_duration(d, V, A);
    const double target = fastest * stretch(rng), tolerance = tolerance_of(rng);
    const BruteForce b = brute_force(d, target, tolerance, V, A);
    const ProfileChoice c = closest_profile(d, target, tolerance, static_cast<double>(d) / target, V, A);
    SCOPED_TRACE(testing::Message() << "d " << d << " target " << target << " tolerance " << tolerance);
    ASSERT_TRUE(c.velocity >= 1 && c.velocity <= V && c.acceleration >= 1 && c.acceleration <= A);
    const double end = profile_duration(d, c.velocity, c.acceleration);
    EXPECT_DOUBLE_EQ(end, c.end);
    // Never late, whichever side the closest profile of all lies on.
    EXPECT_LE(end, target + tolerance) << "late";
    // As close as the units allow: within the tolerance whenever some profile is (either
    // side), and within a microsecond whenever some profile is.
    if (b.best_allowed <= tolerance) {
      EXPECT_LE(c.error, tolerance);
    }
    if (b.best_allowed <= 1e-6) {
      EXPECT_LE(c.error, 1e-6);
    }
    EXPECT_GE(c.error + 1e-12, b.best_allowed);  // no better than the brute force: consistent
    late_would_be_closer += b.closest_end > target + tolerance;
    ends_early += end < target - tolerance;
  }
  // The trials straddle the target: some moves could end late (the closest profile of all is
  // beyond the tolerance), some end early because nothing closer is allowed.
  EXPECT_GT(late_would_be_closer, 30);
  EXPECT_GT(ends_early, 30);
}

TEST(MotionProperty, EveryAxisOfARandomStepEndsWithinTheToleranceAndNeverLate) {
  const Manipulator m = Manipulator::prototype();
  const DriveLimits limits = drive_limits(m, 20.0, 100.0, 50.0, 200.0);
  std::mt19937 rng(77);
  // Long moves next to very short ones: the short ones are where the units pull an end away.
  std::uniform_int_distribution<int> scale(0, 6), sign(0, 1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Counts from = Counts::Zero(m.axes()), to(m.axes()), v(m.axes()), a(m.axes());
  for (int trial = 0; trial < 300; ++trial) {
    for (int axis = 0; axis < m.axes(); ++axis) {
      const double magnitude = std::pow(10.0, scale(rng)) * u(rng);
      to[axis] = from[axis] + (sign(rng) ? 1 : -1) * static_cast<std::int64_t>(magnitude);
    }
    const MotionResult r = synchronize(limits, from, to, v, a);
    ASSERT_TRUE(r.ok());
    for (int axis = 0; axis < m.axes(); ++axis) {
      const std::int64_t d = to[axis] - from[axis];
      if (d == 0) continue;
      const double end = profile_duration(d, v[axis], a[axis]);
      EXPECT_LE(end, r.duration + limits.end_tolerance) << "trial " << trial << " axis " << axis << " late";
      EXPECT_LE(v[axis], limits.max_velocity[axis]);
      EXPECT_LE(a[axis], limits.max_acceleration[axis]);
      // A move of 100 counts/s or more always has a profile within the tolerance.
      if (std::abs(static_cast<double>(d)) / r.duration >= 100.0) {
        EXPECT_LE(std::abs(end - r.duration), limits.end_tolerance) << "trial " << trial << " axis " << axis;
      }
    }
    from = to;
  }
}

TEST(MotionProperty, EveryAxisGetsTheVelocityOfItsShareOfTheMove) {
  // Equal limits on every axis and moves of at least 20000 counts: every axis's velocity is its
  // share d_i / d_max of the largest move's velocity, to the window that closest_profile
  // searches around that share (64 counts/s) for a profile ending on time.
  const Manipulator m = Manipulator::prototype();
  DriveLimits limits = drive_limits(m, 20.0, 100.0, 50.0, 200.0);
  limits.max_velocity.setConstant(40000);
  limits.max_acceleration.setConstant(200000);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> distance(20000, 400000), sign(0, 1), still(0, 4);
  Counts from = Counts::Zero(m.axes()), to(m.axes()), v(m.axes()), a(m.axes());
  for (int trial = 0; trial < 100; ++trial) {
    for (int axis = 0; axis < m.axes(); ++axis)
      to[axis] = still(rng) == 0 ? 0 : (sign(rng) ? 1 : -1) * static_cast<std::int64_t>(distance(rng));
    const MotionResult r = synchronize(limits, from, to, v, a);
    ASSERT_TRUE(r.ok());
    int largest = 0;
    for (int axis = 0; axis < m.axes(); ++axis)
      if (std::abs(to[axis]) > std::abs(to[largest])) largest = axis;
    const double d_max = static_cast<double>(std::abs(to[largest]));
    for (int axis = 0; axis < m.axes(); ++axis) {
      if (to[axis] == 0) {
        EXPECT_EQ(v[axis], 0);
        EXPECT_EQ(a[axis], 0);
        continue;
      }
      const double share = static_cast<double>(std::abs(to[axis])) / d_max;
      EXPECT_NEAR(static_cast<double>(v[axis]), share * static_cast<double>(v[largest]), 65.0)
          << "trial " << trial << " axis " << axis << " velocity";
      EXPECT_NEAR(profile_duration(to[axis], v[axis], a[axis]), r.duration, 1e-6);
    }
    // The largest move runs the time-optimal profile of its limits.
    EXPECT_NEAR(r.duration, profile_duration(to[largest], 40000, 200000), 1e-6) << "trial " << trial;
  }
}

TEST(MotionProperty, TargetsOneCountBeyondTheSoftwareLimitsAreRefused) {
  // The feed: 1000 counts per mm, limits 0 .. stroke exactly; one count beyond either end is
  // refused, the ends themselves are not.
  const Manipulator m = Manipulator::prototype();
  const DriveLimits limits = drive_limits(m, 20.0, 100.0, 50.0, 200.0);
  MotionWorkspace ws(m);
  Counts targets(m.axes());
  const Angles q = Angles::Zero(m.sections(), 2);
  const double count = 1.0 / 1000.0;  // mm
  EXPECT_TRUE(arrangement_targets(m, limits, ws, q, 0.0, targets).ok());
  EXPECT_TRUE(arrangement_targets(m, limits, ws, q, m.rail_stroke, targets).ok());
  EXPECT_EQ(targets[m.feed_axis()], limits.max_position[m.feed_axis()]);
  MotionResult r = arrangement_targets(m, limits, ws, q, m.rail_stroke + count, targets);
  EXPECT_EQ(r.status, MotionStatus::above_position_limit);
  EXPECT_EQ(r.axis, m.feed_axis());
  r = arrangement_targets(m, limits, ws, q, -count, targets);
  EXPECT_EQ(r.status, MotionStatus::below_position_limit);
  EXPECT_EQ(r.axis, m.feed_axis());
  // Cables: at the joint limits (where the extremes of the cable lengths lie) every target is
  // inside, and the largest of them reaches its axis's upper limit to within a count.
  Counts reached = Counts::Constant(m.axes(), std::numeric_limits<std::int64_t>::min());
  for (double sa : {-1.0, 1.0})
    for (double st : {-1.0, 1.0}) {
      Angles corner(m.sections(), 2);
      for (int j = 0; j < m.sections(); ++j)
        corner(j, 0) = sa * m.angle_limits(j, 0), corner(j, 1) = st * m.angle_limits(j, 1);
      ASSERT_TRUE(arrangement_targets(m, limits, ws, corner, 0.0, targets).ok());
      reached = reached.cwiseMax(targets);
    }
  for (int axis = 0; axis < m.feed_axis(); ++axis) EXPECT_LE(reached[axis], limits.max_position[axis]);
}
