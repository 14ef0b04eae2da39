#pragma once
// Drive scaling: cable length change / base displacement <-> motor counts, through the ball
// screw leads, the counts per revolution and each axis's direction (docs/design.md §7.1).

#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

#include "serpentine/manipulator.hpp"

namespace serpentine {

/// Counts per mm of cable for axis `axis` (0..3N-1), or of feed for the feed axis (3N).
inline double counts_per_mm(const Manipulator& m, int axis) noexcept {
  const double lead = axis == m.feed_axis() ? m.feed_lead : m.cable_lead;
  return m.axis_direction[axis] * m.counts_per_rev / lead;
}

/// The positions a drive can hold: CiA 402 targets (0x607A) and positions are INTEGER32 counts.
inline constexpr std::int64_t drive_position_min = -2147483648LL;
inline constexpr std::int64_t drive_position_max = 2147483647LL;

/// `counts` rounded to the nearest count when a drive can hold it (within INTEGER32; NaN never),
/// else false with `out` saturated at the nearer end (the cast of an out-of-range double to an
/// integer would be undefined).
inline bool to_drive_position(double counts, std::int64_t& out) noexcept {
  const double rounded = std::round(counts);  // half away from zero, as llround
  if (rounded >= static_cast<double>(drive_position_min) &&
      rounded <= static_cast<double>(drive_position_max)) {
    out = static_cast<std::int64_t>(rounded);
    return true;
  }
  out = counts > 0 ? drive_position_max : drive_position_min;
  return false;
}

/// Absolute targets of every axis (3N cables section-major, then the feed), rounded to counts.
/// Returns -1, or the first axis whose count a drive cannot hold (outside INTEGER32: its count
/// is then saturated, see to_drive_position).
inline int axis_counts(const Manipulator& m, CableRef dl, double base,
                       Eigen::Ref<Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1>> counts) noexcept {
  int bad = -1;
  const auto put = [&](int axis, double mm) {
    if (!to_drive_position(mm * counts_per_mm(m, axis), counts[axis]) && bad < 0) bad = axis;
  };
  for (int k = 0; k < m.sections(); ++k)
    for (int i = 0; i < cables_per_section; ++i) put(cables_per_section * k + i, dl(k, i));
  put(m.feed_axis(), base);
  return bad;
}

/// Why axis `axis` cannot be sent to `mm` (its cable length change or base displacement): the
/// message for a count outside INTEGER32 (setup-time code; allocates).
inline std::string drive_position_error(const Manipulator& m, int axis, double mm) {
  std::ostringstream out;
  out.precision(6);
  out << "axis " << axis;
  if (axis == m.feed_axis())
    out << " (the feed): base " << mm << " mm";
  else
    out << " (section " << axis / cables_per_section + 1 << " cable " << axis % cables_per_section
        << "): " << mm << " mm of cable";
  out << " is " << mm * counts_per_mm(m, axis) << " counts: expected " << drive_position_min << " .. "
      << drive_position_max << " (the drive's 32-bit position range)";
  return out.str();
}

/// Position of an axis in mm (cable length change or base displacement) from its counts.
inline double axis_position(const Manipulator& m, int axis, double counts) noexcept {
  return counts / counts_per_mm(m, axis);
}

}  // namespace serpentine
