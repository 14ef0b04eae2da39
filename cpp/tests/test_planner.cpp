#include <gtest/gtest.h>

#include <random>

#include "planner_checks.hpp"
#include "serpentine/planner.hpp"

using namespace serpentine;

using test::expect_invariants;
using test::Snapshot;

TEST(Planner, StartsStraightOnTheRail) {
  const Planner p(Manipulator::prototype());
  EXPECT_EQ(p.history_size(), 1);
  EXPECT_EQ(p.base(), 0.0);
  EXPECT_LT((p.tip() - Vec3(0, 1110, 0)).norm(), 1e-12);
  EXPECT_EQ(p.angles().cwiseAbs().maxCoeff(), 0.0);
  expect_invariants(p);
}

TEST(Planner, AdvanceAlongTheRailFeedsTheBase) {
  Planner p(Manipulator::prototype());
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(p.advance(2.5).ok());
  EXPECT_NEAR(p.base(), 50.0, 1e-9);
  EXPECT_EQ(p.rail_exit(), static_cast<int>(p.path().size()) - 1);  // never left the rail axis
  expect_invariants(p);
}

class RandomSteering : public ::testing::TestWithParam<int> {};

TEST_P(RandomSteering, EveryStepKeepsEveryInvariant) {
  const int n = GetParam();
  const Manipulator m = Manipulator::uniform(n, 1000.0 / n);
  Planner p(m, {1 << 14, 1 << 14, true});
  std::mt19937 rng(n);
  std::uniform_real_distribution<double> turn(-0.02, 0.02);
  int refused = 0;
  for (int i = 0; i < 600; ++i) {
    const Snapshot before(p);
    const StepResult r = p.steer_relative(turn(rng), turn(rng), 2.0);
    if (!r.ok()) {
      ++refused;
      before.expect_same(p);
      continue;
    }
    const Vec3 tip = p.tip();
    expect_invariants(p, &tip);
    if (::testing::Test::HasFailure()) FAIL() << "step " << i;
  }
  EXPECT_LT(refused, 600);
}

INSTANTIATE_TEST_SUITE_P(Sections, RandomSteering, ::testing::Values(1, 6, 10, 100));

TEST(Planner, FollowLandsExactlyOnEveryTarget) {
  const Manipulator m = Manipulator::uniform(10, 90.0);
  Planner p(m);
  Points targets(40, 3);
  for (int i = 0; i < 40; ++i) {
    const double phi = 2 * pi * i / 40.0;
    targets.row(i) << 30 * (1 - std::cos(phi)), 900 + 700.0 * i / 40.0, 30 * std::sin(phi);
  }
  int target = 0, steps = 0;
  for (int i = 0; i < 40; ++i) {
    const StepResult r = p.follow(targets.row(i), 3.0, target, steps);
    ASSERT_TRUE(r.ok()) << describe(r);
    const Vec3 t = targets.row(i).transpose();
    expect_invariants(p, &t);
    EXPECT_EQ(p.tip(), t);  // exactly, not approximately
  }
}

/// Steers along `direction` in 5 mm steps until a step is refused; checks that the refused
/// step left the planner exactly as it was and returns its result.
StepResult steer_until_refused(Planner& p, const Vec3& direction) {
  for (int i = 0; i < 10000; ++i) {
    const Snapshot before(p);
    const StepResult r = p.steer(direction, 5.0);
    if (!r.ok()) {
      before.expect_same(p);
      return r;
    }
  }
  ADD_FAILURE() << "never refused";
  return {};
}

TEST(Planner, RefusesAnAngleBeyondItsLimitAndKeepsItsState) {
  Planner p(Manipulator::prototype());
  ASSERT_TRUE(p.advance(10).ok());
  const StepResult r = steer_until_refused(p, Vec3(-1, 1, 0));  // a 45 deg turn: too sharp
  EXPECT_EQ(r.status, Status::angle_limit);
  EXPECT_EQ(r.joint, 6);
  EXPECT_EQ(r.axis, Axis::yaw);
  EXPECT_EQ(r.step, p.history_size());
  EXPECT_GT(r.value, pi / 6);
  EXPECT_DOUBLE_EQ(r.limit, pi / 6);
  const std::string words = describe(r);
  EXPECT_NE(words.find("step " + std::to_string(r.step) + " refused: joint 6 yaw would be"),
            std::string::npos)
      << words;
  EXPECT_NE(words.find("beyond its limit 30.0000 deg"), std::string::npos) << words;
  EXPECT_TRUE(p.advance(1).ok());  // and it still works afterwards
}

TEST(Planner, RefusesAPitchBeyondItsLimit) {
  Planner p(Manipulator::prototype());
  const StepResult r = steer_until_refused(p, Vec3(0, 1, -1.2));
  EXPECT_EQ(r.status, Status::angle_limit);
  EXPECT_EQ(r.axis, Axis::pitch);
  EXPECT_LT(r.value, -pi / 6);
}

