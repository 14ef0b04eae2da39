#pragma once
// The rules of the manipulator description (docs/design.md §2), in one place: a description
// given as values by key (the keywords of the Python constructor in API units, mm and rad, or
// the keys of a TOML file in file units, mm and degrees) becomes a validated Manipulator, or an
// error naming the key (and item), the value as given and what is allowed. The TOML loader
// (manipulator_toml.hpp), the plan reader (plan_reader.hpp) and serpentine.Manipulator all
// build through `build_manipulator`, so the faces cannot disagree.

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "serpentine/manipulator.hpp"

namespace serpentine {

/// A description value as given: what TOML and Python can hold. `huge` is a number written
/// beyond what an int64 or a double can hold (kept as its text); `other` anything else (a
/// date, a table, a Python object of another type), shown as `text`.
struct DescriptionValue {
  enum Kind { integer, real, boolean, string, array, huge, other } kind = other;
  std::int64_t whole = 0;  ///< integer, boolean
  double number = 0;       ///< integer (as a double), real
  std::string text;        ///< string; huge and other: as written
  std::vector<DescriptionValue> items;
};

/// A key of the description: its keyword (API), its TOML table and key, and the factor from
/// file units to API units.
struct DescriptionKey {
  const char* keyword;
  const char* table;
  const char* key;
  double scale;
};

inline constexpr double degree = pi / 180.0;

/// Every key, in the order the file is written.
inline constexpr DescriptionKey description_keys[] = {
    {"sections", "arm", "sections", 1.0},
    {"length", "arm", "length_mm", 1.0},
    {"yaw_limit", "joints", "yaw_limit_deg", degree},
    {"pitch_limit", "joints", "pitch_limit_deg", degree},
    {"total_bend_limit", "joints", "total_bend_limit_deg", degree},
    {"cable_radius", "cables", "radius_mm", 1.0},
    {"disc_offset", "cables", "disc_offset_mm", 1.0},
    {"cable_phase", "cables", "phase_deg", degree},
    {"rail_stroke", "rail", "stroke_mm", 1.0},
    {"base_height", "rail", "base_height_mm", 1.0},
    {"cable_lead", "drives", "cable_lead_mm", 1.0},
    {"feed_lead", "drives", "feed_lead_mm", 1.0},
    {"counts_per_rev", "drives", "counts_per_rev", 1.0},
    {"cable_direction", "drives", "cable_direction", 1.0},
    {"feed_direction", "drives", "feed_direction", 1.0},
    {"cable_node_ids", "drives", "cable_node_ids", 1.0},
    {"feed_node_id", "drives", "feed_node_id", 1.0},
    {"cable_max_velocity", "drives", "cable_max_velocity_mm_s", 1.0},
    {"cable_max_acceleration", "drives", "cable_max_acceleration_mm_s2", 1.0},
    {"feed_max_velocity", "drives", "feed_max_velocity_mm_s", 1.0},
    {"feed_max_acceleration", "drives", "feed_max_acceleration_mm_s2", 1.0},
    {"encoder_order", "encoders", "order", 1.0},
    {"encoder_zero", "encoders", "zero_offset_counts", 1.0},
    {"encoder_period", "encoders", "period_s", 1.0},
    {"spi_frequency", "encoders", "spi_hz", 1.0},
};
inline constexpr int description_key_count = sizeof(description_keys) / sizeof(description_keys[0]);

/// Index of each key in description_keys.
enum DescriptionKeyIndex {
  key_sections,
  key_length,
  key_yaw_limit,
  key_pitch_limit,
  key_total_bend_limit,
  key_cable_radius,
  key_disc_offset,
  key_cable_phase,
  key_rail_stroke,
  key_base_height,
  key_cable_lead,
  key_feed_lead,
  key_counts_per_rev,
  key_cable_direction,
  key_feed_direction,
  key_cable_node_ids,
  key_feed_node_id,
  key_cable_max_velocity,
  key_cable_max_acceleration,
  key_feed_max_velocity,
  key_feed_max_acceleration,
  key_encoder_order,
  key_encoder_zero,
  key_encoder_period,
  key_spi_frequency,
};

/// The index of a keyword, or -1.
inline int description_keyword_index(const std::string& keyword) noexcept {
  for (int i = 0; i < description_key_count; ++i)
    if (keyword == description_keys[i].keyword) return i;
  return -1;
}

/// The index of `[table] key`, or -1.
inline int description_file_key_index(const std::string& table, const std::string& key) noexcept {
  for (int i = 0; i < description_key_count; ++i)
    if (table == description_keys[i].table && key == description_keys[i].key) return i;
  return -1;
}

/// The description's units: the API's (mm, rad; keys are keywords) or the file's (mm, degrees;
/// keys are "[table] key").
enum class DescriptionUnits { api, file };

/// What is wrong with a description: `field = value: expected allowed`.
struct DescriptionError {
  int key = -1;         ///< description_keys index at fault; -1 for the file or the model as a whole
  std::string field;    ///< "length[1]", "[arm] length_mm[1]"
  std::string value;    ///< the value as given, shown as Python shows it (long ones cut)
  std::string allowed;  ///< what is allowed, in words
  bool ok() const noexcept { return allowed.empty(); }
  std::string message() const { return field + " = " + value + ": expected " + allowed; }
};

/// The given values by key index; nullptr where the key is absent (it takes the prototype's value).
using DescriptionValues = std::array<const DescriptionValue*, description_key_count>;

/// A double as Python's repr writes it: the shortest text that reads back, "185.0", "1e-05",
/// "1e+16" (so that files written in C++ and in Python are the same bytes).
inline std::string python_float_text(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x < 0 ? "-inf" : "inf";
  char buffer[64];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, x, std::chars_format::scientific).ptr;
  const std::string sci(buffer, end);  // [-]d[.ddd]e(+|-)XX, shortest digits
  const std::size_t e = sci.find('e');
  const int exponent = std::stoi(sci.substr(e + 1));
  if (exponent < -4 || exponent >= 16) return sci;
  const bool negative = sci[0] == '-';
  std::string digits;
  for (std::size_t i = negative ? 1 : 0; i < e; ++i)
    if (sci[i] != '.') digits += sci[i];
  std::string out = negative ? "-" : "";
  if (exponent < 0) return out + "0." + std::string(static_cast<std::size_t>(-exponent - 1), '0') + digits;
  const std::size_t whole = static_cast<std::size_t>(exponent) + 1;
  if (digits.size() <= whole) return out + digits + std::string(whole - digits.size(), '0') + ".0";
  return out + digits.substr(0, whole) + "." + digits.substr(whole);
}

