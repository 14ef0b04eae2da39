// From arrangements to motors: targets, synchronised trapezoids, software position limits.
// The allocation guard needs eigen_assert, so assertions stay on even in Release builds.
#undef NDEBUG
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <tuple>

#include "serpentine/motion.hpp"
#include "test_support.hpp"

using namespace serpentine;

namespace {

DriveLimits prototype_limits(const Manipulator& m, double end_tolerance = 1e-3) {
  // The Python package's defaults: cables 20 mm/s, 100 mm/s^2; feed 50 mm/s, 200 mm/s^2.
  return drive_limits(m, 20.0, 100.0, 50.0, 200.0, end_tolerance);
}

Counts targets_of(const Manipulator& m, const DriveLimits& limits, const Angles& q, double base) {
  MotionWorkspace ws(m);
  Counts t(m.axes());
  EXPECT_TRUE(arrangement_targets(m, limits, ws, q, base, t).ok());
  return t;
}

// A follow-the-leader-like sequence: small random angle changes within the limits, the base
// fed forward a few mm per step.
struct Walk {
  std::vector<Angles> angles;
  std::vector<double> base;
};

Walk random_walk(const Manipulator& m, int steps, std::mt19937& rng, double angle_step = 0.01,
                 double feed_step = 5.0) {
  Walk w;
  Angles q = Angles::Zero(m.sections(), 2);
  double base = 0.0;
  std::uniform_real_distribution<double> u(-1.0, 1.0), f(0.0, 1.0);
  for (int s = 0; s < steps; ++s) {
    w.angles.push_back(q);
    w.base.push_back(base);
    for (int j = 0; j < m.sections(); ++j)
      for (int a = 0; a < 2; ++a)
        q(j, a) = std::clamp(q(j, a) + angle_step * u(rng), -m.angle_limits(j, a), m.angle_limits(j, a));
    base = std::min(base + feed_step * f(rng), m.rail_stroke);
  }
  return w;
}

}  // namespace

TEST(MotionProfile, DurationIsTheDriveTrapezoid) {
  // Reaches v: accelerate v/a, cruise (d - v^2/a)/v, decelerate v/a.
  EXPECT_DOUBLE_EQ(profile_duration(10000, 1000, 2000), 10.0 + 0.5);
  EXPECT_DOUBLE_EQ(profile_duration(-10000, 1000, 2000), 10.5);  // direction does not matter
  // Too short to reach v: a triangle of 2 sqrt(d/a).
  EXPECT_DOUBLE_EQ(profile_duration(100, 1000, 400), 1.0);
  // At the boundary d a = v^2 both formulas agree.
  EXPECT_DOUBLE_EQ(profile_duration(100, 200, 400), 1.0);
  EXPECT_EQ(profile_duration(0, 0, 0), 0.0);
  EXPECT_TRUE(std::isinf(profile_duration(5, 0, 10)));
}

