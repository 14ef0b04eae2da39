#pragma once
// The path of follow-the-leader (docs/design.md §5.1): a polyline of the points the tip has passed,
// with locations on it, and the paper's joint placement: the next joint behind a joint is the
// intersection of a sphere of radius L around it with the path. The search is local (it starts
// from the joint's previous location), so its cost does not grow with the length of the path.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "serpentine/types.hpp"

namespace serpentine {

/// A point on the path: `segment` k runs from point k to point k+1, `t` in [0, 1] along it.
struct PathLocation {
  int segment = 0;
  double t = 0.0;
};

/// Is location a at or behind location b?
inline bool at_or_behind(const PathLocation& a, const PathLocation& b) noexcept {
  return a.segment < b.segment || (a.segment == b.segment && a.t <= b.t);
}

/// A polyline with a fixed capacity: it never allocates after `reserve`.
class Path {
 public:
  Path() = default;
  /// A copy keeps the reserved room (std::vector's copy would shrink it to the size, and the
  /// copy's next step would be refused for capacity).
  Path(const Path& other) { *this = other; }
  Path& operator=(const Path& other) {
    if (this != &other) {
      reserve(other.capacity());
      points_.assign(other.points_.begin(), other.points_.end());
      corner_before_.assign(other.corner_before_.begin(), other.corner_before_.end());
    }
    return *this;
  }
  Path(Path&&) noexcept = default;
  Path& operator=(Path&&) noexcept = default;

  /// Reserves room for `points` points and writes it once (no first-touch faults later).
  void reserve(std::size_t points) {
    const std::size_t size = points_.size();
    points_.reserve(points);
    points_.resize(points_.capacity(), Vec3::Zero());
    points_.resize(size);
    corner_before_.reserve(points_.capacity());
    corner_before_.resize(points_.capacity(), 0);
    corner_before_.resize(size);
  }
  std::size_t capacity() const noexcept { return points_.capacity(); }
  std::size_t size() const noexcept { return points_.size(); }
  bool full() const noexcept { return points_.size() == points_.capacity(); }

  /// Appends a point; the caller checks `full()` first (appending never allocates then).
  /// `straight_on` says the point continues the last segment's straight line (the point before
  /// it is no corner of the path), as the inner steps of a follow leg do; chord_deviation then
  /// skips that point, since on a straight piece the farthest point from a chord is an end.
  void push(const Vec3& p, bool straight_on = false) noexcept {
    const int k = static_cast<int>(points_.size());
    corner_before_.push_back(k == 0 ? -1 : straight_on && k >= 2 ? corner_before_[k - 1] : k - 1);
    points_.push_back(p);
  }
  /// Shrinks to the first n points.
  void truncate(std::size_t n) noexcept {
    points_.resize(n);
    corner_before_.resize(n);
  }
  /// The last corner of the path before point k (a point where it may change direction; the
  /// first point counts as one), -1 for k = 0.
  int corner_before(int k) const noexcept { return corner_before_[k]; }

  const Vec3& operator[](std::size_t i) const noexcept { return points_[i]; }
  const Vec3& back() const noexcept { return points_.back(); }

  Vec3 at(const PathLocation& loc) const noexcept {
    const Vec3& a = points_[loc.segment];
    if (loc.t == 0.0) return a;
    const Vec3& b = points_[loc.segment + 1];
    if (loc.t == 1.0) return b;
    return a + loc.t * (b - a);
  }

  /// The location of the last point.
  PathLocation end() const noexcept { return {static_cast<int>(points_.size()) - 2, 1.0}; }

 private:
  std::vector<Vec3> points_;
  std::vector<int> corner_before_;  // per point, see corner_before()
};

namespace detail {

/// Smaller root t of |a + t (b - a) - c| = r on the line through segment a-b; false if the
/// line misses the sphere. The discriminant is written as |d|^2 r^2 - |d x f|^2 rather than
/// (d.f)^2 - |d|^2 (|f|^2 - r^2): the latter cancels badly on long segments (the path's first
/// segment runs far back along the rail), costing 1e-11 mm per joint.
inline bool sphere_entry(const Vec3& a, const Vec3& b, const Vec3& c, double r, double& t) noexcept {
  const Vec3 d = b - a, f = a - c;
  const double qa = d.squaredNorm();
  if (qa == 0.0) return false;
  const double disc = qa * r * r - d.cross(f).squaredNorm();
  if (disc < 0.0) return false;
  t = (-d.dot(f) - std::sqrt(disc)) / qa;
  return true;
}

}  // namespace detail

/// Places a joint at distance `radius` behind the point `centre` (at `centre_at` on the path).
/// `loc` holds the joint's previous location on entry and the new one on success. From there the
/// search walks forward (the joint was outside the sphere: it moves forward, the usual case) or
/// backward (it was inside), segment by segment, to the first crossing of the sphere; it never
/// passes `centre_at`. Returns false when the path behind holds no such point.
/// `visited`, when given, counts the segments the search looked at (to prove the search local).
inline bool place_behind(const Path& path, const Vec3& centre, const PathLocation& centre_at, double radius,
                         PathLocation& loc, long* visited = nullptr) noexcept {
  constexpr double slack = 1e-12;  // rounding of a root that sits exactly on the start point
  double t = 0.0;
  if ((path.at(loc) - centre).squaredNorm() >= radius * radius) {
    for (int k = loc.segment; k <= centre_at.segment; ++k) {
      if (visited) ++*visited;
      const double lo = k == loc.segment ? loc.t : 0.0, hi = k == centre_at.segment ? centre_at.t : 1.0;
      if (detail::sphere_entry(path[k], path[k + 1], centre, radius, t) && t >= lo - slack && t <= hi) {
        loc = {k, std::max(t, lo)};
        return true;
      }
    }
    return false;
  }
  for (int k = loc.segment; k >= 0; --k) {
    if (visited) ++*visited;
    const double hi = k == loc.segment ? loc.t : 1.0;
    if (detail::sphere_entry(path[k], path[k + 1], centre, radius, t) && t >= 0.0 && t <= hi + slack) {
      loc = {k, std::min(t, hi)};
      return true;
    }
  }
  return false;
}

/// Largest distance from the chord a-b of the path points strictly between locations `from`
/// and `to` (the chord deviation of the section spanning them). The distance from a segment is
/// convex along a straight line, so only the path's corners between them can be the farthest:
/// the points a follow leg lays on a straight line (hundreds per section at fine steps) are
/// skipped, and the work is the corners', not the points'.
inline double chord_deviation(const Path& path, const PathLocation& from, const PathLocation& to) noexcept {
  const Vec3 a = path.at(from), b = path.at(to);
  const Vec3 d = b - a;
  const double dd = d.squaredNorm();
  double worst = 0.0;
  for (int k = to.segment; k > from.segment; k = path.corner_before(k)) {
    const Vec3 p = path[k] - a;
    const double s = dd > 0.0 ? std::clamp(p.dot(d) / dd, 0.0, 1.0) : 0.0;
    worst = std::max(worst, (p - s * d).norm());
  }
  return worst;
}

}  // namespace serpentine
