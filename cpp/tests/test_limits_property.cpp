// The joint limits hold exactly, at every joint, for yaw, pitch and total bend: the planner,
// steered into a limit with ever shorter steps, accepts arrangements up to it (within a hair)
// and none beyond (a limit widened or narrowed by 1 % fails here); both limit checks agree
// with the definition on both sides of every limit; aim and the backward rule are checked at
// every angle of a sweep, not at one.

#include <gtest/gtest.h>

#include <random>

#include "serpentine/planner.hpp"

using namespace serpentine;

namespace {

constexpr double deg = pi / 180.0;
constexpr double within = 1e-9;  // rad: rounding of angles computed by geometry
constexpr double hair = 1e-6;    // rad: how close the bisection must come to the limit

/// Every accepted arrangement: within every limit (the angle check of kinematics.hpp, not the
/// planner's cosine check), the base joint on the rail axis and the base within the stroke.
void expect_valid(const Planner& p, const char* where) {
  const Manipulator& m = p.model();
  const LimitViolation v = check_limits(m, p.angles(), within);
  EXPECT_TRUE(v.ok()) << where << ": accepted joint " << v.joint << " " << axis_name(v.axis) << " = "
                      << v.value / deg << " deg beyond its limit " << v.limit / deg << " deg";
  EXPECT_NEAR(p.joints()(0, 0), 0.0, 1e-9) << where << ": base joint off the rail";
  EXPECT_NEAR(p.joints()(0, 2), m.base_height, 1e-9) << where << ": base joint off the rail";
  EXPECT_GE(p.base(), -1e-9) << where;
  EXPECT_LE(p.base(), m.rail_stroke + 1e-9) << where;
}

/// The joint's value on an axis: |yaw|, |pitch| or the total bend, rad.
double value_of(const Planner& p, int joint, Axis axis) {
  const auto q = p.angles().row(joint - 1);
  return axis == Axis::bend ? bend_angle(q[0], q[1]) : std::abs(q[static_cast<int>(axis)]);
}

double limit_of(const Manipulator& m, int joint, Axis axis) {
  return axis == Axis::bend ? m.total_bend_limit : m.angle_limits(joint - 1, static_cast<int>(axis));
}

/// Steers along `direction` (base frame) from `step` mm, halving the step at every refusal
/// until it is below 1e-7 mm. Checks every accepted arrangement and that every refusal leaves
/// the planner as it was; returns the last refusal.
StepResult push_into_limit(Planner& p, const Vec3& direction, double step = 5.0) {
  StepResult refused;
  for (int i = 0; i < 100000 && step > 1e-7; ++i) {
    const Angles angles = p.angles();
    const int history = p.history_size();
    const StepResult r = p.steer(direction, step);
    if (r.ok()) {
      expect_valid(p, "after an accepted step");
    } else {
      EXPECT_EQ(p.angles(), angles) << "a refused step changed the planner";
      EXPECT_EQ(p.history_size(), history);
      refused = r;
      step /= 2;
    }
    if (::testing::Test::HasFailure()) return r;
  }
  EXPECT_FALSE(refused.ok()) << "never refused";
  return refused;
}

struct Case {
  int joint;  // 1-based, the joint whose limit is the tight one
  Axis axis;
  double sign;
};

std::string name_of(const ::testing::TestParamInfo<Case>& info) {
  return "joint" + std::to_string(info.param.joint) + "_" + axis_name(info.param.axis) +
         (info.param.sign > 0 ? "_plus" : "_minus");
}

std::vector<Case> every_joint_axis_and_side() {
  std::vector<Case> cases;
  for (int joint = 1; joint <= 6; ++joint)
    for (Axis axis : {Axis::yaw, Axis::pitch})
      for (double sign : {1.0, -1.0}) cases.push_back({joint, axis, sign});
  return cases;
}

}  // namespace

// A corner of 20 deg in the path travels back along the arm as it advances; one joint has a
// 10 deg limit on one axis (every other limit is 30 deg), so that joint, and only it, meets its
// limit when the corner nears it.
class SteerIntoTheLimit : public ::testing::TestWithParam<Case> {};

TEST_P(SteerIntoTheLimit, AcceptsUpToTheLimitAndNothingBeyond) {
  const Case c = GetParam();
  Manipulator m = Manipulator::prototype();
  m.angle_limits(c.joint - 1, static_cast<int>(c.axis)) = 10.0 * deg;
  Planner p(m);
  ASSERT_TRUE(p.advance(20.0).ok());
  const double turn = 20.0 * deg;
  const Vec3 direction = c.axis == Axis::yaw ? Vec3(c.sign * std::sin(turn), std::cos(turn), 0.0)
                                             : Vec3(0.0, std::cos(turn), c.sign * std::sin(turn));
  const StepResult r = push_into_limit(p, direction);
  ASSERT_EQ(r.status, Status::angle_limit) << describe(r);
  EXPECT_EQ(r.joint, c.joint) << describe(r);
  EXPECT_EQ(r.axis, c.axis) << describe(r);
  const double limit = limit_of(m, c.joint, c.axis);
  EXPECT_DOUBLE_EQ(r.limit, limit);
  EXPECT_GT(std::abs(r.value), limit) << "refused within the limit: " << describe(r);
  // The last accepted arrangement is at the limit, not short of it: the planner uses the whole
  // range the model allows.
  EXPECT_GE(value_of(p, c.joint, c.axis), limit - hair) << describe(r);
  EXPECT_LE(value_of(p, c.joint, c.axis), limit + within) << describe(r);
}