TEST(MotionProfile, TrapezoidPositionRunsTheProfileOntoItsTarget) {
  // d = 10000, v = 1000, a = 2000: ramps of 0.5 s (250 counts each), cruise until 10 s, end at 10.5 s.
  EXPECT_EQ(trapezoid_travel(10000, 1000, 2000, -1.0), 0.0);
  EXPECT_EQ(trapezoid_travel(10000, 1000, 2000, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(trapezoid_travel(10000, 1000, 2000, 0.25), 0.5 * 2000 * 0.25 * 0.25);
  EXPECT_DOUBLE_EQ(trapezoid_travel(10000, 1000, 2000, 0.5), 250.0);
  EXPECT_DOUBLE_EQ(trapezoid_travel(10000, 1000, 2000, 5.0), 250.0 + 4500.0);
  EXPECT_DOUBLE_EQ(trapezoid_travel(10000, 1000, 2000, 10.25), 10000.0 - 0.5 * 2000 * 0.25 * 0.25);
  EXPECT_EQ(trapezoid_travel(10000, 1000, 2000, 10.5), 10000.0);
  EXPECT_EQ(trapezoid_travel(10000, 1000, 2000, 99.0), 10000.0);
  EXPECT_DOUBLE_EQ(trapezoid_travel(-10000, 1000, 2000, 5.0), -4750.0);  // signed as the move
  // A triangle (d = 100, a = 400: peak 200 at 0.5 s, end at 1 s), symmetric about its middle.
  EXPECT_DOUBLE_EQ(trapezoid_travel(100, 1000, 400, 0.5), 50.0);
  EXPECT_DOUBLE_EQ(trapezoid_travel(100, 1000, 400, 0.25) + trapezoid_travel(100, 1000, 400, 0.75), 100.0);
  // No move, or a profile that cannot move, stays where it is.
  EXPECT_EQ(trapezoid_travel(0, 1000, 2000, 1.0), 0.0);
  EXPECT_EQ(trapezoid_travel(500, 0, 2000, 1.0), 0.0);
  EXPECT_EQ(trapezoid_travel(500, 1000, 0, 1.0), 0.0);
  // Continuous and monotonic, ending on the target at profile_duration.
  for (const auto& [d, v, a] :
       {std::tuple{10000, 1000, 2000}, std::tuple{100, 1000, 400}, std::tuple{7, 3, 11}}) {
    const double total = profile_duration(d, v, a);
    double last = 0;
    for (int i = 0; i <= 1000; ++i) {
      const double p = trapezoid_travel(d, v, a, total * i / 1000.0);
      EXPECT_GE(p, last - 1e-9) << d << " " << i;
      EXPECT_LE(p - last, static_cast<double>(v) * total / 1000.0 + 1e-9) << d << " " << i;
      last = p;
    }
    EXPECT_NEAR(last, d, 1e-9);
  }
}

TEST(MotionProfile, ExhaustiveSearchAgreesWithBruteForce) {
  // Small limits so that every integer pair can be tried.
  const std::int64_t V = 60, A = 90;
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> dist(1, 400);
  std::uniform_real_distribution<double> time(0.05, 20.0), width(1e-4, 0.2);
  for (int trial = 0; trial < 400; ++trial) {
    const std::int64_t d = dist(rng);
    const double lo = time(rng), hi = lo + width(rng);
    bool exists = false;
    for (std::int64_t v = 1; v <= V && !exists; ++v)
      for (std::int64_t a = 1; a <= A && !exists; ++a) {
        const double t = profile_duration(d, v, a);
        exists = t >= lo && t <= hi;
      }
    std::int64_t v = 0, a = 0;
    const bool found = find_profile_ending_within(d, lo, hi, V, A, v, a);
    ASSERT_EQ(found, exists) << "d " << d << " window " << lo << " .. " << hi;
    if (found) {
      EXPECT_GE(profile_duration(d, v, a), lo);
      EXPECT_LE(profile_duration(d, v, a), hi);
      EXPECT_TRUE(v >= 1 && v <= V && a >= 1 && a <= A);
    }
  }
}

TEST(Motion, TargetsAreTheCableModelThroughTheDriveScaling) {
  Manipulator m = Manipulator::prototype();
  m.axis_direction[4] = -1;
  m.axis_direction[m.feed_axis()] = -1;
  const DriveLimits limits = prototype_limits(m);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const Angles q = test::random_angles(m, rng);
    const double base = 1000.0 * trial / 50.0;
    CableMatrix dl(6, 3);
    cable_displacements(m, q, dl);
    Counts expected(m.axes());
    axis_counts(m, dl, base, expected);
    EXPECT_EQ(targets_of(m, limits, q, base), expected);
  }
}

TEST(Motion, AllAxesEndTogetherWithinTheirLimits) {
  const Manipulator m = Manipulator::prototype();
  const DriveLimits limits = prototype_limits(m);
  std::mt19937 rng(11);
  MotionWorkspace ws(m);
  StepSetpoints out(m);
  double worst_spread = 0.0, worst_error = 0.0, worst_fast = 0.0;
  int steps = 0;
  for (double angle_step : {0.002, 0.01, 0.05, 0.3}) {
    const Walk w = random_walk(m, 60, rng, angle_step, angle_step * 500.0);
    Counts from = targets_of(m, limits, w.angles[0], w.base[0]);
    for (size_t s = 1; s < w.angles.size(); ++s) {
      const MotionResult r = plan_step(m, limits, ws, from, w.angles[s], w.base[s], out);
      ASSERT_TRUE(r.ok());
      ++steps;
      double earliest = 1e300, latest = 0;
      for (int a = 0; a < m.axes(); ++a) {
        const std::int64_t d = out.target[a] - from[a];
        if (d == 0) {
          EXPECT_EQ(out.velocity[a], 0);
          EXPECT_EQ(out.acceleration[a], 0);
          continue;
        }
        EXPECT_GE(out.velocity[a], 1);
        EXPECT_LE(out.velocity[a], limits.max_velocity[a]) << "axis " << a;
        EXPECT_GE(out.acceleration[a], 1);
        EXPECT_LE(out.acceleration[a], limits.max_acceleration[a]) << "axis " << a;
        const double t = profile_duration(d, out.velocity[a], out.acceleration[a]);
        earliest = std::min(earliest, t);
        latest = std::max(latest, t);
        EXPECT_LE(std::abs(t - r.duration), limits.end_tolerance) << "step " << s << " axis " << a;
        if (std::abs(static_cast<double>(d)) / r.duration >= 100.0)
          worst_fast = std::max(worst_fast, std::abs(t - r.duration));
        worst_error = std::max(worst_error, std::abs(t - r.duration));
      }
      if (r.moving_axes > 0) {
        EXPECT_NEAR(latest - earliest, r.end_spread, 1e-12);
        worst_spread = std::max(worst_spread, r.end_spread);
      }
      from = out.target;
    }
  }
  // Documented in motion.hpp: the measured spread over follow-the-leader steps. Axes moving at
  // least 100 counts/s on average end within a microsecond; only moves of a few counts, where
  // one unit of velocity or acceleration is a large step in time, use the tolerance.
  std::printf(
      "end times over %d steps: worst spread %.3g s, worst |end - duration| %.3g s (%.3g s for axes "
      ">= 100 counts/s)\n",
      steps, worst_spread, worst_error, worst_fast);
  RecordProperty("worst_end_spread_s", std::to_string(worst_spread));
  EXPECT_LE(worst_spread, limits.end_tolerance);
  EXPECT_LE(worst_fast, 1e-6);
}

TEST(Motion, TheSlowestAxisRunsItsTimeOptimalTrapezoidAndTheOthersAreScaled) {
  const Manipulator m = Manipulator::prototype();
  DriveLimits limits = prototype_limits(m);
  // Equal V/A ratio on every axis: the step lasts exactly the slowest axis's optimum.
  limits.max_velocity.setConstant(40000);
  limits.max_acceleration.setConstant(200000);
  Counts from = Counts::Zero(m.axes()), to = Counts::Zero(m.axes());
  to[0] = 100000;  // 2.5 s cruise: trapezoid, slowest
  to[1] = -50000;
  to[7] = 20000;
  to[18] = 30000;
  Counts v(m.axes()), a(m.axes());
  const MotionResult r = synchronize(limits, from, to, v, a);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.axis, 0);
  const double optimum = 100000.0 / 40000 + 40000.0 / 200000;
  EXPECT_NEAR(r.duration, optimum, 1e-6);
  EXPECT_GE(r.duration, optimum);
  EXPECT_EQ(v[0], 40000);
  // Same shape: the accelerating fraction v/(a T) of every axis matches the slowest one's
  // (to the integer rounding of a small axis).
  const double fraction = 40000.0 / 200000 / optimum;
  for (int axis : {0, 1, 7}) {
    EXPECT_NEAR(static_cast<double>(v[axis]) / a[axis] / r.duration, fraction, 1e-3) << "axis " << axis;
    EXPECT_NEAR(static_cast<double>(v[axis]) / v[0], std::abs(to[axis]) / 100000.0, 1e-3) << "axis " << axis;
  }
  EXPECT_EQ(r.moving_axes, 4);
  EXPECT_LE(r.end_spread, 1e-6);
}

