#pragma once
// Drive scaling: cable length change / base displacement <-> motor counts, through the ball
// screw leads, the counts per revolution and each axis's direction (docs/design.md §7.1).

#include <cmath>
#include <cstdint>

#include "serpentine/manipulator.hpp"

namespace serpentine {

/// Counts per mm of cable for axis `axis` (0..3N-1), or of feed for the feed axis (3N).
inline double counts_per_mm(const Manipulator& m, int axis) noexcept {
  const double lead = axis == m.feed_axis() ? m.feed_lead : m.cable_lead;
  return m.axis_direction[axis] * m.counts_per_rev / lead;
}

/// Absolute targets of every axis (3N cables section-major, then the feed), rounded to counts.
inline void axis_counts(const Manipulator& m, CableRef dl, double base,
                        Eigen::Ref<Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1>> counts) noexcept {
  for (int k = 0; k < m.sections(); ++k)
    for (int i = 0; i < cables_per_section; ++i) {
      const int axis = cables_per_section * k + i;
      counts[axis] = std::llround(dl(k, i) * counts_per_mm(m, axis));
    }
  counts[m.feed_axis()] = std::llround(base * counts_per_mm(m, m.feed_axis()));
}

/// Position of an axis in mm (cable length change or base displacement) from its counts.
inline double axis_position(const Manipulator& m, int axis, double counts) noexcept {
  return counts / counts_per_mm(m, axis);
}

}  // namespace serpentine
