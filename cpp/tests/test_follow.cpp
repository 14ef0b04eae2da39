// Mode 3, follow (docs/design.md §5): a leg of length d takes exactly ceil(d / step) equal steps and
// lands exactly on its target; what a follow cannot do is refused before it moves.

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "planner_checks.hpp"
#include "serpentine/planner.hpp"

using namespace serpentine;
using test::expect_invariants;
using test::Snapshot;

namespace {

/// `count` waypoints `spacing` mm apart from the tip of the straight arm, the heading turning by
/// up to `turn` rad (yaw and pitch) at each: a gentle random curve, feasible for the prototype.
Points waypoints(const Planner& p, std::mt19937& rng, int count, double spacing, double turn) {
  std::uniform_real_distribution<double> u(-turn, turn);
  Points out(count, 3);
  Vec3 at = p.tip(), heading = p.tip_direction();
  for (int i = 0; i < count; ++i) {
    heading = (Eigen::AngleAxisd(u(rng), Vec3::UnitZ()) * Eigen::AngleAxisd(u(rng), Vec3::UnitX()) * heading)
                  .normalized();
    at += spacing * heading;
    out.row(i) = at.transpose();
  }
  return out;
}

/// Follows `targets` one step per slice, checking every invariant after every step, and returns
/// the steps each leg took (a leg ends when the tip lands exactly on its target; a target within
/// min_step of the tip takes none); fails the test on a refusal.
std::vector<long> follow_checking_every_step(Planner& p, const Points& targets, double step) {
  std::vector<long> per_leg(targets.rows(), 0);
  Planner::FollowCursor cursor;
  int leg = 0;
  const auto skip_reached = [&] {
    while (leg < targets.rows() && (Vec3(targets.row(leg).transpose()) - p.tip()).norm() < min_step) ++leg;
  };
  skip_reached();
  while (!cursor.done(targets)) {
    const Vec3 from = p.tip();
    const StepResult r = p.follow(targets, step, cursor, 1);
    EXPECT_TRUE(r.ok()) << describe(r);
    if (!r.ok() || p.tip() == from) break;
    EXPECT_LT(leg, targets.rows()) << "a step after the last target";
    if (leg >= targets.rows()) break;
    ++per_leg[leg];
    const Vec3 tip = p.tip();
    expect_invariants(p, &tip);
    EXPECT_LE((tip - from).norm(), step * (1 + leg_step_slack)) << "step " << cursor.steps_taken;
    if (tip == Vec3(targets.row(leg).transpose())) {  // exactly
      ++leg;
      skip_reached();
    }
    if (::testing::Test::HasFailure()) {
      ADD_FAILURE() << "at step " << cursor.steps_taken << ", target " << leg;
      break;
    }
  }
  EXPECT_TRUE(cursor.done(targets));
  EXPECT_EQ(leg, targets.rows()) << "the tip did not land exactly on every target";
  return per_leg;
}

/// The length of every segment of the path from point `first` on.
std::vector<double> segment_lengths(const Path& path, std::size_t first) {
  std::vector<double> out;
  for (std::size_t k = first; k + 1 < path.size(); ++k) out.push_back((path[k + 1] - path[k]).norm());
  return out;
}

}  // namespace

TEST(Follow, LegsAtAMultipleOfTheStepTakeExactlyThatManySteps) {
  // 40 random curves through waypoints 40 mm apart at 5 mm steps: 8 steps of 5 mm per leg, no
  // sliver of rounding length (whose direction is noise, and was once refused as "backward").
  std::mt19937 rng(40);
  for (int path = 0; path < 40; ++path) {
    Planner p(Manipulator::prototype());
    const std::size_t start = p.path().size();
    const Points targets = waypoints(p, rng, 20, 40.0, 0.03);
    const std::vector<long> per_leg = follow_checking_every_step(p, targets, 5.0);
    ASSERT_FALSE(::testing::Test::HasFailure()) << "path " << path;
    for (long n : per_leg) EXPECT_EQ(n, 8) << "path " << path;
    EXPECT_EQ(p.history_size(), 1 + 20 * 8);
    for (double length : segment_lengths(p.path(), start - 1))
      EXPECT_NEAR(length, 5.0, 1e-9) << "path " << path;
  }
}