TEST(Planner, RefusesATotalBendBeyondItsLimit) {
  Manipulator m = Manipulator::prototype();
  m.total_bend_limit = 0.4;  // each axis may reach 0.52 rad, the two together only 0.4
  Planner p(m);
  const StepResult r = steer_until_refused(p, Vec3(-0.5, 1, 0.5));
  EXPECT_EQ(r.status, Status::angle_limit);
  EXPECT_EQ(r.axis, Axis::bend);
  EXPECT_GT(r.value, 0.4);
}

TEST(Planner, RefusesToTakeTheBasePastTheRailExit) {
  // Leave the rail axis at once, then keep going: the tip may travel at most one arm length
  // beyond the rail exit.
  const Manipulator m = Manipulator::uniform(3, 100.0);
  Planner p(m);
  ASSERT_TRUE(p.steer(Vec3(0, 1, 0.01), 1.0).ok());
  const Vec3 exit = p.path()[p.rail_exit()];
  EXPECT_NEAR(exit.y(), 300.0, 1e-12);
  StepResult r;
  double travelled = 1.0;
  for (;;) {
    const Snapshot before(p);
    r = p.steer(Vec3(0, 1, 0.01), 1.0);
    if (!r.ok()) {
      before.expect_same(p);
      break;
    }
    travelled += 1.0;
  }
  EXPECT_EQ(r.status, Status::rail_exit);
  EXPECT_NEAR(travelled, 300.0, 1.0 + 1e-9);
  EXPECT_LE(p.base(), exit.y() + 1e-9);
}

TEST(Planner, RefusesToPassTheStroke) {
  Manipulator m = Manipulator::uniform(2, 100.0);
  m.rail_stroke = 30.0;
  Planner p(m);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(p.advance(10.0).ok());
  const Snapshot before(p);
  const StepResult r = p.advance(0.5);
  EXPECT_EQ(r.status, Status::stroke);
  EXPECT_NEAR(r.value, 30.5, 1e-9);
  EXPECT_EQ(r.limit, 30.0);
  before.expect_same(p);
}

TEST(Planner, RefusesBadInput) {
  Planner p(Manipulator::prototype());
  const Snapshot before(p);
  EXPECT_EQ(p.advance(0.0).status, Status::invalid_input);
  EXPECT_EQ(p.advance(-1.0).status, Status::invalid_input);
  EXPECT_EQ(p.advance(std::nan("")).status, Status::invalid_input);
  EXPECT_EQ(p.steer(Vec3::Zero(), 1.0).status, Status::invalid_input);
  EXPECT_EQ(p.move_tip_to(Vec3(0, std::numeric_limits<double>::infinity(), 0)).status, Status::invalid_input);
  EXPECT_EQ(p.move_tip_to(p.tip()).status, Status::invalid_input);
  EXPECT_EQ(p.retract(1).status, Status::history);
  before.expect_same(p);
}

TEST(Planner, CapacityIsARefusalNotAnAllocation) {
  Planner p(Manipulator::prototype(), {4, 3, false});
  EXPECT_TRUE(p.advance(1).ok());
  EXPECT_TRUE(p.advance(1).ok());
  const Snapshot before(p);
  EXPECT_EQ(p.advance(1).status, Status::capacity);
  before.expect_same(p);
  p.reserve(64, 64);
  EXPECT_TRUE(p.advance(1).ok());
}

TEST(Planner, RetractReturnsExactlyToTheStart) {
  Planner p(Manipulator::uniform(10, 90.0));
  const Snapshot start(p);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> turn(-0.03, 0.03);
  std::vector<Snapshot> seen;
  for (int i = 0; i < 200; ++i) {
    seen.emplace_back(p);
    if (!p.steer_relative(turn(rng), turn(rng), 3.0).ok()) seen.pop_back();
  }
  seen.emplace_back(p);
  ASSERT_TRUE(p.aim(p.tip_direction() + Vec3(0.05, 0, 0)).ok());
  ASSERT_TRUE(p.advance(5).ok());
  ASSERT_TRUE(p.retract(2).ok());
  seen.back().expect_same(p);  // the aim is undone: the path's cut-off tail is back
  // back through the history one entry at a time, then all at once
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(p.retract(1).ok());
    seen[seen.size() - 2 - i].expect_same(p);
  }
  ASSERT_TRUE(p.retract(p.history_size() - 1).ok());
  start.expect_same(p);
  expect_invariants(p);
}