/// An angle in degrees as the file writes it: to 12 digits, so that 30 deg (pi/6 rad) is 30.0.
inline double file_degrees(double rad) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.12g", rad / degree);
  return std::strtod(buffer, nullptr);
}

/// A value as an error message shows it (Python's repr), cut after 57 characters when longer
/// than 60 (a huge integer, a long string).
inline std::string shown(const DescriptionValue& v) {
  std::string out;
  switch (v.kind) {
    case DescriptionValue::integer:
      out = std::to_string(v.whole);
      break;
    case DescriptionValue::real:
      out = python_float_text(v.number);
      break;
    case DescriptionValue::boolean:
      out = v.whole ? "True" : "False";
      break;
    case DescriptionValue::string: {
      static constexpr char hex[] = "0123456789abcdef";
      out = "'";
      for (const char ch : v.text) {
        const auto byte = static_cast<unsigned char>(ch);
        if (ch == '\\' || ch == '\'')
          out += {'\\', ch};
        else if (byte >= 0x20 && byte != 0x7f)
          out += ch;
        else
          out += {'\\', 'x', hex[byte >> 4], hex[byte & 15]};
        if (out.size() > 64) break;
      }
      out += "'";
      break;
    }
    case DescriptionValue::array:
      out = "[";
      for (std::size_t i = 0; i < v.items.size() && out.size() <= 64; ++i)
        out += (i ? ", " : "") + shown(v.items[i]);
      out += "]";
      break;
    case DescriptionValue::huge:
    case DescriptionValue::other:
      out = v.text;
      break;
  }
  return out.size() <= 60 ? out : out.substr(0, 57) + "...";
}