INSTANTIATE_TEST_SUITE_P(EveryJointAxisAndSide, SteerIntoTheLimit,
                         ::testing::ValuesIn(every_joint_axis_and_side()), name_of);

// Total bend: a diagonal corner whose yaw and pitch each stay within their 30 deg limits but
// whose bend is beyond a 20 deg total bend limit, in all four diagonals. The distal joint meets
// the bend limit first (every joint sees the whole corner in turn); the bend check of every
// other joint is covered by BothLimitChecksAgreeWithTheDefinition.
TEST(SteerIntoTheLimit, TotalBendUpToTheLimitAndNothingBeyond) {
  Manipulator m = Manipulator::prototype();
  m.total_bend_limit = 20.0 * deg;
  for (double sx : {1.0, -1.0})
    for (double sz : {1.0, -1.0}) {
      SCOPED_TRACE(testing::Message() << "diagonal " << sx << ", " << sz);
      Planner p(m);
      ASSERT_TRUE(p.advance(20.0).ok());
      const double turn = 25.0 * deg;
      const Vec3 direction(sx * std::sin(turn) * std::sqrt(0.5), std::cos(turn),
                           sz * std::sin(turn) * std::sqrt(0.5));
      const StepResult r = push_into_limit(p, direction);
      ASSERT_EQ(r.status, Status::angle_limit) << describe(r);
      EXPECT_EQ(r.joint, m.sections()) << describe(r);
      EXPECT_EQ(r.axis, Axis::bend) << describe(r);
      EXPECT_GT(r.value, m.total_bend_limit);
      EXPECT_GE(value_of(p, m.sections(), Axis::bend), m.total_bend_limit - hair);
      EXPECT_LE(value_of(p, m.sections(), Axis::bend), m.total_bend_limit + within);
    }
}

// The stroke: fed straight along the rail, the base goes up to the end of the stroke exactly.
TEST(SteerIntoTheLimit, TheBaseFeedsUpToTheStrokeAndNotBeyond) {
  const Manipulator m = Manipulator::prototype();
  Planner p(m);
  const StepResult r = push_into_limit(p, Vec3(0, 1, 0), 50.0);
  ASSERT_EQ(r.status, Status::stroke) << describe(r);
  EXPECT_GT(r.value, m.rail_stroke);
  EXPECT_GE(p.base(), m.rail_stroke - 1e-6);
  EXPECT_LE(p.base(), m.rail_stroke + 1e-9);
}

// Random steering hard enough to hit the limits again and again (not the gentle steering of
// test_planner): every accepted arrangement is within every limit.
TEST(SteerIntoTheLimit, RandomSteeringIntoTheLimitsNeverAcceptsBeyondThem) {
  Manipulator m = Manipulator::uniform(8, 120.0, 20.0 * deg);
  m.total_bend_limit = 25.0 * deg;
  Planner p(m, {1 << 14, 1 << 14});
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> turn(-0.6, 0.6), length(0.5, 4.0);
  int angle_refusals = 0;
  double yaw = 0.0, pitch = 0.0;
  for (int i = 0; i < 3000; ++i) {
    if (i % 40 == 0) yaw = turn(rng), pitch = turn(rng);  // held for a while: the bends build up
    const StepResult r = p.steer_relative(yaw, pitch, length(rng));
    if (r.status == Status::angle_limit) ++angle_refusals;
    if (r.ok()) expect_valid(p, "random steering");
    if (::testing::Test::HasFailure()) FAIL() << "step " << i;
    if (p.history_size() > (1 << 14) - 2) break;
  }
  EXPECT_GT(angle_refusals, 100) << "the steering did not press on the limits";
}

