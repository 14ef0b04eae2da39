// The one trapezoid (serpentine/trapezoid.hpp): the planner's duration, the simulator's general
// profile and the evaluation at a time describe the same motion.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "serpentine/motion.hpp"
#include "serpentine/trapezoid.hpp"

using serpentine::profile_duration;
using serpentine::trapezoid_travel;
using serpentine::TrapezoidProfile;

namespace {
struct Move {
  std::int64_t distance, velocity, acceleration;
};

// Trapezoids and triangles of the sizes plans hold: 1 count .. 10^6 counts, both directions.
std::vector<Move> random_moves() {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> log_d(0, 6), log_v(1, 5), log_a(2, 6);
  std::vector<Move> moves;
  for (int k = 0; k < 2000; ++k) {
    const auto d = static_cast<std::int64_t>(std::pow(10.0, log_d(rng)));
    moves.push_back({k % 2 ? -d : d, static_cast<std::int64_t>(std::pow(10.0, log_v(rng))),
                     static_cast<std::int64_t>(std::pow(10.0, log_a(rng)))});
  }
  return moves;
}
}  // namespace

TEST(Trapezoid, TheSimulatorsProfileEndsWhenThePlannerSaysFromRest) {
  for (const Move& m : random_moves()) {
    TrapezoidProfile profile;
    const double a = static_cast<double>(m.acceleration);
    profile.plan_move(0, 0, 0, static_cast<double>(m.distance), static_cast<double>(m.velocity), a, a);
    const double planned = profile_duration(m.distance, m.velocity, m.acceleration);
    ASSERT_NEAR(profile.duration(), planned, 1e-12 * planned) << m.distance << " " << m.velocity;
    ASSERT_EQ(profile.end_ns(), static_cast<std::int64_t>(std::ceil(profile.duration() * 1e9)));
  }
}

TEST(Trapezoid, TravelRunsFromRestToTheTargetWithinTheLimits) {
  for (const Move& m : random_moves()) {
    const double total = profile_duration(m.distance, m.velocity, m.acceleration);
    const double d = static_cast<double>(m.distance);
    EXPECT_EQ(trapezoid_travel(m.distance, m.velocity, m.acceleration, 0.0), 0.0);
    EXPECT_EQ(trapezoid_travel(m.distance, m.velocity, m.acceleration, -1.0), 0.0);
    EXPECT_EQ(trapezoid_travel(m.distance, m.velocity, m.acceleration, total), d);
    EXPECT_EQ(trapezoid_travel(m.distance, m.velocity, m.acceleration, 2 * total + 1), d);
    const int n = 64;
    const double dt = total / n;
    double previous = 0;
    for (int k = 1; k <= n; ++k) {
      const double t = k * dt;
      const double x = trapezoid_travel(m.distance, m.velocity, m.acceleration, t);
      // never past the target, never backwards, never faster than the profile velocity
      ASSERT_LE(std::abs(x), std::abs(d) * (1 + 1e-12));
      ASSERT_GE(std::abs(x), std::abs(previous) - 1e-9 * std::abs(d));
      ASSERT_LE(std::abs(x - previous), m.velocity * dt * (1 + 1e-9) + 1e-9 * std::abs(d));
      // a symmetric shape: what is covered by t is what is left at total - t
      const double mirror = trapezoid_travel(m.distance, m.velocity, m.acceleration, total - t);
      ASSERT_NEAR(x + mirror, d, 1e-6 * std::abs(d) + 1e-9) << t;
      previous = x;
    }
  }
}

TEST(Trapezoid, TravelOfTheClassicShapes) {
  // 100000 counts at 50000 counts/s, 100000 counts/s^2: 0.5 s up, 1.5 s cruise, 0.5 s down.
  EXPECT_DOUBLE_EQ(trapezoid_travel(100'000, 50'000, 100'000, 0.25), 3125);
  EXPECT_DOUBLE_EQ(trapezoid_travel(100'000, 50'000, 100'000, 0.5), 12'500);
  EXPECT_NEAR(trapezoid_travel(100'000, 50'000, 100'000, 1.25), 50'000, 1e-6);
  EXPECT_NEAR(trapezoid_travel(100'000, 50'000, 100'000, 2.25), 100'000 - 3125, 1e-6);
  // a triangle: 20000 counts never reach 50000 counts/s; its middle is at half the distance
  EXPECT_NEAR(trapezoid_travel(-20'000, 50'000, 100'000, std::sqrt(0.2)), -10'000, 1e-6);
  // no move, or one that could never end
  EXPECT_EQ(trapezoid_travel(0, 50'000, 100'000, 1.0), 0.0);
  EXPECT_EQ(trapezoid_travel(1000, 0, 100'000, 1.0), 0.0);
}
