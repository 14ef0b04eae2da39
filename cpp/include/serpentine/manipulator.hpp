#pragma once
// The manipulator description (docs/design.md §2): an immutable model every other part reads.
// Lengths in mm, angles in radians. `prototype()` is the paper's arm.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "serpentine/types.hpp"

namespace serpentine {

inline constexpr double pi = 3.14159265358979323846;
inline constexpr int cables_per_section = 3;
/// The most sections a description may have. 1000 must still work (docs/design.md §2); the bound is
/// ten times that, so that a typo (`sections = 100000`) is refused at once instead of planning
/// for minutes (the software position limits sum over the joints each cable crosses: O(N^2)).
inline constexpr int max_sections = 10000;
/// CANopen node ids are 1..127 (canopen::max_node_id). An arm with more axes than one bus can
/// address (over 42 sections) is for planning and analysis only: its ids may run to 3N+1, and
/// neither a plan file nor serpentine-can accepts it.
inline constexpr int largest_node_id = 127;
/// The most encoder counts per motor revolution: CiA 402 gives the position encoder resolution
/// (0x608F) as UNSIGNED32.
inline constexpr double max_counts_per_rev = 4294967295.0;
/// Counts per revolution of a joint encoder (AS5048A: 14 bits).
inline constexpr int encoder_counts = 16384;

/// The profile limits of the drives, in mm: every cable axis shares one pair, the feed has its own.
struct DriveSpeeds {
  double cable_max_velocity = 20.0;       ///< mm/s
  double cable_max_acceleration = 100.0;  ///< mm/s^2
  double feed_max_velocity = 50.0;        ///< mm/s
  double feed_max_acceleration = 200.0;   ///< mm/s^2
};

/// The daisy chain of joint encoders (AS5048A over SPI). Device d (0 = nearest the master's
/// MOSI) measures axis `axis[d]` (0 yaw, 1 pitch) of joint `joint[d]` (1..N).
struct EncoderChain {
  Eigen::VectorXi joint;         ///< 1..N per device (size 2N)
  Eigen::VectorXi axis;          ///< 0 yaw, 1 pitch per device
  Eigen::VectorXi zero;          ///< raw reading 0..16383 of each device at zero angle
  double period = 0.05;          ///< sampling period, s
  double spi_frequency = 1.0e6;  ///< SPI clock, Hz
};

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

  DriveSpeeds speeds;     ///< profile limits of the drives, mm/s and mm/s^2
  EncoderChain encoders;  ///< the joint encoders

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
    if (sections < 1 || sections > max_sections)
      throw std::invalid_argument("sections: expected 1 .. " + std::to_string(max_sections) + ", got " +
                                  std::to_string(sections));
    Manipulator m;
    m.lengths = Eigen::VectorXd::Constant(sections, length);
    m.angle_limits = Angles::Constant(sections, 2, limit);
    m.cable_phase.resize(sections);
    const double step = (2.0 * pi / cables_per_section) / sections;  // 120/N deg
    for (int k = 1; k <= sections; ++k) m.cable_phase[k - 1] = k * step;
    m.axis_direction = Eigen::VectorXi::Ones(m.axes());
    m.node_id.resize(m.axes());
    for (int a = 0; a < m.axes(); ++a) m.node_id[a] = a + 1;  // section k, cable i -> 3(k-1)+i+1
    m.encoders.joint.resize(2 * sections);
    m.encoders.axis.resize(2 * sections);
    for (int d = 0; d < 2 * sections; ++d) m.encoders.joint[d] = d / 2 + 1, m.encoders.axis[d] = d % 2;
    m.encoders.zero = Eigen::VectorXi::Zero(2 * sections);
    return m;
  }

  /// The paper's prototype: 6 sections of 185 mm, +-30 deg per axis.
  static Manipulator prototype() { return uniform(6, 185.0); }
};

/// The largest node id an axis of `m` may have: 127, or 3N+1 for an arm with more axes than
/// one CAN bus can address (see largest_node_id).
inline int node_id_limit(const Manipulator& m) noexcept { return std::max(largest_node_id, m.axes()); }