TEST(Motion, TrianglesWhenNoAxisReachesItsVelocity) {
  const Manipulator m = Manipulator::prototype();
  const DriveLimits limits = prototype_limits(m);
  Counts from = Counts::Zero(m.axes()), to = Counts::Zero(m.axes());
  to[3] = 2000;  // 1 mm of cable: sqrt(2000 * 200000) = 20000 counts/s < 40000
  to[5] = -500;
  Counts v(m.axes()), a(m.axes());
  const MotionResult r = synchronize(limits, from, to, v, a);
  EXPECT_NEAR(r.duration, 2.0 * std::sqrt(2000.0 / 200000.0), 1e-6);
  EXPECT_EQ(r.axis, 3);
  for (int axis : {3, 5})
    EXPECT_NEAR(profile_duration(to[axis], v[axis], a[axis]), r.duration, 1e-6) << "axis " << axis;
}

TEST(Motion, DifferentVelocityToAccelerationRatiosStayWithinEveryLimit) {
  // A slow-accelerating axis next to a fast one: the common shape must respect both.
  const Manipulator m = Manipulator::prototype();
  DriveLimits limits = prototype_limits(m);
  limits.max_velocity[0] = 1000, limits.max_acceleration[0] = 1000000;
  limits.max_velocity[1] = 1000000, limits.max_acceleration[1] = 100;
  Counts from = Counts::Zero(m.axes()), to = Counts::Zero(m.axes());
  to[0] = 10000, to[1] = 9000;
  Counts v(m.axes()), a(m.axes());
  const MotionResult r = synchronize(limits, from, to, v, a);
  for (int axis : {0, 1}) {
    EXPECT_LE(v[axis], limits.max_velocity[axis]);
    EXPECT_LE(a[axis], limits.max_acceleration[axis]);
    EXPECT_NEAR(profile_duration(to[axis], v[axis], a[axis]), r.duration, limits.end_tolerance);
    // Never faster than the axis alone could go.
    EXPECT_GE(r.duration + 1e-9,
              profile_duration(to[axis], limits.max_velocity[axis], limits.max_acceleration[axis]));
  }
}