namespace detail::description {

// One pass over the keys in the order of the description, each check naming key, item and value.
class Builder {
 public:
  Builder(const DescriptionValues& values, DescriptionUnits units, int node_id_max)
      : values_(values), units_(units), node_id_max_(node_id_max) {}

  DescriptionError run(Manipulator& m) {
    std::int64_t n = 6;
    if (given(key_sections) && !whole(key_sections, -1, *values_[key_sections], 1, max_sections, n))
      return error_;
    const int N = static_cast<int>(n);
    m = Manipulator::uniform(N, 185.0);
    if (!per(
            key_length, N, true, [&](int k, double x) { m.lengths[k] = x; }, &Builder::positive))
      return error_;
    for (const int key : {key_yaw_limit, key_pitch_limit}) {
      const int column = key == key_yaw_limit ? 0 : 1;
      if (!per(
              key, N, true, [&](int k, double x) { m.angle_limits(k, column) = x; }, &Builder::below_right))
        return error_;
    }
    if (given(key_total_bend_limit) &&
        !range(key_total_bend_limit, -1, *values_[key_total_bend_limit], pi, m.total_bend_limit))
      return error_;
    if (!single(key_cable_radius, m.cable_radius, &Builder::positive) ||
        !single(key_disc_offset, m.disc_offset, &Builder::positive) || !disc_contact(m))
      return error_;
    if (!per(
            key_cable_phase, N, false, [&](int k, double x) { m.cable_phase[k] = x; }, &Builder::finite))
      return error_;
    if (!single(key_rail_stroke, m.rail_stroke, &Builder::positive) ||
        !single(key_base_height, m.base_height, &Builder::finite) ||
        !single(key_cable_lead, m.cable_lead, &Builder::positive) ||
        !single(key_feed_lead, m.feed_lead, &Builder::positive))
      return error_;
    std::int64_t cpr = 10000;
    if (given(key_counts_per_rev) && !whole(key_counts_per_rev, -1, *values_[key_counts_per_rev], 1,
                                            static_cast<std::int64_t>(max_counts_per_rev), cpr))
      return error_;
    m.counts_per_rev = static_cast<double>(cpr);
    if (!directions(m) || !node_ids(m)) return error_;
    DriveSpeeds& s = m.speeds;
    if (!single(key_cable_max_velocity, s.cable_max_velocity, &Builder::positive) ||
        !single(key_cable_max_acceleration, s.cable_max_acceleration, &Builder::positive) ||
        !single(key_feed_max_velocity, s.feed_max_velocity, &Builder::positive) ||
        !single(key_feed_max_acceleration, s.feed_max_acceleration, &Builder::positive))
      return error_;
    if (!encoder_order(m)) return error_;
    const auto zero = [&](int k, const DescriptionValue& v) {
      std::int64_t z = 0;
      if (!whole(key_encoder_zero, k, v, 0, encoder_counts - 1, z)) return false;
      if (k < 0)
        m.encoders.zero.setConstant(static_cast<int>(z));
      else
        m.encoders.zero[k] = static_cast<int>(z);
      return true;
    };
    if (!items(key_encoder_zero, 2 * N, true, zero) ||
        !single(key_encoder_period, m.encoders.period, &Builder::positive) ||
        !single(key_spi_frequency, m.encoders.spi_frequency, &Builder::positive))
      return error_;
    const std::string invalid = validation_error(m);  // the model's own check: a safety net
    if (!invalid.empty()) return {-1, "manipulator", "...", invalid};
    return {};
  }

