#pragma once
// The geometric path of continuous motion (docs/design.md §15): a curve in axis space (the 3N+1
// axes, in counts) through a sequence of set-points, C1 (its tangent is continuous, so a
// trajectory along it is continuous in velocity), made of one cubic Hermite segment between
// consecutive set-points.
//
// Parameter. Segment j runs from set-point w_j to w_{j+1} over a parameter length
//     h_j = max_i |w_{j+1,i} - w_{j,i}| / V_i          (seconds),
// the time the busiest axis needs at its top speed, so that the path speed s-dot of a
// trajectory is about 1 when the busiest axis runs at its limit: the phase-plane numbers stay
// near 1 for any scale of motion (one count or 10^9 counts).
//
// Tangents. At an interior set-point the tangent is the three-point (Bessel) estimate
//     m = (h_j d_{j-1} + h_{j-1} d_j) / (h_{j-1} + h_j),    d_j = (w_{j+1} - w_j) / h_j,
// limited axis by axis as Fritsch and Carlson do for monotone data: 0 where an axis turns back
// (d_{j-1,i} d_{j,i} <= 0) and at most 3 min(|d_{j-1,i}|, |d_{j,i}|) otherwise. With that,
// every axis moves monotonically within each segment: no axis ever leaves the range of the two
// set-points it runs between (no overshoot beyond a set-point, so no software limit is crossed
// and the arm stays between the two arrangements it interpolates). At the first and the last
// set-point of a run the tangent is the chord's d (one-sided). The tangent at w_j depends on
// w_{j-1}, w_j, w_{j+1} only: a segment is final as soon as the set-point after its end is known,
// which is what lets a stream extend the path without changing what it already drives along.
//
// Everything here is noexcept and allocation-free on caller-owned vectors.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace serpentine {

/// One cubic Hermite segment of the path, in axis space (counts).
struct PathSegment {
  Eigen::VectorXd start;          ///< w_j, counts
  Eigen::VectorXd end;            ///< w_{j+1}, counts
  Eigen::VectorXd start_tangent;  ///< dq/ds at the start, counts per s of parameter
  Eigen::VectorXd end_tangent;    ///< dq/ds at the end
  double length = 0.0;            ///< h_j, s of parameter (see the top of this file)
};

namespace path {

/// h = max_i |to_i - from_i| / velocity_i: the parameter length of a segment (0: the same point).
template <class A, class B, class V>
double segment_length(const A& from, const B& to, const V& velocity) noexcept {
  double h = 0.0;
  for (Eigen::Index i = 0; i < from.size(); ++i) h = std::max(h, std::abs(to[i] - from[i]) / velocity[i]);
  return h;
}

/// The limited Bessel tangent at a set-point between chords d0 (length h0) and d1 (length h1),
/// written into `tangent` (see the top of this file).
template <class D0, class D1, class T>
void interior_tangent(const D0& d0, double h0, const D1& d1, double h1, T&& tangent) noexcept {
  for (Eigen::Index i = 0; i < tangent.size(); ++i) {
    const double a = d0[i], b = d1[i];
    if (!(a * b > 0.0)) {
      tangent[i] = 0.0;
      continue;
    }
    const double bessel = (h1 * a + h0 * b) / (h0 + h1);
    const double cap = 3.0 * std::min(std::abs(a), std::abs(b));
    tangent[i] = std::copysign(std::min(std::abs(bessel), cap), a);
  }
}

/// Position (counts), first and second derivative with respect to s of `seg` at local
/// parameter u in [0, 1] (s = s_j + u h_j). Written with the chord w_{j+1} - w_j so that large
/// absolute counts do not cancel. Any output may be null.
inline void evaluate(const PathSegment& seg, double u, Eigen::VectorXd* position, Eigen::VectorXd* first,
                     Eigen::VectorXd* second) noexcept {
  const double h = seg.length;
  const double u2 = u * u, u3 = u2 * u;
  // Hermite basis: position = start + h01 chord + h (h10 m0 + h11 m1).
  const double h01 = -2.0 * u3 + 3.0 * u2, h10 = u3 - 2.0 * u2 + u, h11 = u3 - u2;
  const double d01 = 6.0 * (u - u2), d10 = 3.0 * u2 - 4.0 * u + 1.0, d11 = 3.0 * u2 - 2.0 * u;
  const double s01 = 6.0 - 12.0 * u, s10 = 6.0 * u - 4.0, s11 = 6.0 * u - 2.0;
  for (Eigen::Index i = 0; i < seg.start.size(); ++i) {
    const double chord = seg.end[i] - seg.start[i];
    const double m0 = seg.start_tangent[i], m1 = seg.end_tangent[i];
    if (position)
      (*position)[i] = u >= 1.0 ? seg.end[i] : seg.start[i] + h01 * chord + h * (h10 * m0 + h11 * m1);
    if (h > 0.0) {
      if (first) (*first)[i] = d01 * chord / h + d10 * m0 + d11 * m1;
      if (second) (*second)[i] = (s01 * chord / h + s10 * m0 + s11 * m1) / h;
    } else {
      if (first) (*first)[i] = 0.0;
      if (second) (*second)[i] = 0.0;
    }
  }
}

/// The largest |dq_i/ds| of every axis over u in [from, to] of `seg`: dq_i/ds is a quadratic in
/// u, so it is the larger of the ends and, when inside, the vertex.
inline void peak_slope(const PathSegment& seg, double from, double to, Eigen::VectorXd& peak) noexcept {
  const double h = seg.length;
  for (Eigen::Index i = 0; i < seg.start.size(); ++i) {
    const double c = h > 0.0 ? (seg.end[i] - seg.start[i]) / h : 0.0;
    const double m0 = seg.start_tangent[i], m1 = seg.end_tangent[i];
    const double a = -6.0 * c + 3.0 * m0 + 3.0 * m1, b = 6.0 * c - 4.0 * m0 - 2.0 * m1;
    const auto at = [&](double u) { return std::abs((a * u + b) * u + m0); };
    double best = std::max(at(from), at(to));
    if (a != 0.0) {
      const double vertex = -b / (2.0 * a);
      if (vertex > from && vertex < to) best = std::max(best, at(vertex));
    }
    peak[i] = best;
  }
}

}  // namespace path
}  // namespace serpentine