TEST(Planner, AimTurnsOnlyTheDistalSection) {
  Planner p(Manipulator::uniform(10, 90.0));
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(p.steer_relative(0.01, 0.005, 3.0).ok());
  const Points before = p.joints();
  const Vec3 direction = Vec3(0.1, 1.0, -0.05).normalized();
  const StepResult r = p.aim(direction);
  ASSERT_TRUE(r.ok()) << describe(r);
  EXPECT_LT((p.joints().topRows(10) - before.topRows(10)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((p.tip_direction() - direction).norm(), 1e-12);
  expect_invariants(p);
  // the path now runs on along the new direction: advancing keeps every invariant
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(p.advance(3.0).ok());
  expect_invariants(p);
  EXPECT_LT((p.tip_direction() - direction).norm(), 1e-9);
}

TEST(Planner, AimBeyondTheLimitIsRefused) {
  Planner p(Manipulator::prototype());
  const Snapshot before(p);
  const StepResult r = p.aim(Vec3(0, 1, 1));  // 45 deg pitch at joint 6
  EXPECT_EQ(r.status, Status::angle_limit);
  EXPECT_EQ(r.joint, 6);
  EXPECT_EQ(r.axis, Axis::pitch);
  before.expect_same(p);
}

/// Path segments the joint searches look at over 1000 steps of `step`.
template <class Step>
long work_of_1000_steps(Planner& p, Step step) {
  const long before = p.segments_visited();
  for (int i = 0; i < 1000; ++i) {
    const StepResult r = step(i);
    EXPECT_TRUE(r.ok()) << describe(r);
  }
  return p.segments_visited() - before;
}

TEST(Planner, StepCostDoesNotDependOnThePathLength) {
  // A short arm fed along the rail in 0.01 mm steps: after the first arm length every joint
  // walks the same finely stepped path, and the work per step stays the same from 2e4 to 1e5
  // points of path (a global search would grow with them).
  Planner p(Manipulator::uniform(10, 10.0), {1 << 17, 1 << 17, false});
  const auto feed = [&](int) { return p.advance(0.01); };
  for (int i = 0; i < 20; ++i) work_of_1000_steps(p, feed);
  const long early = work_of_1000_steps(p, feed);
  for (int i = 21; i < 99; ++i) work_of_1000_steps(p, feed);
  const long late = work_of_1000_steps(p, feed);
  expect_invariants(p);
  EXPECT_EQ(p.path().size(), 100002u);
  EXPECT_EQ(early, late);
  EXPECT_LE(late, 1000 * 10 * 2);  // at most two segments per joint per step
}

TEST(Planner, SteeringVisitsAtMostTwoSegmentsPerJointPerStep) {
  Planner p(Manipulator::uniform(10, 185.0), {1 << 17, 1 << 17, false});
  for (int k = 0; k < 100; ++k) {
    const long work = work_of_1000_steps(
        p, [&](int i) { return p.steer_relative(k % 2 ? 1e-4 : -1e-4, i % 2 ? 1e-5 : 0, 0.01); });
    EXPECT_LE(work, 1000 * 10 * 2) << "after " << 1000 * k << " steps";
  }
  expect_invariants(p);
}

TEST(Planner, RefusesToMoveTheTipBack) {
  Planner p(Manipulator::prototype());
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(p.advance(5.0).ok());
  const Snapshot before(p);
  StepResult r = p.steer(Vec3(0, -1, 0), 5.0);
  EXPECT_EQ(r.status, Status::backward);
  EXPECT_NEAR(r.value, pi, 1e-12);
  EXPECT_NE(describe(r).find("retract"), std::string::npos);
  r = p.move_tip_to(p.tip() + Vec3(5, 0, 0));  // exactly sideways: 90 deg
  EXPECT_EQ(r.status, Status::backward);
  before.expect_same(p);
}

TEST(Planner, RepeatedAimsAskForMoreUndoRoom) {
  Planner p(Manipulator::prototype(), {64, 4096, false});
  ASSERT_TRUE(p.advance(5.0).ok());
  StepResult r;
  int aims = 0;
  while ((r = p.aim(Vec3(0.05 * (aims % 2 ? 1 : -1), 1, 0))).ok()) ++aims;
  EXPECT_EQ(r.status, Status::capacity);
  EXPECT_EQ(r.value, 1);  // the undo room
  EXPECT_NE(describe(r).find("undo storage"), std::string::npos);
  p.reserve(64, 4096, 4 * p.undo_capacity());
  EXPECT_TRUE(p.aim(Vec3(0, 1, 0)).ok());
  ASSERT_TRUE(p.retract(aims + 1).ok());
  expect_invariants(p);
}

TEST(Planner, ACopyKeepsItsReservedRoom) {
  Planner p(Manipulator::prototype(), {256, 256, false});
  ASSERT_TRUE(p.advance(1.0).ok());
  Planner copy = p;
  EXPECT_EQ(copy.path().capacity(), p.path().capacity());
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(copy.advance(1.0).ok());
  EXPECT_EQ(p.history_size(), 2);
}

TEST(Planner, SectionDeviationMatchesTheClosedFormAtACorner) {
  // A corner of pi/6 in the path: the section that straddles it symmetrically is
  // (L/2) tan(theta/2) from the corner.
  const double L = 185.0, theta = pi / 6;
  Planner p(Manipulator::uniform(6, L), {1 << 14, 1 << 14, true});
  const Vec3 corner = p.tip();
  const Vec3 out(-std::sin(theta), std::cos(theta), 0.0);
  double best = 0.0;
  for (int i = 0; i < 300; ++i) {
    ASSERT_TRUE(p.move_tip_to(corner + (i + 1) * 0.5 * out).ok());
    best = std::max(best, p.section_deviation().maxCoeff());
  }
  EXPECT_NEAR(best, L / 2 * std::tan(theta / 2), 0.05);
  EXPECT_LE(best, L / 2 * std::tan(theta / 2) + 1e-9);
}