 private:
  using Check = bool (Builder::*)(int key, int k, const DescriptionValue& v, double& out);

  bool given(int key) const { return values_[key] != nullptr; }
  double scale(int key) const { return units_ == DescriptionUnits::file ? description_keys[key].scale : 1.0; }

  std::string field(int key, int k) const {
    const DescriptionKey& d = description_keys[key];
    std::string out =
        units_ == DescriptionUnits::api ? std::string(d.keyword) : std::string("[") + d.table + "] " + d.key;
    return k < 0 ? out : out + "[" + std::to_string(k) + "]";
  }
  bool fail(int key, int k, const std::string& value, const std::string& allowed) {
    error_ = {key, field(key, k), value, allowed};
    return false;
  }

  // -- one value --------------------------------------------------------------------------------

  bool number(int key, int k, const DescriptionValue& v, double& out) {
    if (v.kind == DescriptionValue::huge) return fail(key, k, shown(v), "a finite number");
    if (v.kind != DescriptionValue::integer && v.kind != DescriptionValue::real)
      return fail(key, k, shown(v), "a number");
    out = v.number * scale(key);
    return true;
  }
  bool finite(int key, int k, const DescriptionValue& v, double& out) {
    if (!number(key, k, v, out)) return false;
    return std::isfinite(out) || fail(key, k, shown(v), "a finite number");
  }
  bool positive(int key, int k, const DescriptionValue& v, double& out) {
    if (!finite(key, k, v, out)) return false;
    return out > 0 || fail(key, k, shown(v), "a finite number > 0");
  }
  // 0 < angle < hi rad, said in the units given.
  bool range(int key, int k, const DescriptionValue& v, double hi, double& out) {
    if (!finite(key, k, v, out)) return false;
    if (out > 0 && out < hi) return true;
    char text[96];
    if (units_ == DescriptionUnits::api)
      std::snprintf(text, sizeof text, "0.0 < value < %s rad", python_float_text(hi).c_str());
    else
      std::snprintf(text, sizeof text, "0 < value < %g deg", hi / degree);
    return fail(key, k, shown(v), text);
  }
  bool below_right(int key, int k, const DescriptionValue& v, double& out) {
    return range(key, k, v, pi / 2, out);
  }

  bool whole(int key, int k, const DescriptionValue& v, std::int64_t lo, std::int64_t hi, std::int64_t& out) {
    bool ok = v.kind == DescriptionValue::integer || v.kind == DescriptionValue::huge;
    if (v.kind == DescriptionValue::integer) out = v.whole;
    if (v.kind == DescriptionValue::real && std::isfinite(v.number) && v.number == std::floor(v.number)) {
      ok = true;
      out =
          std::abs(v.number) < 9e18 ? static_cast<std::int64_t>(v.number) : (v.number < 0 ? lo - 1 : hi + 1);
    }
    if (!ok) return fail(key, k, shown(v), "a whole number");
    if (v.kind == DescriptionValue::huge || out < lo || out > hi)
      return fail(key, k, shown(v),
                  "a whole number, " + std::to_string(lo) + " <= value <= " + std::to_string(hi));
    return true;
  }

  // -- keys ---------------------------------------------------------------------------------------

  // A scalar key: checked when given, else `out` keeps its default.
  bool single(int key, double& out, Check check) {
    return !given(key) || (this->*check)(key, -1, *values_[key], out);
  }