TEST(Motion, RepeatingAStepMovesNothing) {
  const Manipulator m = Manipulator::prototype();
  const DriveLimits limits = prototype_limits(m);
  std::mt19937 rng(5);
  const Angles q = test::random_angles(m, rng);
  MotionWorkspace ws(m);
  StepSetpoints first(m), again(m);
  const Counts home = Counts::Zero(m.axes());
  ASSERT_TRUE(plan_step(m, limits, ws, home, q, 250.0, first).ok());
  const MotionResult r = plan_step(m, limits, ws, first.target, q, 250.0, again);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(again.target, first.target);  // absolute targets
  EXPECT_EQ(again.velocity, Counts::Zero(m.axes()));
  EXPECT_EQ(again.acceleration, Counts::Zero(m.axes()));
  EXPECT_EQ(r.duration, 0.0);
  EXPECT_EQ(r.moving_axes, 0);
}

TEST(Motion, ShortMovesInLongStepsEndEarlyOnlyWhenTheUnitsAllowNothingCloser) {
  const Manipulator m = Manipulator::prototype();
  const DriveLimits limits = prototype_limits(m);
  Counts from = Counts::Zero(m.axes()), to = Counts::Zero(m.axes());
  to[m.feed_axis()] = 1500000;  // the whole stroke: about 30 s
  to[0] = 100;                  // 50 um of cable in 30 s: 3.3 counts/s
  to[1] = 3;
  Counts v(m.axes()), a(m.axes());
  const MotionResult r = synchronize(limits, from, to, v, a);
  ASSERT_GT(r.duration, 30.0);
  for (int axis : {0, 1}) {
    const double t = profile_duration(to[axis], v[axis], a[axis]);
    EXPECT_LE(t, r.duration + limits.end_tolerance) << "never late";
    std::int64_t vv, aa;
    EXPECT_FALSE(find_profile_ending_within(to[axis], r.duration - limits.end_tolerance,
                                            r.duration + limits.end_tolerance, limits.max_velocity[axis],
                                            limits.max_acceleration[axis], vv, aa));
  }
  EXPECT_NEAR(profile_duration(to[m.feed_axis()], v[m.feed_axis()], a[m.feed_axis()]), r.duration, 1e-6);
}