TEST(Follow, OtherLegsTakeCeilOfTheirLengthOverTheStepInEqualSteps) {
  Planner p(Manipulator::prototype());
  const Vec3 tip = p.tip(), ahead = Vec3::UnitY();
  Points targets(4, 3);
  targets.row(0) = (tip + 41.0 * ahead).transpose();                        // 9 steps of 41/9 mm
  targets.row(1) = (tip + 41.3 * ahead).transpose();                        // 1 step of 0.3 mm
  targets.row(2) = (tip + 54.3 * ahead + Vec3(0.5, 0, 0)).transpose();      // 3 steps of a 13.0096 mm leg
  targets.row(3) = (tip + 54.3 * ahead + Vec3(0.5, 0, 1e-10)).transpose();  // within min_step: no step
  const std::size_t start = p.path().size();
  EXPECT_EQ(p.follow_steps(targets, 5.0), 13.0);
  const std::vector<long> per_leg = follow_checking_every_step(p, targets, 5.0);
  EXPECT_EQ(per_leg, (std::vector<long>{9, 1, 3, 0}));
  const std::vector<double> lengths = segment_lengths(p.path(), start - 1);
  ASSERT_EQ(lengths.size(), 13u);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(lengths[k], 41.0 / 9, 1e-12);
  EXPECT_NEAR(lengths[9], 0.3, 1e-12);
  const double leg = std::hypot(13.0, 0.5);
  for (int k = 10; k < 13; ++k) EXPECT_NEAR(lengths[k], leg / 3, 1e-12);
  EXPECT_LT((p.tip() - Vec3(targets.row(3).transpose())).norm(), min_step);
}

TEST(Follow, TinyAndHugeStepsAndLengths) {
  {  // micrometre steps: 10 steps of 1 um per 10 um leg
    Planner p(Manipulator::prototype());
    Points targets(3, 3);
    for (int i = 0; i < 3; ++i) targets.row(i) = (p.tip() + Vec3(0, 0.01 * (i + 1), 0)).transpose();
    EXPECT_EQ(follow_checking_every_step(p, targets, 1e-3), (std::vector<long>{10, 10, 10}));
    // A target 2 min_step away is one step; half of it is no step at all.
    Points close(2, 3);
    close.row(0) = (p.tip() + Vec3(0, 2 * min_step, 0)).transpose();
    close.row(1) = (Vec3(close.row(0).transpose()) + Vec3(0, 0.5 * min_step, 0)).transpose();
    EXPECT_EQ(follow_checking_every_step(p, close, 5.0), (std::vector<long>{1, 0}));
  }
  {  // a 200 m arm on a 1 km rail: legs of 4 m at 0.5 m steps, and one step per leg of a huge step
    Manipulator m = Manipulator::uniform(4, 5e4);
    m.rail_stroke = 1e6;
    Planner p(m);
    std::mt19937 rng(7);
    const Points targets = waypoints(p, rng, 10, 4000.0, 0.003);
    for (long n : follow_checking_every_step(p, targets, 500.0)) EXPECT_EQ(n, 8);
    Points more = waypoints(p, rng, 5, 4000.0, 0.003);
    for (long n : follow_checking_every_step(p, more, 1e300)) EXPECT_EQ(n, 1);
  }
}

TEST(Follow, InSlicesTakesTheSameStepsAsInOneGo) {
  std::mt19937 rng(5);
  Planner whole(Manipulator::prototype()), sliced(Manipulator::prototype());
  const Points targets = waypoints(whole, rng, 30, 23.0, 0.03);
  int target = 0, steps = 0;
  ASSERT_TRUE(whole.follow(targets, 3.0, target, steps).ok());
  Planner::FollowCursor cursor;
  int slices = 0;
  while (!cursor.done(targets)) {
    ASSERT_TRUE(sliced.follow(targets, 3.0, cursor, 7).ok());
    ++slices;
  }
  EXPECT_EQ(cursor.steps_taken, steps);
  EXPECT_EQ(cursor.total_steps, steps);
  EXPECT_EQ(slices, (steps + 6) / 7);
  EXPECT_EQ(sliced.path().size(), whole.path().size());
  for (std::size_t k = 0; k < whole.path().size(); ++k) EXPECT_EQ(sliced.path()[k], whole.path()[k]) << k;
  EXPECT_EQ(sliced.joints(), whole.joints());
}

