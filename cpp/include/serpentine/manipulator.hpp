#pragma once
// The manipulator description (docs/design.md §2): an immutable model every other part reads.
// Lengths in mm, angles in radians. `prototype()` is the paper's arm.

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "serpentine/types.hpp"

namespace serpentine {

inline constexpr double pi = 3.14159265358979323846;
inline constexpr int cables_per_section = 3;

struct Manipulator {
  Eigen::VectorXd lengths;  ///< L_j of every section, mm (size N)
  Angles angle_limits;      ///< per joint: max |alpha_j|, max |theta_j|, rad (N x 2)
  /// Limit on the total bend of each joint (angle between consecutive sections), rad;
  /// infinity means none.
  double total_bend_limit = std::numeric_limits<double>::infinity();

  double cable_radius = 25.0;   ///< r: radius of the cable circle, mm
  double disc_offset = 10.0;    ///< h: joint centre to each disc face, mm
  Eigen::VectorXd cable_phase;  ///< phase of section k's cable 0, rad (size N)

  double rail_stroke = 1500.0;  ///< feed travel, mm
  double base_height = 0.0;     ///< z of the rail axis, mm

  double cable_lead = 5.0;          ///< cable ball screw lead, mm/rev
  double feed_lead = 10.0;          ///< feed ball screw lead, mm/rev
  double counts_per_rev = 10000.0;  ///< encoder counts per motor revolution
  Eigen::VectorXi axis_direction;   ///< +1/-1 per axis: 3N cables (section-major), then the feed
  Eigen::VectorXi node_id;          ///< CANopen node id per axis, same order

  int sections() const { return static_cast<int>(lengths.size()); }
  int axes() const { return cables_per_section * sections() + 1; }
  int feed_axis() const { return cables_per_section * sections(); }
  double arm_length() const { return lengths.sum(); }

  /// Cable i (0..2) of section k (1..N): phi = phase_k + i * 120 deg.
  double cable_angle(int section, int cable) const {
    return cable_phase[section - 1] + cable * (2.0 * pi / cables_per_section);
  }

  /// A uniform arm with the defaults of docs/design.md §2.
  static Manipulator uniform(int sections, double length, double limit = pi / 6.0) {
    if (sections < 1) throw std::invalid_argument("sections: expected >= 1, got " + std::to_string(sections));
    Manipulator m;
    m.lengths = Eigen::VectorXd::Constant(sections, length);
    m.angle_limits = Angles::Constant(sections, 2, limit);
    m.cable_phase.resize(sections);
    const double step = (2.0 * pi / cables_per_section) / sections;  // 120/N deg
    for (int k = 1; k <= sections; ++k) m.cable_phase[k - 1] = k * step;
    m.axis_direction = Eigen::VectorXi::Ones(m.axes());
    m.node_id.resize(m.axes());
    for (int a = 0; a < m.axes(); ++a) m.node_id[a] = a + 1;  // section k, cable i -> 3(k-1)+i+1
    return m;
  }

  /// The paper's prototype: 6 sections of 185 mm, +-30 deg per axis.
  static Manipulator prototype() { return uniform(6, 185.0); }
};

/// Empty when the model is consistent, else what is wrong: field, value and what is allowed.
inline std::string validation_error(const Manipulator& m) {
  std::ostringstream out;
  const auto positive = [&](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0)) out << name << " = " << v << ": expected a finite value > 0";
    return out.tellp() == 0;
  };
  const int n = m.sections();
  if (n < 1) return "lengths: expected at least one section, got 0";
  for (int j = 0; j < n; ++j) {
    if (!(std::isfinite(m.lengths[j]) && m.lengths[j] > 0)) {
      out << "lengths[" << j << "] = " << m.lengths[j] << ": expected a finite length > 0 mm";
      return out.str();
    }
  }
  if (m.angle_limits.rows() != n)
    return "angle_limits: expected " + std::to_string(n) + " rows, got " +
           std::to_string(m.angle_limits.rows());
  for (int j = 0; j < n; ++j)
    for (int a = 0; a < 2; ++a) {
      const double v = m.angle_limits(j, a);
      if (!(v > 0 && v < pi / 2)) {
        out << "angle_limits[" << j << "][" << a << "] = " << v << ": expected 0 < limit < pi/2 rad";
        return out.str();
      }
    }
  if (!(m.total_bend_limit > 0)) {
    out << "total_bend_limit = " << m.total_bend_limit << ": expected > 0 rad (infinity for none)";
    return out.str();
  }
  if (!positive("cable_radius", m.cable_radius) || !positive("disc_offset", m.disc_offset)) return out.str();
  // Beyond a bend of 2 atan(h/r) the discs would touch at the cable circle, and the straight-cable
  // model (and its inverse) no longer holds.
  const double contact = 2.0 * std::atan(m.disc_offset / m.cable_radius);
  for (int j = 0; j < n; ++j) {
    const double bend = std::min(m.total_bend_limit,
                                 std::acos(std::cos(m.angle_limits(j, 0)) * std::cos(m.angle_limits(j, 1))));
    if (!(bend < contact)) {
      out << "angle_limits[" << j << "]: the largest bend " << bend
          << " rad reaches the disc contact 2 atan(h/r) = " << contact
          << " rad; expected smaller limits, a larger disc_offset or a smaller cable_radius";
      return out.str();
    }
  }
  if (m.cable_phase.size() != n)
    return "cable_phase: expected " + std::to_string(n) + " values, got " +
           std::to_string(m.cable_phase.size());
  if (!m.cable_phase.allFinite()) return "cable_phase: expected finite values";
  if (!positive("rail_stroke", m.rail_stroke)) return out.str();
  if (!std::isfinite(m.base_height)) return "base_height: expected a finite value";
  if (!positive("cable_lead", m.cable_lead) || !positive("feed_lead", m.feed_lead) ||
      !positive("counts_per_rev", m.counts_per_rev))
    return out.str();
  if (m.axis_direction.size() != m.axes())
    return "axis_direction: expected " + std::to_string(m.axes()) + " values, got " +
           std::to_string(m.axis_direction.size());
  for (int a = 0; a < m.axes(); ++a)
    if (m.axis_direction[a] != 1 && m.axis_direction[a] != -1) {
      out << "axis_direction[" << a << "] = " << m.axis_direction[a] << ": expected +1 or -1";
      return out.str();
    }
  if (m.node_id.size() != m.axes())
    return "node_id: expected " + std::to_string(m.axes()) + " values, got " +
           std::to_string(m.node_id.size());
  for (int a = 0; a < m.axes(); ++a) {
    if (m.node_id[a] < 1) {
      out << "node_id[" << a << "] = " << m.node_id[a] << ": expected >= 1";
      return out.str();
    }
    for (int b = 0; b < a; ++b)
      if (m.node_id[a] == m.node_id[b]) {
        out << "node_id[" << a << "] = " << m.node_id[a] << ": already used by axis " << b;
        return out.str();
      }
  }
  return {};
}

/// Throws std::invalid_argument with validation_error() when the model is inconsistent.
inline void validate(const Manipulator& m) {
  const std::string error = validation_error(m);
  if (!error.empty()) throw std::invalid_argument("manipulator: " + error);
}

}  // namespace serpentine
