#pragma once
// From arrangements to motors (docs/design.md §7). An arrangement (angles, base) becomes 3N+1
// absolute targets in counts; every step then gets one CiA 402 profile-position trapezoid per
// axis (0x607A target, 0x6081 profile velocity, 0x6083 = 0x6084 acceleration), all ending at
// the same instant within each drive's limits. Also the software position limits 0x607D that
// the joint limits imply.
//
// Synchronisation. A drive in profile position mode, started from rest, runs a symmetric
// trapezoid of `d` counts with velocity `v` and acceleration `a`: it lasts d/v + v/a, or
// 2 sqrt(d/a) when it never reaches v (triangle). Give every axis the same accelerating
// fraction f of the step time T, so that all profiles have the same shape (v_i and a_i
// proportional to d_i, the axis's share of the move):
//     v_i = d_i / ((1 - f) T)          a_i = d_i / (f (1 - f) T^2).
// v_i <= V_i and a_i <= A_i need T >= P / (1 - f) and T^2 >= Q / (f (1 - f)) with
// P = max d_i / V_i and Q = max d_i / A_i; the shortest T is
//     T = P + Q / P, f = Q / (P^2 + Q)     when Q < P^2 (trapezoids),
//     T = 2 sqrt(Q),  f = 1/2              otherwise (triangles),
// which is exactly the time-optimal profile of the slowest axis when all axes have the same
// V/A ratio (every other axis is that profile scaled by d_i / d_slowest), and the optimum for
// similar profiles otherwise. T is rounded up to the microsecond so that a plan file stores it
// exactly.
//
// Integer units. Drives take whole counts/s and counts/s^2, so every axis then gets the
// integer pair (v, a) <= (V, A) that ends closest to T without ending more than the end
// tolerance (one control period) after it: searched around the ideal pair, so that the shapes
// stay similar, and, when that is not within a microsecond, over every velocity (an exhaustive
// search, `find_profile_ending_within`). A triangle is given its peak velocity (rounded up).
// Measured (V = 40000 counts/s, A = 200000 counts/s^2, tolerance 1 ms): over random
// follow-the-leader steps of the prototype (test_motion.cpp, steps of ~0.1 .. 3 s) every axis
// moving at least 100 counts/s on average ends within 1 us of T, the slower ones (a few counts
// in the step) within 0.8 ms; over random moves of 1 .. 10^6 counts in steps of 10 ms .. 30 s,
// every axis at >= 1000 counts/s ends within 1 us and every axis at >= 100 counts/s within
// the tolerance. Below that (a few counts to a few tens of counts in a long step) the units may
// allow nothing within the tolerance: the axis then ends early, as close as they allow (never
// more than the tolerance late).
//
// Cost: a few microseconds per step; the exhaustive search, when it runs, is bounded by V
// iterations per axis.
//
// Everything here works on caller-owned storage; the per-step functions are noexcept and do
// not allocate.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "serpentine/cables.hpp"
#include "serpentine/drive_scaling.hpp"
#include "serpentine/manipulator.hpp"
#include "serpentine/trapezoid.hpp"