TEST(Follow, RefusesUpFrontWhatTakesMoreStepsThanItsBound) {
  Planner p(Manipulator::prototype());
  ASSERT_TRUE(p.advance(5.0).ok());
  const Snapshot before(p);
  Points targets(2, 3);
  targets.row(0) = (p.tip() + Vec3(0, 50, 0)).transpose();
  targets.row(1) = (p.tip() + Vec3(0, 100, 0)).transpose();
  int target = -1, steps = -1;
  StepResult r = p.follow(targets, 1e-6, target, steps);
  EXPECT_EQ(r.status, Status::too_many_steps);
  EXPECT_EQ(r.value, 1e8);
  EXPECT_EQ(r.limit, max_follow_steps);
  EXPECT_EQ(steps, 0);
  const std::string words = describe(r);
  EXPECT_NE(words.find("the targets take 100000000 steps, more than the 1000000 one follow may take"),
            std::string::npos)
      << words;
  before.expect_same(p);
  r = p.follow(targets, 1e-300, target, steps);  // a count beyond any integer type
  EXPECT_EQ(r.status, Status::too_many_steps);
  EXPECT_NE(describe(r).find("1e+302 steps"), std::string::npos) << describe(r);
  before.expect_same(p);
  EXPECT_TRUE(p.follow(targets, 0.1, target, steps).ok());  // 1000 steps: well within
  EXPECT_EQ(steps, 1000);
}

TEST(Follow, NamesATargetBeyondTheReachOfTheRailAndTheArm) {
  const Manipulator m = Manipulator::prototype();  // 1110 mm of arm on a 1500 mm stroke
  Planner p(m);
  const Snapshot before(p);
  Points targets(5, 3);
  for (int i = 0; i < 5; ++i) targets.row(i) << 0.0, 1200.0 + 100.0 * i, 0.0;
  targets.row(3) << 0.0, 1110.0 + 1500.0 + 4200.0, 0.0;
  int target = -1, steps = -1;
  StepResult r = p.follow(targets, 5.0, target, steps);
  EXPECT_EQ(r.status, Status::out_of_reach);
  EXPECT_EQ(r.target, 3);
  EXPECT_EQ(target, 3);
  EXPECT_NEAR(r.value, 4200.0, 1e-9);
  EXPECT_EQ(r.limit, 1110.0);
  const std::string words = describe(r);
  EXPECT_NE(words.find("target 3 is 4200.0 mm beyond the reach of the rail and the arm"), std::string::npos)
      << words;
  before.expect_same(p);
  targets.row(3) << 3000.0, 700.0, -500.0;  // off to the side of the rail's stretch
  r = p.follow(targets, 5.0, target, steps);
  EXPECT_EQ(r.status, Status::out_of_reach);
  EXPECT_NEAR(r.value, std::hypot(3000.0, 500.0) - 1110.0, 1e-9);
  before.expect_same(p);
  // The farthest point within reach is not refused as out of reach (a step may still refuse it).
  EXPECT_LE(reach_excess(m, Vec3(0.0, 1110.0 + 1500.0, 0.0)), 0.0);
  EXPECT_LE(reach_excess(m, Vec3(1110.0, 300.0, 0.0)), 1e-12);
}

TEST(Follow, AStepRefusedOnTheWayNamesItsTarget) {
  Planner p(Manipulator::prototype());
  Points targets(2, 3);
  targets.row(0) = (p.tip() + Vec3(0, 100, 0)).transpose();
  targets.row(1) = (p.tip() + Vec3(150, 110, 0)).transpose();  // a right-angle turn
  int target = -1, steps = -1;
  const StepResult r = p.follow(targets, 5.0, target, steps);
  EXPECT_EQ(r.status, Status::angle_limit);
  EXPECT_EQ(r.target, 1);
  EXPECT_EQ(target, 1);
  EXPECT_GE(steps, 20);
}

TEST(Follow, ChordDeviationSkipsOnlyThePointsOfStraightLegs) {
  // The deviation over the corners alone equals the one over every path point, at every step.
  Planner p(Manipulator::uniform(6, 185.0), {1 << 14, 1 << 14, true});
  std::mt19937 rng(11);
  const Points targets = waypoints(p, rng, 30, 37.0, 0.08);
  Planner::FollowCursor cursor;
  while (!cursor.done(targets)) {
    ASSERT_TRUE(p.follow(targets, 0.7, cursor, 13).ok());
    const auto& loc = p.locations();
    for (int j = 1; j <= 6; ++j) {
      const Vec3 a = p.path().at(loc[j - 1]), d = p.path().at(loc[j]) - a;
      double worst = 0.0;  // every point strictly between the two joints
      for (int k = loc[j - 1].segment + 1; k <= loc[j].segment; ++k) {
        const Vec3 q = p.path()[k] - a;
        worst = std::max(worst, (q - std::clamp(q.dot(d) / d.squaredNorm(), 0.0, 1.0) * d).norm());
      }
      ASSERT_NEAR(p.section_deviation()[j - 1], worst, 1e-12) << "section " << j;
      ASSERT_NEAR(p.history_deviation(p.history_size() - 1)[j - 1], worst, 1e-12);
    }
  }
  EXPECT_GT(p.section_deviation().maxCoeff(), 0.1);
}
