#pragma once
// The invariants of docs/design.md §5 as gtest expectations, and a snapshot of a planner's state
// that a refused step must leave exactly as it was; shared by the planner's gtest files.

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "serpentine/planner.hpp"

namespace serpentine::test {

inline constexpr double tol = 1e-9;

/// Distance from p to the path polyline (brute force over every segment: the test's own
/// independent check, not the planner's local search).
inline double distance_to_path(const Path& path, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const Vec3 a = path[k], d = path[k + 1] - a;
    const double s = d.squaredNorm() > 0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (a + s * d - p).norm());
  }
  return best;
}

inline void expect_invariants(const Planner& p, const Vec3* target = nullptr) {
  const Manipulator& m = p.model();
  const int n = m.sections();
  if (target) {
    EXPECT_LT((p.tip() - *target).norm(), tol);
  }
  EXPECT_LT((p.tip() - p.path().back()).norm(), tol);
  for (int j = 0; j <= n; ++j) EXPECT_LT(distance_to_path(p.path(), p.joints().row(j).transpose()), tol) << j;
  for (int j = 1; j <= n; ++j)
    EXPECT_NEAR((p.joints().row(j) - p.joints().row(j - 1)).norm(), m.lengths[j - 1], tol) << j;
  EXPECT_NEAR(p.joints()(0, 0), 0.0, tol);
  EXPECT_NEAR(p.joints()(0, 2), m.base_height, tol);
  EXPECT_NEAR(p.joints()(0, 1), p.base(), tol);
  EXPECT_TRUE(check_limits(m, p.angles()).ok());
  Points fk(n + 1, 3);
  forward_kinematics(m, p.angles(), p.base(), fk);
  EXPECT_LT((fk - p.joints()).cwiseAbs().maxCoeff(), tol);
}

struct Snapshot {
  Angles angles;
  Points joints;
  double base;
  std::size_t path_size;
  int history, rail_exit;
  explicit Snapshot(const Planner& p)
      : angles(p.angles()),
        joints(p.joints()),
        base(p.base()),
        path_size(p.path().size()),
        history(p.history_size()),
        rail_exit(p.rail_exit()) {}
  void expect_same(const Planner& p) const {
    EXPECT_EQ(angles, p.angles());
    EXPECT_EQ(joints, p.joints());
    EXPECT_EQ(base, p.base());
    EXPECT_EQ(path_size, p.path().size());
    EXPECT_EQ(history, p.history_size());
    EXPECT_EQ(rail_exit, p.rail_exit());
  }
};

}  // namespace serpentine::test