namespace serpentine {

/// One integer per axis (3N cables section-major, then the feed): counts, counts/s, counts/s^2.
using Counts = Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1>;
using CountsRef = Eigen::Ref<const Counts>;

/// One integer per axis and step (rows: steps, columns: axes), counts, counts/s or counts/s^2.
using CountMatrix = Eigen::Matrix<std::int64_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The largest end tolerance (s) a plan may give: one control period is ~1 ms; more than this
/// would blunt the executor's step-overrun detection (its step budget adds the tolerance).
inline constexpr double max_end_tolerance_s = 0.1;

/// The limits of every drive, in the drive's units; built once with `drive_limits`.
struct DriveLimits {
  Counts max_velocity;          ///< counts/s: no profile velocity above it (0x607F)
  Counts max_acceleration;      ///< counts/s^2: no profile acceleration / deceleration above it
  Counts min_position;          ///< 0x607D:1, counts
  Counts max_position;          ///< 0x607D:2, counts
  double end_tolerance = 1e-3;  ///< s: every axis ends within this of the step (one control period)
};

/// Shortest and longest length of a cable across one joint within that joint's limit box, mm.
struct GapRange {
  double shortest = 0.0;
  double longest = 0.0;
};

namespace detail {

// Across one joint, |R p_d - p_p|^2 = |p_d|^2 + |p_p|^2 - 2 p_p . R p_d, so the gap is longest
// where f = p_p . Rz(alpha) Rx(theta) p_d is least. For a fixed theta, f is a sinusoid in alpha,
// f = p cos(alpha) + q sin(alpha) + c, whose extremes on [-A, A] are known in closed form; what
// is left is a 1-D search over theta.
struct AlphaSinusoid {
  double p, q, c;
};

inline AlphaSinusoid gap_sinusoid(const Vec3& proximal, const Vec3& distal, double theta) noexcept {
  const double ct = std::cos(theta), st = std::sin(theta);
  const double ux = distal.x(), uy = ct * distal.y() - st * distal.z(),
               uz = st * distal.y() + ct * distal.z();
  return {proximal.x() * ux + proximal.y() * uy, proximal.y() * ux - proximal.x() * uy, proximal.z() * uz};
}

struct BoxOptimum {
  double value;  // of sign * f
  double alpha;
  double theta;
};

// The greatest sign * f over alpha in [-limit, limit]: the ends, and the sinusoid's peak if inside.
inline BoxOptimum best_alpha(const AlphaSinusoid& s, double limit, double sign, double theta) noexcept {
  const auto value = [&](double a) { return sign * (s.p * std::cos(a) + s.q * std::sin(a) + s.c); };
  BoxOptimum best{value(-limit), -limit, theta};
  const double at_upper = value(limit);
  if (at_upper > best.value) best = {at_upper, limit, theta};
  const double peak = std::atan2(sign * s.q, sign * s.p);
  if (std::abs(peak) <= limit) {
    const double at_peak = value(peak);
    if (at_peak > best.value) best = {at_peak, peak, theta};
  }
  return best;
}

// The greatest sign * f over the box: a grid over theta, then a golden-section refinement around
// every local maximum of the grid (the function of theta is continuous, and smooth between the
// few points where the best alpha jumps from an end to the peak).
inline BoxOptimum best_in_box(const Vec3& proximal, const Vec3& distal, double alpha_limit,
                              double theta_limit, double sign) noexcept {
  constexpr int intervals = 128;
  const auto at = [&](double theta) {
    return best_alpha(gap_sinusoid(proximal, distal, theta), alpha_limit, sign, theta);
  };
  const auto theta_of = [&](int i) { return -theta_limit + 2.0 * theta_limit * i / intervals; };
  double grid[intervals + 1];
  BoxOptimum best = at(theta_of(0));
  for (int i = 0; i <= intervals; ++i) {
    const BoxOptimum o = at(theta_of(i));
    grid[i] = o.value;
    if (o.value > best.value) best = o;
  }
  constexpr double golden = 0.61803398874989484820;
  for (int i = 0; i <= intervals; ++i) {
    const bool left_ok = i == 0 || grid[i] >= grid[i - 1];
    const bool right_ok = i == intervals || grid[i] >= grid[i + 1];
    if (!(left_ok && right_ok)) continue;
    double lo = theta_of(std::max(i - 1, 0)), hi = theta_of(std::min(i + 1, intervals));
    double x1 = hi - golden * (hi - lo), x2 = lo + golden * (hi - lo);
    BoxOptimum f1 = at(x1), f2 = at(x2);
    for (int it = 0; it < 200 && hi - lo > 1e-14; ++it) {
      if (f1.value >= f2.value) {
        hi = x2, x2 = x1, f2 = f1;
        x1 = hi - golden * (hi - lo), f1 = at(x1);
      } else {
        lo = x1, x1 = x2, f1 = f2;
        x2 = lo + golden * (hi - lo), f2 = at(x2);
      }
    }
    if (f1.value > best.value) best = f1;
    if (f2.value > best.value) best = f2;
  }
  return best;
}

}  // namespace detail

/// An integer profile (1 <= v <= max_velocity, 1 <= a <= max_acceleration) for `distance`
/// counts that ends within [earliest, latest] s, or false when there is none. Exhaustive: every
/// velocity is tried (for each, the accelerations that can end in the window are known in closed
/// form), so a `false` proves that the integer units allow no such profile.
inline bool find_profile_ending_within(std::int64_t distance, double earliest, double latest,
                                       std::int64_t max_velocity, std::int64_t max_acceleration,
                                       std::int64_t& velocity, std::int64_t& acceleration) noexcept {
  const double d = static_cast<double>(distance < 0 ? -distance : distance);
  if (!(d > 0) || !(latest > 0) || !(latest >= earliest) || max_velocity < 1 || max_acceleration < 1)
    return false;
  const double A = static_cast<double>(max_acceleration);
  const auto ends_inside = [&](std::int64_t v, double a_real) {
    if (!(a_real >= 1.0)) a_real = 1.0;
    if (!(a_real <= A)) return false;
    const std::int64_t a = static_cast<std::int64_t>(a_real);
    const double t = profile_duration(distance, v, a);
    if (t >= earliest && t <= latest) {
      velocity = v, acceleration = a;
      return true;
    }
    return false;
  };
  // Triangles: 2 sqrt(d/a) in the window, with a velocity high enough never to be reached.
  const double a_triangle = std::ceil(4.0 * d / (latest * latest));
  if (a_triangle <= A && ends_inside(max_velocity, a_triangle)) return true;
  // Trapezoids: d/v + v/a in the window <=> v / (latest - d/v) <= a <= v / (earliest - d/v).
  const double v_lo = std::max(1.0, std::floor(d / latest));
  const double v_hi =
      std::min(static_cast<double>(max_velocity), std::ceil(2.0 * d / std::max(earliest, 1e-300)));
  for (double vd = v_lo; vd <= v_hi; vd += 1.0) {
    const std::int64_t v = static_cast<std::int64_t>(vd);
    const double slack_hi = latest - d / vd;
    if (!(slack_hi > 0)) continue;
    const double a_lo = std::max(std::ceil(vd / slack_hi), std::ceil(vd * vd / d));
    const double slack_lo = earliest - d / vd;
    const double a_hi = slack_lo > 0 ? std::floor(vd / slack_lo) : A;
    if (a_lo > std::min(a_hi, A) + 1.0) continue;
    // Closed-form bounds, then the exact duration decides (guards against rounding).
    for (double a = a_lo - 1.0; a <= a_lo + 1.0; a += 1.0)
      if (ends_inside(v, a)) return true;
    if (ends_inside(v, std::min(a_hi, A))) return true;
  }
  return false;
}

/// An integer profile and when it ends.
struct ProfileChoice {
  std::int64_t velocity = 0;                               ///< counts/s
  std::int64_t acceleration = 0;                           ///< counts/s^2
  double end = 0.0;                                        ///< s after the start
  double error = std::numeric_limits<double>::infinity();  ///< |end - target|, s
};

/// The integer profile for `distance` counts that ends closest to `target` s without ending
/// after `target + tolerance`: searched outward from the ideal (v, a) so the shape stays close
/// to it, and, when nothing there ends within `tolerance`, over every velocity. Always returns a
/// profile that is no faster than the limits allow; `error` is |end - target|.
inline ProfileChoice closest_profile(std::int64_t distance, double target, double tolerance,
                                     double ideal_velocity, std::int64_t max_velocity,
                                     std::int64_t max_acceleration) noexcept {
  ProfileChoice best;
  const double d = static_cast<double>(distance < 0 ? -distance : distance);
  const double latest = target + tolerance;
  const double A = static_cast<double>(max_acceleration);
  const auto consider = [&](std::int64_t v, double a_real) {
    if (v < 1 || v > max_velocity) return;
    if (!(a_real >= 1.0)) a_real = 1.0;
    if (!(a_real <= A)) a_real = A;
    const std::int64_t a = static_cast<std::int64_t>(a_real);
    // A triangle never reaches v: give it its peak velocity, rounded up (same duration), so
    // that the velocity says what the axis does.
    const double peak = std::ceil(std::sqrt(d * a_real));
    if (d * a_real < static_cast<double>(v) * static_cast<double>(v) && peak >= 1.0 &&
        peak < static_cast<double>(v))
      v = static_cast<std::int64_t>(peak);
    const double t = profile_duration(distance, v, a);
    if (!(t <= latest)) return;
    const double error = std::abs(t - target);
    if (error < best.error) best = {v, a, t, error};
  };
  const auto consider_velocity = [&](std::int64_t v) {
    const double slack = target - d / static_cast<double>(v);
    if (slack > 0) {
      const double a = static_cast<double>(v) / slack;
      consider(v, std::floor(a));
      consider(v, std::ceil(a));
    } else {
      consider(v, A);
    }
  };
  // The fastest profile always qualifies: no axis is slower than the step allows.
  consider(max_velocity, A);
  const double a_triangle = 4.0 * d / (target * target);
  consider(max_velocity, std::floor(a_triangle));
  consider(max_velocity, std::ceil(a_triangle));
  const double v0_real = std::clamp(std::round(ideal_velocity), 1.0, static_cast<double>(max_velocity));
  const std::int64_t v0 = static_cast<std::int64_t>(v0_real);
  constexpr int window = 64;
  constexpr double good_enough = 1e-7;  // s: far below any control period
  for (int k = 0; k <= window && !(best.error <= good_enough); ++k) {
    consider_velocity(v0 - k);
    if (k > 0) consider_velocity(v0 + k);
  }
  // Not close enough around the ideal (short moves, where each integer step of v or a is a big
  // step in time): search every velocity, first for a microsecond, then for the tolerance.
  for (const double window_s : {1e-6, tolerance}) {
    if (best.error <= window_s) break;
    std::int64_t v = 0, a = 0;
    if (find_profile_ending_within(distance, target - window_s, target + std::min(window_s, tolerance),
                                   max_velocity, max_acceleration, v, a))
      consider(v, static_cast<double>(a));
  }
  return best;
}

/// The shortest and longest gap of cable angle `phi` across a joint with limits |alpha| <=
/// alpha_limit and |theta| <= theta_limit (rad), mm. Extremes may lie inside the box as well as
/// on its boundary: alpha is optimised in closed form, theta by a grid and golden-section
/// refinement; both are values of `gap_length` at points inside the box.
inline GapRange gap_length_range(const Manipulator& m, double alpha_limit, double theta_limit,
                                 double phi) noexcept {
  const Vec3 distal(m.cable_radius * std::cos(phi), m.disc_offset, m.cable_radius * std::sin(phi));
  const Vec3 proximal(distal.x(), -m.disc_offset, distal.z());
  const detail::BoxOptimum longest = detail::best_in_box(proximal, distal, alpha_limit, theta_limit, -1.0);
  const detail::BoxOptimum shortest = detail::best_in_box(proximal, distal, alpha_limit, theta_limit, +1.0);
  return {gap_length(m, shortest.alpha, shortest.theta, phi),
          gap_length(m, longest.alpha, longest.theta, phi)};
}

namespace detail {

// Least and greatest displacement of one cable axis over the joint-limit box (widened by the
// 1e-12 rad slack of `check_limits`), mm.
inline void cable_displacement_range(const Manipulator& m, int axis, double& lowest,
                                     double& highest) noexcept {
  constexpr double slack = 1e-12;
  const int k = axis / cables_per_section + 1, i = axis % cables_per_section;
  const double phi = m.cable_angle(k, i), straight = 2.0 * m.disc_offset;
  lowest = 0.0, highest = 0.0;
  GapRange range;
  for (int j = 0; j < k; ++j) {
    // Joints with the same limits have the same extremes for the same cable: search once per run.
    const bool same_as_before = j > 0 && m.angle_limits(j, 0) == m.angle_limits(j - 1, 0) &&
                                m.angle_limits(j, 1) == m.angle_limits(j - 1, 1);
    if (!same_as_before)
      range = gap_length_range(m, m.angle_limits(j, 0) + slack, m.angle_limits(j, 1) + slack, phi);
    lowest += range.shortest - straight;
    highest += range.longest - straight;
  }
}

}  // namespace detail

/// Least and greatest position of every axis, mm, over all configurations within the joint
/// limits: for a cable of section k the sum over joints 1..k of each joint's gap extremes
/// minus 2h (the joints are independent within the box of limits, so the bound is attained;
/// with a total bend limit it is safe but no longer tight); for the feed 0 .. rail_stroke.
/// The box is widened by the 1e-12 rad slack of `check_limits`. Cost: one 2-D search per cable
/// and run of joints with equal limits (3N searches for a uniform arm).
inline void axis_position_range(const Manipulator& m, Eigen::Ref<Eigen::VectorXd> lowest,
                                Eigen::Ref<Eigen::VectorXd> highest) noexcept {
  for (int axis = 0; axis < m.feed_axis(); ++axis)
    detail::cable_displacement_range(m, axis, lowest[axis], highest[axis]);
  lowest[m.feed_axis()] = 0.0;
  highest[m.feed_axis()] = m.rail_stroke;
}

/// Software position limits 0x607D of every axis, counts: `axis_position_range` through the
/// drive scaling (a negative direction swaps the ends), widened by 1e-9 mm per joint crossed
/// and rounded outward, so that every target of a configuration within the limits lies inside.
inline void software_position_limits(const Manipulator& m, Eigen::Ref<Counts> min_counts,
                                     Eigen::Ref<Counts> max_counts) noexcept {
  for (int axis = 0; axis < m.axes(); ++axis) {
    double lo = 0.0, hi = m.rail_stroke;
    if (axis != m.feed_axis()) {
      detail::cable_displacement_range(m, axis, lo, hi);
      const double margin = 1e-9 * (axis / cables_per_section + 1);
      lo -= margin, hi += margin;
    }
    const double a = lo * counts_per_mm(m, axis), b = hi * counts_per_mm(m, axis);
    // Beyond INTEGER32 (or NaN, inf * 0) the value is kept one count outside it, which
    // validation_error(m, limits) refuses; a cast of any larger double would be undefined.
    constexpr double below = static_cast<double>(drive_position_min) - 1.0;
    constexpr double above = static_cast<double>(drive_position_max) + 1.0;
    const double lowest = std::floor(std::min(a, b)), highest = std::ceil(std::max(a, b));
    min_counts[axis] = static_cast<std::int64_t>(lowest >= below && lowest <= above ? lowest : below);
    max_counts[axis] = static_cast<std::int64_t>(highest >= below && highest <= above ? highest : above);
  }
}

/// Empty when `limits` fit `m` and CANopen (sizes, 1 <= velocity, acceleration <= 2^32 - 1,
/// positions within INTEGER32, min <= max, a positive finite end tolerance), else what is wrong.
inline std::string validation_error(const Manipulator& m, const DriveLimits& limits) {
  const Eigen::Index axes = m.axes();
  std::ostringstream out;
  const auto size_ok = [&](const char* name, const Counts& c) {
    if (c.size() != axes) out << name << ": expected " << axes << " values, got " << c.size();
    return c.size() == axes;
  };
  if (!size_ok("max_velocity", limits.max_velocity) ||
      !size_ok("max_acceleration", limits.max_acceleration) ||
      !size_ok("min_position", limits.min_position) || !size_ok("max_position", limits.max_position))
    return out.str();
  constexpr std::int64_t u32 = 4294967295LL, i32_lo = -2147483648LL, i32_hi = 2147483647LL;
  for (Eigen::Index a = 0; a < axes; ++a) {
    if (limits.max_velocity[a] < 1 || limits.max_velocity[a] > u32) {
      out << "max_velocity[" << a << "] = " << limits.max_velocity[a] << ": expected 1 .. " << u32
          << " counts/s";
      return out.str();
    }
    if (limits.max_acceleration[a] < 1 || limits.max_acceleration[a] > u32) {
      out << "max_acceleration[" << a << "] = " << limits.max_acceleration[a] << ": expected 1 .. " << u32
          << " counts/s^2";
      return out.str();
    }
    if (limits.min_position[a] < i32_lo || limits.max_position[a] > i32_hi ||
        limits.min_position[a] > limits.max_position[a]) {
      out << "position limits of axis " << a << " = [" << limits.min_position[a] << ", "
          << limits.max_position[a] << "]: expected min <= max within INTEGER32";
      return out.str();
    }
  }
  if (!(std::isfinite(limits.end_tolerance) && limits.end_tolerance > 0))
    out << "end_tolerance = " << limits.end_tolerance << ": expected a finite time > 0 s";
  return out.str();
}

/// The drive limits of `m` from its speeds in mm (cable and feed velocity mm/s, acceleration
/// mm/s^2), rounded down to whole counts so that no profile exceeds them, and its software
/// position limits. Setup-time code: throws std::invalid_argument naming the value at fault.
inline DriveLimits drive_limits(const Manipulator& m, double cable_max_velocity,
                                double cable_max_acceleration, double feed_max_velocity,
                                double feed_max_acceleration, double end_tolerance = 1e-3) {
  validate(m);
  const auto to_counts = [&](const char* name, double value, int axis, const char* unit) {
    if (!(std::isfinite(value) && value > 0)) {
      std::ostringstream out;
      out << name << " = " << value << ": expected a finite value > 0 " << unit;
      throw std::invalid_argument(out.str());
    }
    const double counts = std::floor(value * std::abs(counts_per_mm(m, axis)));
    if (!(counts >= 1.0 && counts <= 4294967295.0)) {
      std::ostringstream out;
      out << name << " = " << value << " " << unit << " is " << counts << " counts: expected 1 .. 2^32 - 1";
      throw std::invalid_argument(out.str());
    }
    return static_cast<std::int64_t>(counts);
  };
  DriveLimits limits;
  const int axes = m.axes(), feed = m.feed_axis();
  limits.max_velocity.resize(axes);
  limits.max_acceleration.resize(axes);
  for (int axis = 0; axis < axes; ++axis) {
    const bool is_feed = axis == feed;
    limits.max_velocity[axis] = is_feed ? to_counts("feed_max_velocity", feed_max_velocity, axis, "mm/s")
                                        : to_counts("cable_max_velocity", cable_max_velocity, axis, "mm/s");
    limits.max_acceleration[axis] =
        is_feed ? to_counts("feed_max_acceleration", feed_max_acceleration, axis, "mm/s^2")
                : to_counts("cable_max_acceleration", cable_max_acceleration, axis, "mm/s^2");
  }
  limits.min_position.resize(axes);
  limits.max_position.resize(axes);
  software_position_limits(m, limits.min_position, limits.max_position);
  limits.end_tolerance = end_tolerance;
  const std::string error = validation_error(m, limits);
  if (!error.empty()) throw std::invalid_argument("drive limits: " + error);
  return limits;
}

/// Scratch space of the per-step functions, sized once for a manipulator.
struct MotionWorkspace {
  CableMatrix displacements;
  MotionWorkspace() = default;
  explicit MotionWorkspace(const Manipulator& m) : displacements(CableMatrix::Zero(m.sections(), 3)) {}
};

/// Set-points of one step for every axis, caller-owned and sized once.
struct StepSetpoints {
  Counts target;        ///< 0x607A, absolute, counts
  Counts velocity;      ///< 0x6081, counts/s; 0 for an axis that does not move
  Counts acceleration;  ///< 0x6083 and 0x6084, counts/s^2; 0 for an axis that does not move
  StepSetpoints() = default;
  explicit StepSetpoints(const Manipulator& m)
      : target(Counts::Zero(m.axes())),
        velocity(Counts::Zero(m.axes())),
        acceleration(Counts::Zero(m.axes())) {}
};

enum class MotionStatus : int {
  ok = 0,
  non_finite_input,      ///< an angle or the base is NaN or infinite
  below_position_limit,  ///< a target under 0x607D:1 of its axis
  above_position_limit,  ///< a target over 0x607D:2 of its axis
};

inline const char* status_name(MotionStatus status) noexcept {
  switch (status) {
    case MotionStatus::ok:
      return "ok";
    case MotionStatus::non_finite_input:
      return "non-finite angle or base";
    case MotionStatus::below_position_limit:
      return "target below the software position limit";
    case MotionStatus::above_position_limit:
      return "target above the software position limit";
  }
  return "?";
}

/// What a step came to: the status, and for a planned step its timing.
struct MotionResult {
  MotionStatus status = MotionStatus::ok;
  int axis = -1;            ///< the axis at fault; on success the axis whose limits set the duration
  double duration = 0.0;    ///< s: the planned end of every axis (0 when nothing moves)
  double end_spread = 0.0;  ///< s: latest minus earliest end over the moving axes
  double end_error = 0.0;   ///< s: largest |end - duration| over the moving axes
  int moving_axes = 0;
  bool ok() const noexcept { return status == MotionStatus::ok; }
};

/// Absolute targets (counts) of an arrangement: cables through the coupled cable model, the
/// feed through its lead. Checks them against the software position limits.
inline MotionResult arrangement_targets(const Manipulator& m, const DriveLimits& limits, MotionWorkspace& ws,
                                        AnglesRef angles, double base, Eigen::Ref<Counts> targets) noexcept {
  MotionResult result;
  if (!angles.allFinite() || !std::isfinite(base)) {
    result.status = MotionStatus::non_finite_input;
    return result;
  }
  cable_displacements(m, angles, ws.displacements);
  // A count no drive can hold (beyond INTEGER32, where the software limits end) is refused
  // with its axis, as a target beyond those limits.
  const int unheld = axis_counts(m, ws.displacements, base, targets);
  if (unheld >= 0) {
    result.status =
        targets[unheld] > 0 ? MotionStatus::above_position_limit : MotionStatus::below_position_limit;
    result.axis = unheld;
    return result;
  }
  for (int axis = 0; axis < m.axes(); ++axis) {
    if (targets[axis] < limits.min_position[axis]) result.status = MotionStatus::below_position_limit;
    if (targets[axis] > limits.max_position[axis]) result.status = MotionStatus::above_position_limit;
    if (!result.ok()) {
      result.axis = axis;
      return result;
    }
  }
  return result;
}

/// Rounds a step time up to a whole microsecond: the value a plan file stores exactly.
inline double round_up_to_microsecond(double seconds) noexcept {
  return std::ceil(seconds * 1e6 - 1e-6) / 1e6;
}

/// Profiles of one step from `from` to `to` (absolute counts): every moving axis gets velocity
/// and acceleration proportional to its distance so that all trapezoids have the same shape and
/// end together, as fast as the slowest axis allows (see the top of this file); an axis that
/// does not move gets velocity 0 and acceleration 0.
inline MotionResult synchronize(const DriveLimits& limits, CountsRef from, CountsRef to,
                                Eigen::Ref<Counts> velocity, Eigen::Ref<Counts> acceleration) noexcept {
  MotionResult result;
  const Eigen::Index axes = to.size();
  double p = 0.0, q = 0.0;  // max d/V (s) and max d/A (s^2)
  int p_axis = -1, q_axis = -1;
  for (Eigen::Index a = 0; a < axes; ++a) {
    velocity[a] = 0;
    acceleration[a] = 0;
    const std::int64_t d = std::abs(to[a] - from[a]);
    if (d == 0) continue;
    ++result.moving_axes;
    const double by_velocity = static_cast<double>(d) / static_cast<double>(limits.max_velocity[a]);
    const double by_acceleration = static_cast<double>(d) / static_cast<double>(limits.max_acceleration[a]);
    if (by_velocity > p) p = by_velocity, p_axis = static_cast<int>(a);
    if (by_acceleration > q) q = by_acceleration, q_axis = static_cast<int>(a);
  }
  if (result.moving_axes == 0) return result;
  double fraction, optimum;
  if (q >= p * p) {
    fraction = 0.5, optimum = 2.0 * std::sqrt(q);
    result.axis = q_axis;
  } else {
    fraction = q / (p * p + q), optimum = p + q / p;
    result.axis = p_axis;
  }
  const double duration = round_up_to_microsecond(optimum);
  result.duration = duration;
  double earliest = std::numeric_limits<double>::infinity(), latest = 0.0;
  for (Eigen::Index a = 0; a < axes; ++a) {
    const std::int64_t d = std::abs(to[a] - from[a]);
    if (d == 0) continue;
    const double ideal_velocity = static_cast<double>(d) / ((1.0 - fraction) * duration);
    const ProfileChoice c = closest_profile(d, duration, limits.end_tolerance, ideal_velocity,
                                            limits.max_velocity[a], limits.max_acceleration[a]);
    velocity[a] = c.velocity;
    acceleration[a] = c.acceleration;
    earliest = std::min(earliest, c.end);
    latest = std::max(latest, c.end);
    result.end_error = std::max(result.end_error, c.error);
  }
  result.end_spread = latest - earliest;
  return result;
}

/// One step: the arrangement's targets, then the profiles from `from` (the previous step's
/// targets; pass the targets themselves for a start that does not move).
inline MotionResult plan_step(const Manipulator& m, const DriveLimits& limits, MotionWorkspace& ws,
                              CountsRef from, AnglesRef angles, double base, StepSetpoints& out) noexcept {
  const MotionResult targets = arrangement_targets(m, limits, ws, angles, base, out.target);
  if (!targets.ok()) return targets;
  return synchronize(limits, from, out.target, out.velocity, out.acceleration);
}

}  // namespace serpentine