  // A per-section / per-axis key: one value for all (when allowed) or a list of `count`;
  // `each(k, value)` checks item k (k = -1: the one value for all).
  template <typename Each>
  bool items(int key, int count, bool scalar_ok, Each each) {
    if (!given(key)) return true;
    const DescriptionValue& v = *values_[key];
    if (v.kind == DescriptionValue::array) {
      if (static_cast<int>(v.items.size()) != count) {
        const char* unit = key == key_encoder_zero                                     ? "encoder"
                           : (key == key_cable_direction || key == key_cable_node_ids) ? "cable"
                                                                                       : "section";
        return fail(
            key, -1, shown(v),
            std::to_string(count) + " values (one per " + unit + "), got " + std::to_string(v.items.size()));
      }
      for (int k = 0; k < count; ++k)
        if (!each(k, v.items[static_cast<std::size_t>(k)])) return false;
      return true;
    }
    if (!scalar_ok) return fail(key, -1, shown(v), "a list of " + std::to_string(count) + " values");
    return each(-1, v);
  }
  template <typename Store>
  bool per(int key, int count, bool scalar_ok, Store store, Check check) {
    return items(key, count, scalar_ok, [&](int k, const DescriptionValue& v) {
      double x = 0;
      if (!(this->*check)(key, k, v, x)) return false;
      if (k >= 0) return store(k, x), true;
      for (int i = 0; i < count; ++i) store(i, x);
      return true;
    });
  }

  // Beyond a bend of 2 atan(h/r) neighbouring discs touch at the cable circle and the
  // straight-cable model no longer holds: the joint limits must stay below it.
  bool disc_contact(const Manipulator& m) {
    const double contact = 2.0 * std::atan(m.disc_offset / m.cable_radius);
    for (int j = 0; j < m.sections(); ++j) {
      const double yaw = m.angle_limits(j, 0), pitch = m.angle_limits(j, 1);
      const double bend = std::min(m.total_bend_limit, std::acos(std::cos(yaw) * std::cos(pitch)));
      if (bend < contact) continue;
      const std::string k = "[" + std::to_string(j) + "]";
      const auto in_units = [&](double x) {
        return python_float_text(units_ == DescriptionUnits::api ? x : file_degrees(x));
      };
      char allowed[200];
      std::snprintf(allowed, sizeof allowed,
                    "a largest bend acos(cos(yaw) cos(pitch)) = %.2f deg below the disc contact "
                    "2 atan(disc_offset / cable_radius) = %.2f deg",
                    bend / degree, contact / degree);
      error_ = {-1, field(key_yaw_limit, j) + ", " + field(key_pitch_limit, j),
                "(" + in_units(yaw) + ", " + in_units(pitch) + ")", allowed};
      return false;
    }
    return true;
  }

  bool directions(Manipulator& m) {
    const auto direction = [&](int key, int k, const DescriptionValue& v, int& out) {
      const bool number = v.kind == DescriptionValue::integer || v.kind == DescriptionValue::real;
      if (!number || (v.number != 1.0 && v.number != -1.0)) return fail(key, k, shown(v), "+1 or -1");
      out = static_cast<int>(v.number);
      return true;
    };
    const int cables = m.feed_axis();
    const bool ok = items(key_cable_direction, cables, true, [&](int k, const DescriptionValue& v) {
      int d = 0;
      if (!direction(key_cable_direction, k, v, d)) return false;
      if (k < 0)
        m.axis_direction.head(cables).setConstant(d);
      else
        m.axis_direction[k] = d;
      return true;
    });
    return ok && (!given(key_feed_direction) ||
                  direction(key_feed_direction, -1, *values_[key_feed_direction], m.axis_direction[cables]));
  }