TEST(Motion, RefusesNonFiniteInputAndTargetsBeyondTheLimits) {
  const Manipulator m = Manipulator::prototype();
  const DriveLimits limits = prototype_limits(m);
  MotionWorkspace ws(m);
  StepSetpoints out(m);
  const Counts home = Counts::Zero(m.axes());
  Angles q = Angles::Zero(6, 2);
  q(2, 1) = std::nan("");
  EXPECT_EQ(plan_step(m, limits, ws, home, q, 0.0, out).status, MotionStatus::non_finite_input);
  q.setZero();
  MotionResult r = plan_step(m, limits, ws, home, q, m.rail_stroke + 1.0, out);
  EXPECT_EQ(r.status, MotionStatus::above_position_limit);
  EXPECT_EQ(r.axis, m.feed_axis());
  r = plan_step(m, limits, ws, home, q, -0.01, out);
  EXPECT_EQ(r.status, MotionStatus::below_position_limit);
  q(0, 0) = 1.2;  // far beyond 30 deg of yaw: some cable of section 1 leaves its range
  r = plan_step(m, limits, ws, home, q, 0.0, out);
  EXPECT_FALSE(r.ok());
  EXPECT_LT(r.axis, 3);
  EXPECT_STRNE(status_name(r.status), "ok");
}

TEST(MotionSoftwareLimits, GapExtremesMatchADenseSearchOfTheBox) {
  // Geometries with extremes on the boundary (the prototype) and inside the box (a short disc
  // offset lets the faces nearly touch at a small bend).
  for (const auto& [r, h, limit] : {std::tuple{25.0, 10.0, pi / 6}, std::tuple{25.0, 2.0, pi / 6},
                                    std::tuple{10.0, 10.0, 1.2}, std::tuple{25.0, 1.0, 0.1}}) {
    Manipulator m = Manipulator::prototype();
    m.cable_radius = r, m.disc_offset = h;
    for (double phi : {0.0, 0.3, 1.0, 2.0, pi / 2, 3.0, 4.4, 5.9}) {
      const GapRange range = gap_length_range(m, limit, 0.7 * limit, phi);
      double shortest = 1e300, longest = 0;
      const int n = 400;
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          const double g = gap_length(m, -limit + 2 * limit * i / n, 0.7 * (-limit + 2 * limit * j / n), phi);
          shortest = std::min(shortest, g), longest = std::max(longest, g);
        }
      EXPECT_LE(range.shortest, shortest + 1e-12) << "r " << r << " h " << h << " phi " << phi;
      EXPECT_GE(range.longest, longest - 1e-12) << "r " << r << " h " << h << " phi " << phi;
      // Tight: the grid comes within its resolution (the gap is Lipschitz with r + h) of the bound.
      const double resolution = (r + h) * 2.0 * limit / n;
      EXPECT_NEAR(range.shortest, shortest, resolution) << "r " << r << " h " << h << " phi " << phi;
      EXPECT_NEAR(range.longest, longest, resolution) << "r " << r << " h " << h << " phi " << phi;
    }
  }
}

