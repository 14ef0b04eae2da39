#pragma once
// The phase plane of a path in axis space (docs/design.md §15): what path speeds and path
// accelerations every axis' velocity and acceleration limits allow at one point of the path.
//
// Along a path q(s), an axis moves with velocity q'(s) s-dot and acceleration
// q'(s) s-ddot + q''(s) s-dot^2. With x = s-dot^2 and u = s-ddot (dx/ds = 2u), the limits
// |q_i' s-dot| <= V_i and |q_i' u + q_i'' x| <= A_i are, at a fixed point of the path,
//   x <= (V_i / q_i')^2                                  (velocity)
//   -w_i - r_i x <= u <= w_i - r_i x,  w_i = A_i/|q_i'|, r_i = q_i''/q_i'   (q_i' != 0)
//   |q_i''| x <= A_i                                     (q_i' = 0)
// so the path accelerations allowed at x form an interval [u_lo(x), u_hi(x)], empty above the
// maximum velocity curve x_max (where some axis' lower bound passes another's upper bound).
// Over a step of the grid of length D, the path acceleration is held: x' = x + 2 D u.
// The reachability passes (setpoint_stream.hpp) need two things from one grid point:
//   * forward: the interval [u_lo(x), u_hi(x)] at the current x;
//   * backward: the largest x from which some allowed u lands in [0, b] at the next point,
//     given the largest stoppable x there, b. Each condition is linear in x and holds at
//     x = 0, so that set is an interval [0, X]: X is the least of the upper bounds
//       x (1 - 2 D r_i) <= b + 2 D w_i     (the hardest braking still lands at or below b)
//       x (2 D r_i - 1) <= 2 D w_i         (the softest braking does not overshoot 0)
//     and x_max.
//
// Everything here works on caller-owned vectors, is noexcept and does not allocate.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

namespace serpentine {
namespace phase_plane {

/// What limits the path acceleration at one point: r_i and w_i of every axis (see above), the
/// upper bound that the axes with q_i' = 0 put on x, and the maximum velocity curve.
struct PointLimits {
  Eigen::VectorXd r;   ///< q_i'' / q_i' (0 where q_i' = 0)
  Eigen::VectorXd w;   ///< A_i / |q_i'| (infinity where q_i' = 0: no bound on u)
  double x_max = 0.0;  ///< largest s-dot^2 any allowed u exists for, within the velocities
  PointLimits() = default;
  /// Three rows per axis: the acceleration at the start, the middle and the end of the interval.
  explicit PointLimits(Eigen::Index axes)
      : r(Eigen::VectorXd::Zero(3 * axes)), w(Eigen::VectorXd::Zero(3 * axes)) {}
};

/// The allowed path accelerations at x: [lo, hi] (infinite ends where no axis moves).
struct AccelerationRange {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
};

inline AccelerationRange acceleration_range(const PointLimits& p, double x) noexcept {
  AccelerationRange range;
  for (Eigen::Index i = 0; i < p.r.size(); ++i) {
    if (!std::isfinite(p.w[i])) continue;
    range.lo = std::max(range.lo, -p.w[i] - p.r[i] * x);
    range.hi = std::min(range.hi, p.w[i] - p.r[i] * x);
  }
  return range;
}

/// The limits over one grid interval of length `step` that starts at this point: the path's
/// first and second derivative at its start (`slope`, `curvature`), its middle (`mid_*`) and its
/// end (`end_slope`, `end_curvature`, the interval's own side where the second derivative jumps),
/// and the largest |q_i'| over it (`peak_slope`), for velocity limits `velocity` and
/// acceleration limits `acceleration`. With x' = x + 2 step u, an axis' acceleration at the end,
/// q_i'(end) u + q_i''(end) x', is (q_i'(end) + 2 step q_i''(end)) u + q_i''(end) x: one more row
/// of the same form (and so for the middle), so the acceleration limits hold at the start, the
/// middle and the end of the interval (between them `margin` covers the rest); the velocity
/// limit holds over all of it (x is linear along the interval, and `x_max` bounds it with the
/// peak slope; the caller bounds the end with the same peak). The maximum velocity curve is
/// found by bisection on x (the feasible x form an interval from 0: 64 halvings, O(axes) each),
/// so the cost is linear in the number of axes (an arm of 1000 sections has 3001).
template <class S, class C, class M, class N, class E, class F, class P, class V, class A>
void point_limits(const S& slope, const C& curvature, const M& mid_slope, const N& mid_curvature,
                  const E& end_slope, const F& end_curvature, const P& peak_slope, double step,
                  const V& velocity, const A& acceleration, PointLimits& out) noexcept {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const Eigen::Index axes = slope.size();
  double x_max = inf;
  const auto row = [&](Eigen::Index k, double a, double c, double limit) {
    if (a == 0.0) {
      out.r[k] = 0.0, out.w[k] = inf;
      if (c != 0.0) x_max = std::min(x_max, limit / std::abs(c));
      return;
    }
    out.r[k] = c / a;
    out.w[k] = limit / std::abs(a);
  };
  for (Eigen::Index i = 0; i < axes; ++i) {
    row(i, slope[i], curvature[i], acceleration[i]);
    row(axes + i, mid_slope[i] + step * mid_curvature[i], mid_curvature[i], acceleration[i]);
    row(2 * axes + i, end_slope[i] + 2.0 * step * end_curvature[i], end_curvature[i], acceleration[i]);
    if (peak_slope[i] > 0.0) {
      const double v = velocity[i] / peak_slope[i];
      x_max = std::min(x_max, v * v);
    }
  }
  const auto feasible = [&](double x) {
    const AccelerationRange range = acceleration_range(out, x);
    return range.lo <= range.hi;
  };
  const auto bisect = [&](double hi) {
    double lo = 0.0;
    for (int it = 0; it < 64; ++it) {
      const double mid = 0.5 * (lo + hi);
      (feasible(mid) ? lo : hi) = mid;
    }
    return lo;
  };
  if (std::isfinite(x_max)) {
    if (!feasible(x_max)) x_max = bisect(x_max);
  } else {
    // No velocity bound (no axis moves over the interval): the acceleration rows alone bound x.
    double hi = 1.0;
    while (feasible(hi) && hi < 1e300) hi *= 2.0;
    if (hi < 1e300) x_max = bisect(hi);
  }
  out.x_max = x_max;
}

/// The velocity bound on x at the end of an interval over which the largest |q_i'| is
/// `peak_slope`: the least (V_i / peak_i)^2 (infinity when nothing moves).
template <class P, class V>
double end_velocity_bound(const P& peak_slope, const V& velocity) noexcept {
  double x = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < peak_slope.size(); ++i)
    if (peak_slope[i] > 0.0) {
      const double v = velocity[i] / peak_slope[i];
      x = std::min(x, v * v);
    }
  return x;
}

/// The largest x at this point from which the path can reach the next grid point, `step` further
/// on, with x there in [0, next_bound] (see the top of this file).
inline double stoppable_x(const PointLimits& p, double step, double next_bound) noexcept {
  double x = p.x_max;
  const double two_d = 2.0 * step;
  for (Eigen::Index i = 0; i < p.r.size(); ++i) {
    if (!std::isfinite(p.w[i])) continue;
    const double c = 1.0 - two_d * p.r[i];
    if (c > 0.0)
      x = std::min(x, (next_bound + two_d * p.w[i]) / c);
    else if (c < 0.0)
      x = std::min(x, two_d * p.w[i] / -c);
  }
  return std::max(x, 0.0);
}

}  // namespace phase_plane
}  // namespace serpentine