  bool node_ids(Manipulator& m) {
    // CANopen ids 1..127; an arm with more axes than one bus addresses numbers them 1..3N+1.
    const int top = node_id_max_ > 0 ? node_id_max_ : node_id_limit(m);
    const int cables = m.feed_axis();
    std::int64_t id = 0;
    const bool ok = items(key_cable_node_ids, cables, false, [&](int k, const DescriptionValue& v) {
      if (!whole(key_cable_node_ids, k, v, 1, top, id)) return false;
      m.node_id[k] = static_cast<int>(id);
      return true;
    });
    if (!ok) return false;
    if (given(key_feed_node_id)) {
      if (!whole(key_feed_node_id, -1, *values_[key_feed_node_id], 1, top, id)) return false;
      m.node_id[cables] = static_cast<int>(id);
    }
    std::vector<char> used(static_cast<std::size_t>(std::max(top, m.node_id.maxCoeff())) + 1, 0);
    for (int a = 0; a < m.axes(); ++a) {
      char& seen = used[static_cast<std::size_t>(m.node_id[a])];
      if (seen) {
        const std::string ids = units_ == DescriptionUnits::api ? "cable_node_ids/feed_node_id"
                                                                : "[drives] cable_node_ids/feed_node_id";
        error_ = {key_feed_node_id, ids, std::to_string(m.node_id[a]), "every node id used once"};
        return false;
      }
      seen = 1;
    }
    return true;
  }

  bool encoder_order(Manipulator& m) {
    if (!given(key_encoder_order)) return true;
    const DescriptionValue& order = *values_[key_encoder_order];
    const int count = 2 * m.sections();
    if (order.kind != DescriptionValue::array || static_cast<int>(order.items.size()) != count) {
      static constexpr const char* type_names[] = {"int", "float", "bool", "str", "list", "int", "object"};
      return fail(key_encoder_order, -1, shown(order),
                  "a list of " + std::to_string(count) + " entries (two per joint), got " +
                      (order.kind == DescriptionValue::array ? std::to_string(order.items.size())
                                                             : type_names[order.kind]));
    }
    std::vector<char> measured(static_cast<std::size_t>(count), 0);  // per joint axis: linear
    for (int d = 0; d < count; ++d) {
      const DescriptionValue& e = order.items[static_cast<std::size_t>(d)];
      int joint = 0, axis = -1;
      if (e.kind == DescriptionValue::string) {
        if (!parse_encoder_entry(e.text, m.sections(), joint, axis)) axis = -1;
      } else if (e.kind == DescriptionValue::array && e.items.size() == 2 &&
                 e.items[0].kind == DescriptionValue::integer && e.items[0].whole >= 1 &&
                 e.items[0].whole <= m.sections() && e.items[1].kind == DescriptionValue::string &&
                 (e.items[1].text == "yaw" || e.items[1].text == "pitch")) {
        joint = static_cast<int>(e.items[0].whole);  // the API's (joint, axis) pair
        axis = e.items[1].text == "yaw" ? 0 : 1;
      }
      if (axis < 0)
        return fail(key_encoder_order, d, shown(e),
                    "'J.yaw' or 'J.pitch' with J in 1.." + std::to_string(m.sections()));
      char& taken = measured[static_cast<std::size_t>(2 * (joint - 1) + axis)];
      if (taken)
        return fail(key_encoder_order, -1, "'" + std::to_string(joint) + (axis == 0 ? ".yaw'" : ".pitch'"),
                    "every joint axis measured by one device");
      taken = 1;
      m.encoders.joint[d] = joint;
      m.encoders.axis[d] = axis;
    }
    return true;
  }

  const DescriptionValues& values_;
  DescriptionUnits units_;
  int node_id_max_;
  DescriptionError error_;
};

}  // namespace detail::description

/// Builds `out` from the values given (absent ones take the prototype's), checking every rule of
/// the description in its order; on error `out` is unspecified. `node_id_max` > 0 bounds the node
/// ids (a plan file's 127: drives on one bus); 0 takes node_id_limit (127, or 3N+1 for an arm too
/// long for one bus).
inline DescriptionError build_manipulator(const DescriptionValues& values, DescriptionUnits units,
                                          Manipulator& out, int node_id_max = 0) {
  return detail::description::Builder(values, units, node_id_max).run(out);
}

}  // namespace serpentine