TEST(MotionSoftwareLimits, NoConfigurationWithinTheJointLimitsLeavesThem) {
  Manipulator m = Manipulator::uniform(6, 185.0);
  m.angle_limits(2, 0) = 0.3, m.angle_limits(4, 1) = 0.9;  // non-uniform limits
  m.disc_offset = 20.0;  // so that 0.9 rad stays clear of the disc contact 2 atan(h/r)
  m.axis_direction[1] = -1, m.axis_direction[10] = -1;
  for (const Manipulator& arm : {Manipulator::prototype(), m}) {
    const DriveLimits limits = prototype_limits(arm);
    Eigen::VectorXd lo(arm.axes()), hi(arm.axes());
    axis_position_range(arm, lo, hi);
    std::mt19937 rng(13);
    std::uniform_int_distribution<int> pick(0, 2);
    CableMatrix dl(arm.sections(), 3);
    Counts targets(arm.axes());
    Eigen::VectorXd seen_lo = Eigen::VectorXd::Constant(arm.axes(), 1e300);
    Eigen::VectorXd seen_hi = Eigen::VectorXd::Constant(arm.axes(), -1e300);
    for (int trial = 0; trial < 100000; ++trial) {
      // Uniform in the box, or pushed to its faces and corners where the extremes live.
      Angles q = test::random_angles(arm, rng);
      if (trial % 2)
        for (int j = 0; j < arm.sections(); ++j)
          for (int a = 0; a < 2; ++a) {
            const int where = pick(rng);
            if (where < 2) q(j, a) = (where == 0 ? -1 : 1) * arm.angle_limits(j, a);
          }
      cable_displacements(arm, q, dl);
      const double base = arm.rail_stroke * (trial % 1001) / 1000.0;
      axis_counts(arm, dl, base, targets);
      for (int axis = 0; axis < arm.axes(); ++axis) {
        ASSERT_GE(targets[axis], limits.min_position[axis]) << "axis " << axis << " trial " << trial;
        ASSERT_LE(targets[axis], limits.max_position[axis]) << "axis " << axis << " trial " << trial;
      }
      for (int axis = 0; axis < arm.feed_axis(); ++axis) {
        const double x = dl(axis / 3, axis % 3);
        ASSERT_GE(x, lo[axis]);
        ASSERT_LE(x, hi[axis]);
        seen_lo[axis] = std::min(seen_lo[axis], x), seen_hi[axis] = std::max(seen_hi[axis], x);
      }
    }
    // And the bounds are not loose: sampling comes close to them.
    for (int axis = 0; axis < arm.feed_axis(); ++axis) {
      EXPECT_LT(seen_lo[axis] - lo[axis], 0.05 * (hi[axis] - lo[axis])) << "axis " << axis;
      EXPECT_LT(hi[axis] - seen_hi[axis], 0.05 * (hi[axis] - lo[axis])) << "axis " << axis;
    }
    EXPECT_EQ(limits.min_position[arm.feed_axis()] * arm.axis_direction[arm.feed_axis()] <= 0, true);
  }
}