/// One entry of the encoder daisy chain's order, "J.yaw" or "J.pitch" with J a joint 1..sections
/// written in digits only: the rule of the description file and of the plan file. Sets `joint`
/// (1-based) and `axis` (0 yaw, 1 pitch) when it is one.
inline bool parse_encoder_entry(const std::string& text, int sections, int& joint, int& axis) noexcept {
  const std::size_t dot = text.find('.');
  if (dot == std::string::npos || dot == 0) return false;
  long value = 0;
  for (std::size_t i = 0; i < dot; ++i) {
    if (text[i] < '0' || text[i] > '9') return false;
    value = value * 10 + (text[i] - '0');
    if (value > sections) return false;  // also keeps `value` from overflowing
  }
  if (value < 1) return false;
  const std::string name = text.substr(dot + 1);
  if (name != "yaw" && name != "pitch") return false;
  joint = static_cast<int>(value);
  axis = name == "yaw" ? 0 : 1;
  return true;
}

/// Empty when the model is consistent, else what is wrong: field, value and what is allowed.
inline std::string validation_error(const Manipulator& m) {
  std::ostringstream out;
  const auto positive = [&](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0)) out << name << " = " << v << ": expected a finite value > 0";
    return out.tellp() == 0;
  };
  const int n = m.sections();
  if (n < 1) return "lengths: expected at least one section, got 0";
  if (n > max_sections)
    return "lengths: expected at most " + std::to_string(max_sections) + " sections, got " +
           std::to_string(n);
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
  if (m.counts_per_rev > max_counts_per_rev) {
    out << "counts_per_rev = " << m.counts_per_rev << ": expected at most 4294967295 (0x608F is UNSIGNED32)";
    return out.str();
  }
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
  // Linear: a table of the axis that took each id.
  const int top = node_id_limit(m);
  std::vector<int> user(static_cast<std::size_t>(top) + 1, -1);
  for (int a = 0; a < m.axes(); ++a) {
    const int id = m.node_id[a];
    if (id < 1 || id > top) {
      out << "node_id[" << a << "] = " << id << ": expected 1 .. " << top
          << (top == largest_node_id ? " (CANopen node ids)" : " (one per axis)");
      return out.str();
    }
    if (user[static_cast<std::size_t>(id)] >= 0) {
      out << "node_id[" << a << "] = " << id << ": already used by axis "
          << user[static_cast<std::size_t>(id)];
      return out.str();
    }
    user[static_cast<std::size_t>(id)] = a;
  }
  const DriveSpeeds& v = m.speeds;
  if (!positive("cable_max_velocity", v.cable_max_velocity) ||
      !positive("cable_max_acceleration", v.cable_max_acceleration) ||
      !positive("feed_max_velocity", v.feed_max_velocity) ||
      !positive("feed_max_acceleration", v.feed_max_acceleration))
    return out.str();
  const EncoderChain& e = m.encoders;
  if (e.joint.size() != 2 * n || e.axis.size() != 2 * n || e.zero.size() != 2 * n)
    return "encoders: expected " + std::to_string(2 * n) + " devices (two per joint), got " +
           std::to_string(e.joint.size());
  std::vector<char> measured(static_cast<std::size_t>(2 * n), 0);  // per joint axis: linear
  for (int d = 0; d < 2 * n; ++d) {
    if (e.joint[d] < 1 || e.joint[d] > n || (e.axis[d] != 0 && e.axis[d] != 1)) {
      out << "encoders[" << d << "]: joint " << e.joint[d] << " axis " << e.axis[d]
          << ": expected joint 1 .. " << n << ", axis 0 (yaw) or 1 (pitch)";
      return out.str();
    }
    char& taken = measured[static_cast<std::size_t>(2 * (e.joint[d] - 1) + e.axis[d])];
    if (taken) {
      out << "encoders[" << d << "]: joint " << e.joint[d] << (e.axis[d] == 0 ? " yaw" : " pitch")
          << " is measured by another device: expected every joint axis measured once";
      return out.str();
    }
    taken = 1;
    if (e.zero[d] < 0 || e.zero[d] >= encoder_counts) {
      out << "encoders.zero[" << d << "] = " << e.zero[d] << ": expected 0 .. " << encoder_counts - 1;
      return out.str();
    }
  }
  if (!positive("encoders.period", e.period) || !positive("encoders.spi_frequency", e.spi_frequency))
    return out.str();
  return {};
}

/// Throws std::invalid_argument with validation_error() when the model is inconsistent.
inline void validate(const Manipulator& m) {
  const std::string error = validation_error(m);
  if (!error.empty()) throw std::invalid_argument("manipulator: " + error);
}

}  // namespace serpentine