// Both checks (angles, and the planner's cosines) against the definition |yaw| <= limit,
// |pitch| <= limit, acos(cos yaw cos pitch) <= bend limit, a millionth inside and outside every
// limit of every joint, on both sides.
TEST(LimitChecks, BothLimitChecksAgreeWithTheDefinition) {
  Manipulator m = Manipulator::uniform(5, 100.0, 25.0 * deg);
  for (int j = 0; j < 5; ++j)  // all different, and each below the bend limit
    m.angle_limits(j, 0) = (15.0 + 2.0 * j) * deg, m.angle_limits(j, 1) = (14.0 + 2.0 * j) * deg;
  m.total_bend_limit = 24.0 * deg;
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> cos_limits(5, 3);
  limit_cosines(m, cos_limits);
  Points joints(6, 3);
  JointCosines cosines(5, 4);
  Mat3 frame;
  const auto check_both = [&](const Angles& q, bool inside, const std::string& what) {
    const LimitViolation by_angles = check_limits(m, q);
    forward_kinematics(m, q, 0.0, joints);
    joints_to_cosines(joints, cosines, frame);
    const LimitViolation by_cosines = check_limits(m, cos_limits, cosines);
    EXPECT_EQ(by_angles.ok(), inside) << what << " (angle check)";
    EXPECT_EQ(by_cosines.ok(), inside) << what << " (cosine check)";
  };
  const double eps = 1e-6;
  for (int j = 0; j < 5; ++j) {
    for (int a = 0; a < 2; ++a)
      for (double sign : {1.0, -1.0})
        for (double f : {1.0 - eps, 1.0 + eps}) {
          Angles q = Angles::Zero(5, 2);
          q(j, a) = sign * f * m.angle_limits(j, a);
          // The other axis at zero: the bend is the angle itself, within the bend limit.
          check_both(q, f < 1.0,
                     "joint " + std::to_string(j + 1) + " axis " + std::to_string(a) + " at " +
                         std::to_string(sign * f) + " x its limit");
        }
    // The bend: both axes within their limits, the bend a millionth inside or outside its own.
    for (double azimuth = 10.0; azimuth < 360.0; azimuth += 40.0)
      for (double f : {1.0 - eps, 1.0 + eps}) {
        const double bend = f * m.total_bend_limit, phi = azimuth * deg;
        // A direction at `bend` from the parent's y axis, turned by `phi` about it.
        const Vec3 d(std::sin(bend) * std::cos(phi), std::cos(bend), std::sin(bend) * std::sin(phi));
        Angles q = Angles::Zero(5, 2);
        q(j, 0) = std::atan2(-d.x(), d.y());
        q(j, 1) = std::atan2(d.z(), std::hypot(d.x(), d.y()));
        if (std::abs(q(j, 0)) > m.angle_limits(j, 0) || std::abs(q(j, 1)) > m.angle_limits(j, 1)) continue;
        ASSERT_NEAR(bend_angle(q(j, 0), q(j, 1)), bend, 1e-12);
        check_both(q, f < 1.0,
                   "joint " + std::to_string(j + 1) + " bend at " + std::to_string(f) +
                       " x its limit, azimuth " + std::to_string(azimuth));
      }
  }
}

// Aim, swept from straight ahead to beyond the distal joint's limit in both directions of
// both axes: accepted exactly while the joint stays within its limit, refused (unchanged)
// after.
TEST(LimitChecks, AimIsAcceptedExactlyWithinTheDistalLimit) {
  const Manipulator m = Manipulator::prototype();
  const double limit = m.angle_limits(m.sections() - 1, 0);
  for (int axis = 0; axis < 2; ++axis)
    for (double sign : {1.0, -1.0})
      for (double angle = 0.5 * deg; angle < 40.0 * deg; angle += 0.5 * deg) {
        if (std::abs(angle - limit) < 1e-9) continue;
        Planner p(m);
        ASSERT_TRUE(p.advance(10.0).ok());
        const Angles before = p.angles();
        const double s = std::sin(angle), c = std::cos(angle);
        const Vec3 direction = axis == 0 ? Vec3(-sign * s, c, 0.0) : Vec3(0.0, c, sign * s);
        const StepResult r = p.aim(direction);
        if (angle < limit) {
          ASSERT_TRUE(r.ok()) << angle / deg << " deg: " << describe(r);
          expect_valid(p, "after aim");
          EXPECT_NEAR(std::abs(p.angles()(m.sections() - 1, axis)), angle, 1e-9);
        } else {
          ASSERT_EQ(r.status, Status::angle_limit) << angle / deg << " deg";
          EXPECT_EQ(r.joint, m.sections());
          EXPECT_EQ(p.angles(), before);
        }
      }
}

// The tip moves forward only: any move at 90 deg or more from the distal direction, in any
// plane, is refused as backward and changes nothing.
TEST(LimitChecks, EveryMoveAtNinetyDegreesOrMoreIsBackward) {
  Planner p(Manipulator::prototype());
  ASSERT_TRUE(p.advance(10.0).ok());
  const Vec3 tip = p.tip();
  for (double azimuth = 0.0; azimuth < 360.0; azimuth += 45.0)
    for (double angle = 90.0; angle <= 180.0; angle += 5.0) {
      const double a = angle * deg, phi = azimuth * deg;
      const Vec3 move(std::sin(a) * std::cos(phi), std::cos(a), std::sin(a) * std::sin(phi));
      const StepResult r = p.move_tip_to(tip + 0.5 * move);
      EXPECT_EQ(r.status, Status::backward) << angle << " deg at azimuth " << azimuth << ": " << describe(r);
      EXPECT_EQ(p.tip(), tip);
    }
}