TEST(MotionSoftwareLimits, TheExtremeConfigurationIsAttainedAndStaysInside) {
  // The bound of section 1 cables is reached exactly at the box optimum: evaluating the cable
  // model there lands on (not beyond) the limit.
  const Manipulator m = Manipulator::prototype();
  Eigen::VectorXd lo(m.axes()), hi(m.axes());
  axis_position_range(m, lo, hi);
  for (int i = 0; i < 3; ++i) {
    const GapRange g =
        gap_length_range(m, m.angle_limits(0, 0) + 1e-12, m.angle_limits(0, 1) + 1e-12, m.cable_angle(1, i));
    EXPECT_DOUBLE_EQ(lo[i], g.shortest - 2 * m.disc_offset);
    EXPECT_DOUBLE_EQ(hi[i], g.longest - 2 * m.disc_offset);
    EXPECT_LT(lo[i], 0.0);
    EXPECT_GT(hi[i], 0.0);
  }
  // Feed: 0 .. stroke exactly.
  const DriveLimits limits = prototype_limits(m);
  EXPECT_EQ(limits.min_position[m.feed_axis()], 0);
  EXPECT_EQ(limits.max_position[m.feed_axis()], 1500000);
}

TEST(MotionSoftwareLimits, ManySectionsStayCheapForUniformArms) {
  const Manipulator m = Manipulator::uniform(200, 90.0);
  Counts lo(m.axes()), hi(m.axes());
  software_position_limits(m, lo, hi);
  // Section k's cables cross k joints: the range grows with k.
  EXPECT_GT(hi[3 * 199] - lo[3 * 199], hi[0] - lo[0]);
}

TEST(MotionDriveLimits, AreRoundedDownToWholeCountsAndValidated) {
  const Manipulator m = Manipulator::prototype();
  const DriveLimits limits = drive_limits(m, 20.0001, 100.0, 50.0, 200.0);
  EXPECT_EQ(limits.max_velocity[0], 40000);  // 40000.2 counts/s -> 40000
  EXPECT_EQ(limits.max_velocity[m.feed_axis()], 50000);
  EXPECT_EQ(limits.max_acceleration[0], 200000);
  EXPECT_EQ(limits.max_acceleration[m.feed_axis()], 200000);
  EXPECT_TRUE(validation_error(m, limits).empty());
  EXPECT_THROW(drive_limits(m, 0.0, 100.0, 50.0, 200.0), std::invalid_argument);
  EXPECT_THROW(drive_limits(m, 20.0, 100.0, 50.0, 200.0, 0.0), std::invalid_argument);
  EXPECT_THROW(drive_limits(m, 1e-5, 100.0, 50.0, 200.0), std::invalid_argument);  // 0.02 counts/s
  DriveLimits bad = limits;
  bad.max_velocity.resize(3);
  EXPECT_NE(validation_error(m, bad).find("max_velocity: expected 19 values, got 3"), std::string::npos);
}

TEST(MotionNoAllocation, AStepRunsWithoutTheHeap) {
  const Manipulator m = Manipulator::uniform(10, 185.0);
  const DriveLimits limits = prototype_limits(m);
  MotionWorkspace ws(m);
  StepSetpoints out(m);
  std::mt19937 rng(1);
  const Angles q1 = test::random_angles(m, rng, 0.5), q2 = test::random_angles(m, rng, 0.5);
  Counts from = Counts::Zero(m.axes());
  Counts lo(m.axes()), hi(m.axes());

  Eigen::internal::set_is_malloc_allowed(false);
  const MotionResult r1 = plan_step(m, limits, ws, from, q1, 10.0, out);
  from = out.target;  // same size: a copy without allocation
  const MotionResult r2 = plan_step(m, limits, ws, from, q2, 12.0, out);
  const MotionResult r3 = synchronize(limits, from, out.target, out.velocity, out.acceleration);
  software_position_limits(m, lo, hi);
  Eigen::internal::set_is_malloc_allowed(true);

  EXPECT_TRUE(r1.ok() && r2.ok() && r3.ok());
  EXPECT_EQ(lo, limits.min_position);
  EXPECT_EQ(hi, limits.max_position);
}

TEST(MotionNoAllocation, TheGuardIsArmed) {
  Eigen::internal::set_is_malloc_allowed(false);
  EXPECT_DEATH(
      {
        Eigen::VectorXd v(100);
        v.setZero();
      },
      "");
  Eigen::internal::set_is_malloc_allowed(true);
}
