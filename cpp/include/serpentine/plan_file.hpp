#pragma once
// The plan file (format "serpentine-plan", version 1): a versioned, self-describing text file
// of CiA 402 profile-position set-points, one line per step, with the manipulator it was made
// for and the arrangement of every step. The Python package writes the same bytes and reads
// through this reader (serpentine.plan, whose docstring is the format's reference).
//
// `read_plan` validates everything before anything moves and names the line and the field at
// fault: the format and version, every manipulator key (the rules of the manipulator
// description), the header lines against what the manipulator implies (axes, node ids, software
// position limits, drive limits), every column of every step (whole numbers where counts are
// due, finite numbers, targets within the software limits, velocities and accelerations within
// the drive limits, angles within the joint limits, base on the rail), the targets against the
// arrangement, and the profiles against the step's duration. Bounds: at most max_sections
// sections, node ids 1..127 (a plan is for drives on one bus), at most max_plan_steps steps;
// storage grows with the step lines read. Text from the file in a message is an excerpt()
// (escaped, cut). Reading allocates (it is setup code); the plan it fills holds every step in
// fixed arrays for the control loop.

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <istream>
#include <ostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "serpentine/kinematics.hpp"
#include "serpentine/manipulator.hpp"
#include "serpentine/motion.hpp"

namespace serpentine {

inline constexpr const char* plan_format_name = "serpentine-plan";
inline constexpr int plan_format_version = 1;
/// The most steps a plan file may give: a millimetre step over the prototype's 1.5 m rail is
/// ~1500 steps, a 0.01 mm step 150000. The reader grows its storage with the step lines it has
/// read, so a short file that claims many steps costs what it holds, not what it claims.
inline constexpr int max_plan_steps = 1000000;

using StepAngles = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Where a plan file is wrong: its 1-based line, the header key or column at fault, and why.
struct PlanError {
  int line = 0;
  std::string field;
  std::string message;
  bool ok() const noexcept { return message.empty(); }
  /// "line 12: target[3]: <message>"
  std::string what() const { return "line " + std::to_string(line) + ": " + field + ": " + message; }
};

/// A motion plan: the manipulator, the drive limits, then per step (rows) the duration, the
/// set-points of every axis (columns: 3N cables section-major, then the feed) and the
/// arrangement. Step 0 is the start: nothing moves.
struct Plan {
  /// The manipulator keys as written (key without "manipulator.", value text), in file order.
  std::vector<std::pair<std::string, std::string>> manipulator_entries;
  Manipulator manipulator;
  double cable_max_velocity = 0, cable_max_acceleration = 0;  ///< mm/s, mm/s^2
  double feed_max_velocity = 0, feed_max_acceleration = 0;    ///< mm/s, mm/s^2
  DriveLimits limits;
  Eigen::VectorXd duration;  ///< s, per step
  CountMatrix target;        ///< counts, steps x axes
  CountMatrix velocity;      ///< counts/s, steps x axes
  CountMatrix acceleration;  ///< counts/s^2, steps x axes
  Eigen::VectorXd base;      ///< mm, per step
  StepAngles angles;         ///< rad, steps x 2N: alpha_1, theta_1, ..., alpha_N, theta_N

  int steps() const noexcept { return static_cast<int>(duration.size()); }
  /// The angles of one step as an N x 2 view.
  Eigen::Map<const Angles> angles_of(int step) const noexcept {
    return {angles.data() + static_cast<Eigen::Index>(step) * angles.cols(), manipulator.sections(), 2};
  }
};

struct PlanReadOptions {
  /// The arm the plan will run on: node ids, drive scaling, cable geometry and joint limits must
  /// match (a plan made for another arm is refused). None when null.
  const Manipulator* expected = nullptr;
  /// Recompute every step's targets from its arrangement and require them equal.
  bool verify_arrangements = true;
};

/// Text from a file as a message shows it: printable ASCII as is (a backslash doubled), every
/// other byte as \xNN, cut after `limit` characters with "...", so that a damaged or binary
/// file still gives a short message on one line.
inline std::string excerpt(const std::string& text, std::size_t limit = 60) {
  static constexpr char hex[] = "0123456789abcdef";
  std::string out;
  for (const char ch : text) {
    if (out.size() >= limit) return out + "...";
    const auto byte = static_cast<unsigned char>(ch);
    if (byte == '\\')
      out += "\\\\";
    else if (byte >= 0x20 && byte < 0x7f)
      out += ch;
    else
      out += {'\\', 'x', hex[byte >> 4], hex[byte & 15]};
  }
  return out;
}

namespace detail::plan_text {

inline bool is_space(char c) noexcept { return c == ' ' || c == '\t'; }

inline std::string strip(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && is_space(s[b])) ++b;
  while (e > b && is_space(s[e - 1])) --e;
  return s.substr(b, e - b);
}

inline std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && is_space(s[i])) ++i;
    size_t j = i;
    while (j < s.size() && !is_space(s[j])) ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

inline bool all_digits(const std::string& s, size_t from, size_t to) noexcept {
  if (from >= to) return false;
  for (size_t i = from; i < to; ++i)
    if (!std::isdigit(static_cast<unsigned char>(s[i]))) return false;
  return true;
}

/// [+-]?[0-9]+ within int64.
inline bool parse_integer(const std::string& s, std::int64_t& out) noexcept {
  const size_t start = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
  if (!all_digits(s, start, s.size())) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno == ERANGE || end != s.c_str() + s.size()) return false;
  out = v;
  return true;
}

enum class RealKind { number, non_finite, invalid };

inline bool is_non_finite_word(const std::string& s) {
  std::string w;
  for (char c : s) w += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (!w.empty() && (w[0] == '+' || w[0] == '-')) w.erase(0, 1);
  return w == "nan" || w == "inf" || w == "infinity";
}

/// [+-]? (digits [. digits*] | . digits) ([eE] [+-]? digits)?; "nan"/"inf" are recognised as
/// numbers that are not finite.
inline RealKind parse_real(const std::string& s, double& out) {
  if (is_non_finite_word(s)) return RealKind::non_finite;
  size_t i = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
  const size_t int_start = i;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
  bool digits = i > int_start;
  if (i < s.size() && s[i] == '.') {
    ++i;
    const size_t frac_start = i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    digits = digits || i > frac_start;
  }
  if (!digits) return RealKind::invalid;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    const size_t exp_start = i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    if (i == exp_start) return RealKind::invalid;
  }
  if (i != s.size()) return RealKind::invalid;
  out = std::strtod(s.c_str(), nullptr);
  return std::isfinite(out) ? RealKind::number : RealKind::non_finite;
}

// A value of the manipulator description: the TOML subset its writer uses (integers, floats,
// booleans, basic strings with \\ and \" escapes, and one-level arrays of those).
struct Value {
  enum Kind { integer, real, boolean, string, array } kind = integer;
  std::int64_t whole = 0;
  double number = 0;
  std::string text;
  std::vector<Value> items;
};

class ValueParser {
 public:
  explicit ValueParser(const std::string& s) : s_(s) {}

  bool parse(Value& out, std::string& error) {
    skip();
    if (!value(out, true, error)) return false;
    skip();
    if (i_ != s_.size()) return fail(error, "unexpected '" + excerpt(s_.substr(i_)) + "' after the value");
    return true;
  }

 private:
  void skip() {
    while (i_ < s_.size() && is_space(s_[i_])) ++i_;
  }
  static bool fail(std::string& error, const std::string& why) {
    error = why;
    return false;
  }
  bool value(Value& out, bool allow_array, std::string& error) {
    if (i_ >= s_.size()) return fail(error, "expected a value");
    const char c = s_[i_];
    if (c == '[') {
      if (!allow_array) return fail(error, "nested arrays are not part of the format");
      ++i_;
      out = Value{};
      out.kind = Value::array;
      skip();
      if (i_ < s_.size() && s_[i_] == ']') return ++i_, true;
      while (true) {
        Value item;
        skip();
        if (!value(item, false, error)) return false;
        out.items.push_back(std::move(item));
        skip();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          skip();
          if (i_ < s_.size() && s_[i_] == ']') return ++i_, true;
          continue;
        }
        if (i_ < s_.size() && s_[i_] == ']') return ++i_, true;
        return fail(error, "expected ',' or ']' in the array");
      }
    }
    if (c == '"') {
      ++i_;
      out = Value{};
      out.kind = Value::string;
      while (i_ < s_.size() && s_[i_] != '"') {
        if (s_[i_] == '\\') {
          if (i_ + 1 >= s_.size() || (s_[i_ + 1] != '\\' && s_[i_ + 1] != '"'))
            return fail(error, "only \\\\ and \\\" escapes are allowed in strings");
          ++i_;
        }
        out.text += s_[i_++];
      }
      if (i_ >= s_.size()) return fail(error, "unterminated string");
      ++i_;
      return true;
    }
    size_t j = i_;
    while (j < s_.size() && !is_space(s_[j]) && s_[j] != ',' && s_[j] != ']') ++j;
    const std::string word = s_.substr(i_, j - i_);
    i_ = j;
    out = Value{};
    if (word == "true" || word == "false") {
      out.kind = Value::boolean;
      out.whole = word == "true";
      return true;
    }
    if (parse_integer(word, out.whole)) {
      out.kind = Value::integer;
      out.number = static_cast<double>(out.whole);
      return true;
    }
    // TOML floats: digits on both sides of a point, an exponent, or inf / nan.
    const size_t dot = word.find('.');
    const bool toml_float_shape =
        dot == std::string::npos ||
        (dot > 0 && std::isdigit(static_cast<unsigned char>(word[dot - 1])) && dot + 1 < word.size() &&
         std::isdigit(static_cast<unsigned char>(word[dot + 1])));
    double number = 0;
    const RealKind kind = toml_float_shape ? parse_real(word, number) : RealKind::invalid;
    if (kind == RealKind::invalid)
      return fail(error, "expected a number, a string, true/false or an array, got '" + excerpt(word) + "'");
    if (kind == RealKind::non_finite) {
      std::string w = word;
      for (char& ch : w) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      if (w.back() == 'y')
        return fail(error, "expected a number, got '" + excerpt(word) + "'");  // TOML has no "infinity"
      number = w.find("nan") != std::string::npos
                   ? std::nan("")
                   : (w[0] == '-' ? -1.0 : 1.0) * std::numeric_limits<double>::infinity();
    }
    out.kind = Value::real;
    out.number = number;
    return true;
  }

  const std::string& s_;
  size_t i_ = 0;
};

// The manipulator keys of format version 1 (the manipulator description's TOML keys).
inline constexpr const char* manipulator_keys[] = {
    "arm.sections",
    "arm.length_mm",
    "joints.yaw_limit_deg",
    "joints.pitch_limit_deg",
    "joints.total_bend_limit_deg",
    "cables.radius_mm",
    "cables.disc_offset_mm",
    "cables.phase_deg",
    "rail.stroke_mm",
    "rail.base_height_mm",
    "drives.cable_lead_mm",
    "drives.feed_lead_mm",
    "drives.counts_per_rev",
    "drives.cable_direction",
    "drives.feed_direction",
    "drives.cable_node_ids",
    "drives.feed_node_id",
    "drives.cable_max_velocity_mm_s",
    "drives.cable_max_acceleration_mm_s2",
    "drives.feed_max_velocity_mm_s",
    "drives.feed_max_acceleration_mm_s2",
    "encoders.order",
    "encoders.zero_offset_counts",
    "encoders.period_s",
    "encoders.spi_hz",
};
inline constexpr int manipulator_key_count = sizeof(manipulator_keys) / sizeof(manipulator_keys[0]);
inline constexpr const char* optional_manipulator_key = "joints.total_bend_limit_deg";
inline constexpr const char* units_line = "counts counts/s counts/s^2 s mm rad";
inline constexpr int encoder_counts = 16384;

inline int manipulator_key_index(const std::string& key) noexcept {
  for (int i = 0; i < manipulator_key_count; ++i)
    if (key == manipulator_keys[i]) return i;
  return -1;
}

inline const char* comment_lines[] = {
    "# serpentine motion plan. Header lines are `key = value`; manipulator.* is the manipulator",
    "# description (its TOML keys, file units mm and degrees). One line per step after `columns`:",
    "# step, duration_s, then per axis (3N cables section-major, then the feed) the absolute",
    "# target, profile velocity and profile acceleration (= deceleration), then the arrangement",
    "# (base_mm, alpha_j and theta_j rad). Step 0 is the start and moves nothing; step s moves",
    "# every axis from its step s-1 target, rest to rest, all axes ending together after",
    "# duration_s. An axis that does not move has velocity 0 and acceleration 0.",
};

inline std::vector<std::string> column_names(int sections) {
  const int axes = cables_per_section * sections + 1;
  std::vector<std::string> names{"step", "duration_s"};
  for (const char* what : {"target", "velocity", "acceleration"})
    for (int a = 0; a < axes; ++a) names.push_back(std::string(what) + "[" + std::to_string(a) + "]");
  names.push_back("base_mm");
  for (int j = 1; j <= sections; ++j) {
    names.push_back("alpha_" + std::to_string(j));
    names.push_back("theta_" + std::to_string(j));
  }
  return names;
}

inline std::string format_fixed6(double x) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6f", x);
  return buffer;
}

inline std::string format_exact(double x) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.17g", x);
  return buffer;
}

inline std::string format_number(double x) {
  std::ostringstream out;
  out.precision(17);
  out << x;
  return out.str();
}

// The reader: one pass over the lines, every check naming the line and the field.
class Reader {
 public:
  Reader(std::istream& in, Plan& plan, const PlanReadOptions& options)
      : in_(in), plan_(plan), options_(options) {}

  PlanError run() {
    if (!next_line()) return error(1, "format", "empty file: expected 'serpentine-plan 1'");
    if (!format_line()) return error_;
    if (!manipulator_block()) return error_;
    if (!header()) return error_;
    if (!steps()) return error_;
    return {};
  }

 private:
  // -- lines -------------------------------------------------------------------------------------

  // The next line that is neither blank nor a comment; false at the end of the file.
  bool next_line() {
    while (std::getline(in_, raw_)) {
      ++line_;
      if (!raw_.empty() && raw_.back() == '\r') raw_.pop_back();
      text_ = strip(raw_);
      if (text_.empty() || text_[0] == '#') continue;
      return true;
    }
    if (!at_end_) ++line_;  // errors at the end of the file name the line after the last
    at_end_ = true;
    text_.clear();
    return false;
  }

  bool fail(int line, const std::string& field, const std::string& message) {
    error_ = {line, field, message};
    return false;
  }
  PlanError error(int line, const std::string& field, const std::string& message) {
    fail(line, field, message);
    return error_;
  }

  // Splits "key = value"; false when the line has no '='.
  bool key_value(std::string& key, std::string& value) const {
    const size_t eq = text_.find('=');
    if (eq == std::string::npos) return false;
    key = strip(text_.substr(0, eq));
    value = strip(text_.substr(eq + 1));
    return !key.empty();
  }

  // -- line 1 ------------------------------------------------------------------------------------

  bool format_line() {
    const std::vector<std::string> words = split(text_);
    if (words.empty() || words[0] != plan_format_name)
      return fail(line_, "format", "expected 'serpentine-plan <version>', got '" + excerpt(text_) + "'");
    std::int64_t version = 0;
    if (words.size() != 2 || !parse_integer(words[1], version))
      return fail(line_, "version",
                  "expected one whole version number after 'serpentine-plan', got '" + excerpt(text_) + "'");
    if (version != plan_format_version)
      return fail(
          line_, "version",
          "unknown version " + words[1] + " (this reader knows " + std::to_string(plan_format_version) + ")");
    return true;
  }

  // -- the manipulator ---------------------------------------------------------------------------

  bool manipulator_block() {
    plan_.manipulator_entries.clear();
    for (int i = 0; i < manipulator_key_count; ++i) key_line_[i] = 0;
    while (next_line()) {
      std::string key, value;
      if (!key_value(key, value) || key.rfind("manipulator.", 0) != 0) break;
      const std::string short_key = key.substr(12);
      const int index = manipulator_key_index(short_key);
      if (index < 0)
        return fail(line_, excerpt(key),
                    "unknown manipulator key (format version 1 knows the keys of the manipulator "
                    "description: [arm], [joints], [cables], [rail], [drives], [encoders])");
      if (key_line_[index] != 0)
        return fail(line_, key, "given twice (first on line " + std::to_string(key_line_[index]) + ")");
      std::string why;
      ValueParser parser(value);
      if (!parser.parse(values_[index], why)) return fail(line_, key, why);
      key_line_[index] = line_;
      plan_.manipulator_entries.emplace_back(short_key, value);
    }
    const int end_line = line_;
    for (int i = 0; i < manipulator_key_count; ++i)
      if (key_line_[i] == 0 && std::string(manipulator_keys[i]) != optional_manipulator_key)
        return fail(end_line, std::string("manipulator.") + manipulator_keys[i],
                    at_end_ ? "missing, and the file ends"
                            : "missing (every manipulator key but "
                              "joints.total_bend_limit_deg is required)");
    return build_manipulator() && check_expected_arm();
  }

  // Field and line of manipulator key `i`.
  std::string key_field(int i) const { return std::string("manipulator.") + manipulator_keys[i]; }
  bool key_fail(int i, const std::string& message) { return fail(key_line_[i], key_field(i), message); }
  static std::string shown(const Value& v) {
    switch (v.kind) {
      case Value::integer:
        return std::to_string(v.whole);
      case Value::real:
        return format_number(v.number);
      case Value::boolean:
        return v.whole ? "true" : "false";
      case Value::string:
        return "\"" + excerpt(v.text) + "\"";
      case Value::array:
        return "[...]";
    }
    return "?";
  }

  // The checks of the manipulator description, in its order, on file values.
  bool number_of(int i, const Value& v, double& out, const std::string& where) {
    if (v.kind != Value::integer && v.kind != Value::real)
      return key_fail(i, where + shown(v) + ": expected a number");
    out = v.number;
    return true;
  }
  bool finite_of(int i, const Value& v, double& out, const std::string& where) {
    if (!number_of(i, v, out, where)) return false;
    if (!std::isfinite(out)) return key_fail(i, where + shown(v) + ": expected a finite number");
    return true;
  }
  bool whole_of(int i, const Value& v, std::int64_t lo, std::int64_t hi, std::int64_t& out,
                const std::string& where) {
    bool ok = v.kind == Value::integer;
    if (ok) out = v.whole;
    if (v.kind == Value::real && std::isfinite(v.number) && v.number == std::floor(v.number) &&
        std::abs(v.number) < 9e18)
      ok = true, out = static_cast<std::int64_t>(v.number);
    if (!ok) return key_fail(i, where + shown(v) + ": expected a whole number");
    if (out < lo || out > hi)
      return key_fail(i, where + shown(v) + ": expected a whole number, " + std::to_string(lo) + " <= value" +
                             (hi < INT64_MAX ? " <= " + std::to_string(hi) : ""));
    return true;
  }
  // A per-section / per-axis value: one number for all (when allowed) or a list of `count`.
  template <typename Check>
  bool per(int i, int count, bool scalar_ok, const char* unit, Check check) {
    const Value& v = values_[i];
    if (v.kind == Value::array) {
      if (static_cast<int>(v.items.size()) != count)
        return key_fail(i, "expected " + std::to_string(count) + " values (one per " + unit + "), got " +
                               std::to_string(v.items.size()));
      for (int k = 0; k < count; ++k)
        if (!check(v.items[k], k, "[" + std::to_string(k) + "] = ")) return false;
      return true;
    }
    if (!scalar_ok) return key_fail(i, "expected a list of " + std::to_string(count) + " values");
    for (int k = 0; k < count; ++k)
      if (!check(v, k, "")) return false;
    return true;
  }

  bool build_manipulator() {
    static constexpr double deg = pi / 180.0;
    enum {
      sections,
      length,
      yaw,
      pitch,
      bend,
      radius,
      disc,
      phase,
      stroke,
      height,
      cable_lead,
      feed_lead,
      cpr,
      cable_dir,
      feed_dir,
      cable_ids,
      feed_id,
      cable_v,
      cable_a,
      feed_v,
      feed_a,
      enc_order,
      enc_zero,
      enc_period,
      enc_spi
    };
    Manipulator& m = plan_.manipulator;
    std::int64_t n = 0;
    if (!whole_of(sections, values_[sections], 1, max_sections, n, "")) return false;
    const int N = static_cast<int>(n);
    m = Manipulator::uniform(N, 1.0);
    const auto positive_into = [&](int key, double* out) {
      return [this, key, out](const Value& v, int k, const std::string& where) {
        double x;
        if (!finite_of(key, v, x, where)) return false;
        if (!(x > 0)) return key_fail(key, where + shown(v) + ": expected a finite number > 0");
        out[k] = x;
        return true;
      };
    };
    const auto range_into = [&](int key, double hi, const char* hi_text, Angles& limits, int column) {
      return [this, key, hi, hi_text, &limits, column](const Value& v, int k, const std::string& where) {
        double x;
        if (!finite_of(key, v, x, where)) return false;
        x *= deg;
        if (!(x > 0 && x < hi))
          return key_fail(key, where + shown(v) + ": expected 0 < value < " + hi_text + " deg");
        limits(k, column) = x;
        return true;
      };
    };
    if (!per(length, N, true, "section", positive_into(length, m.lengths.data()))) return false;
    if (!per(yaw, N, true, "section", range_into(yaw, pi / 2, "90", m.angle_limits, 0))) return false;
    if (!per(pitch, N, true, "section", range_into(pitch, pi / 2, "90", m.angle_limits, 1))) return false;
    m.total_bend_limit = std::numeric_limits<double>::infinity();
    if (key_line_[bend] != 0) {
      double x;
      if (!finite_of(bend, values_[bend], x, "")) return false;
      x *= deg;
      if (!(x > 0 && x < pi)) return key_fail(bend, shown(values_[bend]) + ": expected 0 < value < 180 deg");
      m.total_bend_limit = x;
    }
    if (!positive_into(radius, &m.cable_radius)(values_[radius], 0, "")) return false;
    if (!positive_into(disc, &m.disc_offset)(values_[disc], 0, "")) return false;
    if (!per(phase, N, false, "section", [&](const Value& v, int k, const std::string& where) {
          double x;
          if (!finite_of(phase, v, x, where)) return false;
          m.cable_phase[k] = x * deg;
          return true;
        }))
      return false;
    if (!positive_into(stroke, &m.rail_stroke)(values_[stroke], 0, "")) return false;
    if (!finite_of(height, values_[height], m.base_height, "")) return false;
    if (!positive_into(cable_lead, &m.cable_lead)(values_[cable_lead], 0, "")) return false;
    if (!positive_into(feed_lead, &m.feed_lead)(values_[feed_lead], 0, "")) return false;
    std::int64_t counts_per_rev = 0;
    if (!whole_of(cpr, values_[cpr], 1, static_cast<std::int64_t>(max_counts_per_rev), counts_per_rev, ""))
      return false;
    m.counts_per_rev = static_cast<double>(counts_per_rev);
    const auto direction_into = [&](int key, int offset) {
      return [this, key, offset, &m](const Value& v, int k, const std::string& where) {
        double x = 0;
        const bool number = v.kind == Value::integer || v.kind == Value::real;
        if (number) x = v.number;
        if (!number || (x != 1.0 && x != -1.0))
          return key_fail(key, where + shown(v) + ": expected +1 or -1");
        m.axis_direction[offset + k] = static_cast<int>(x);
        return true;
      };
    };
    if (!per(cable_dir, 3 * N, true, "cable", direction_into(cable_dir, 0))) return false;
    if (!direction_into(feed_dir, 3 * N)(values_[feed_dir], 0, "")) return false;
    const auto node_into = [&](int key, int offset) {
      return [this, key, offset, &m](const Value& v, int k, const std::string& where) {
        std::int64_t id = 0;
        if (!whole_of(key, v, 1, largest_node_id, id, where)) return false;  // a plan is for drives
        m.node_id[offset + k] = static_cast<int>(id);
        return true;
      };
    };
    if (!per(cable_ids, 3 * N, false, "cable", node_into(cable_ids, 0))) return false;
    if (!node_into(feed_id, 3 * N)(values_[feed_id], 0, "")) return false;
    int user[largest_node_id + 1];
    std::fill(std::begin(user), std::end(user), -1);
    for (int a = 0; a < m.axes(); ++a) {
      int& first = user[m.node_id[a]];
      if (first >= 0)
        return key_fail(feed_id,
                        "node id " + std::to_string(m.node_id[a]) +
                            " is used twice by cable_node_ids/feed_node_id: expected every node id once");
      first = a;
    }
    if (!positive_into(cable_v, &plan_.cable_max_velocity)(values_[cable_v], 0, "")) return false;
    if (!positive_into(cable_a, &plan_.cable_max_acceleration)(values_[cable_a], 0, "")) return false;
    if (!positive_into(feed_v, &plan_.feed_max_velocity)(values_[feed_v], 0, "")) return false;
    if (!positive_into(feed_a, &plan_.feed_max_acceleration)(values_[feed_a], 0, "")) return false;
    // Encoders: not needed for motion, but the description must be valid as a whole.
    const Value& order = values_[enc_order];
    if (order.kind != Value::array || static_cast<int>(order.items.size()) != 2 * N)
      return key_fail(enc_order,
                      "expected a list of " + std::to_string(2 * N) + " entries (two per joint), got " +
                          (order.kind == Value::array ? std::to_string(order.items.size()) : shown(order)));
    std::vector<char> seen(static_cast<std::size_t>(2 * N), 0);  // per joint axis: linear
    for (int k = 0; k < 2 * N; ++k) {
      const Value& e = order.items[k];
      int joint = 0, axis = 0;
      if (e.kind != Value::string || !parse_encoder_entry(e.text, N, joint, axis))
        return key_fail(enc_order, "[" + std::to_string(k) + "] = " + shown(e) +
                                       ": expected 'J.yaw' or 'J.pitch' with J in 1.." + std::to_string(N));
      char& taken = seen[static_cast<std::size_t>(2 * (joint - 1) + axis)];
      if (taken)
        return key_fail(enc_order, std::to_string(joint) + (axis == 0 ? ".yaw" : ".pitch") +
                                       ": expected every joint axis measured by one device");
      taken = 1;
    }
    if (!per(enc_zero, 2 * N, true, "encoder", [&](const Value& v, int, const std::string& where) {
          std::int64_t z;
          return whole_of(enc_zero, v, 0, encoder_counts - 1, z, where);
        }))
      return false;
    double unused;
    if (!positive_into(enc_period, &unused)(values_[enc_period], 0, "")) return false;
    if (!positive_into(enc_spi, &unused)(values_[enc_spi], 0, "")) return false;
    const std::string invalid = validation_error(m);
    if (!invalid.empty()) return fail(line_, "manipulator", invalid);
    // Drive limits in counts, rounded down; every one must be at least 1.
    plan_.limits.max_velocity.resize(m.axes());
    plan_.limits.max_acceleration.resize(m.axes());
    for (int axis = 0; axis < m.axes(); ++axis) {
      const bool feed = axis == m.feed_axis();
      const double per_mm = std::abs(counts_per_mm(m, axis));
      const double v = std::floor((feed ? plan_.feed_max_velocity : plan_.cable_max_velocity) * per_mm);
      const double a =
          std::floor((feed ? plan_.feed_max_acceleration : plan_.cable_max_acceleration) * per_mm);
      const int v_key = feed ? feed_v : cable_v, a_key = feed ? feed_a : cable_a;
      if (!(v >= 1 && v <= 4294967295.0))
        return key_fail(v_key, shown(values_[v_key]) + " mm/s is " + format_number(v) +
                                   " counts/s: expected 1 .. 4294967295 counts/s");
      if (!(a >= 1 && a <= 4294967295.0))
        return key_fail(a_key, shown(values_[a_key]) + " mm/s^2 is " + format_number(a) +
                                   " counts/s^2: expected 1 .. 4294967295 counts/s^2");
      plan_.limits.max_velocity[axis] = static_cast<std::int64_t>(v);
      plan_.limits.max_acceleration[axis] = static_cast<std::int64_t>(a);
    }
    plan_.limits.min_position.resize(m.axes());
    plan_.limits.max_position.resize(m.axes());
    software_position_limits(m, plan_.limits.min_position, plan_.limits.max_position);
    return true;
  }

  bool check_expected_arm() {
    if (!options_.expected) return true;
    const Manipulator& e = *options_.expected;
    const Manipulator& m = plan_.manipulator;
    const auto differ = [&](const char* key, const std::string& plan_value, const std::string& arm_value) {
      const int i = manipulator_key_index(key);
      return key_fail(i, "the plan was made for " + plan_value + ", this arm has " + arm_value);
    };
    // Equal to 1e-9 (relative): the description file keeps degrees to 12 digits, so an arm built
    // in memory and the same arm read from its file may differ in the last bits.
    const auto same = [](double a, double b) {
      return std::abs(a - b) <= 1e-9 * std::max({1.0, std::abs(a), std::abs(b)});
    };
    if (m.sections() != e.sections())
      return differ("arm.sections", std::to_string(m.sections()), std::to_string(e.sections()));
    for (int j = 0; j < m.sections(); ++j) {
      if (!same(m.angle_limits(j, 0), e.angle_limits(j, 0)))
        return differ("joints.yaw_limit_deg",
                      format_number(m.angle_limits(j, 0)) + " rad at joint " + std::to_string(j + 1),
                      format_number(e.angle_limits(j, 0)) + " rad");
      if (!same(m.angle_limits(j, 1), e.angle_limits(j, 1)))
        return differ("joints.pitch_limit_deg",
                      format_number(m.angle_limits(j, 1)) + " rad at joint " + std::to_string(j + 1),
                      format_number(e.angle_limits(j, 1)) + " rad");
      if (!same(m.cable_phase[j], e.cable_phase[j]))
        return differ("cables.phase_deg",
                      format_number(m.cable_phase[j]) + " rad at section " + std::to_string(j + 1),
                      format_number(e.cable_phase[j]) + " rad");
    }
    if (!same(m.cable_radius, e.cable_radius))
      return differ("cables.radius_mm", format_number(m.cable_radius), format_number(e.cable_radius));
    if (!same(m.disc_offset, e.disc_offset))
      return differ("cables.disc_offset_mm", format_number(m.disc_offset), format_number(e.disc_offset));
    if (!same(m.rail_stroke, e.rail_stroke))
      return differ("rail.stroke_mm", format_number(m.rail_stroke), format_number(e.rail_stroke));
    if (!same(m.cable_lead, e.cable_lead))
      return differ("drives.cable_lead_mm", format_number(m.cable_lead), format_number(e.cable_lead));
    if (!same(m.feed_lead, e.feed_lead))
      return differ("drives.feed_lead_mm", format_number(m.feed_lead), format_number(e.feed_lead));
    if (!same(m.counts_per_rev, e.counts_per_rev))
      return differ("drives.counts_per_rev", format_number(m.counts_per_rev),
                    format_number(e.counts_per_rev));
    for (int a = 0; a < m.axes(); ++a)
      if (m.axis_direction[a] != e.axis_direction[a])
        return differ(a == m.feed_axis() ? "drives.feed_direction" : "drives.cable_direction",
                      std::to_string(m.axis_direction[a]) + " on axis " + std::to_string(a),
                      std::to_string(e.axis_direction[a]));
    return true;
  }

  // -- the header ----------------------------------------------------------------------------------

  // The current line must be "key = value" with the given key.
  bool expect_key(const char* key, std::string& value) {
    if (at_end_)
      return fail(line_, key, std::string("expected '") + key + " = ...', got the end of the file");
    std::string got;
    if (!key_value(got, value) || got != key)
      return fail(line_, key, std::string("expected '") + key + " = ...', got '" + excerpt(text_) + "'");
    return true;
  }

  bool integers(const char* key, const std::string& value, int count, Counts& out) {
    const std::vector<std::string> words = split(value);
    if (static_cast<int>(words.size()) != count)
      return fail(line_, key,
                  "expected " + std::to_string(count) + " values (one per axis), got " +
                      std::to_string(words.size()));
    out.resize(count);
    for (int a = 0; a < count; ++a)
      if (!parse_integer(words[a], out[a]))
        return fail(line_, std::string(key) + "[" + std::to_string(a) + "]",
                    "expected a whole number, got '" + excerpt(words[a]) + "'");
    return true;
  }

  bool derived(const char* key, const Counts& file, const Counts& implied, const char* from) {
    for (Eigen::Index a = 0; a < file.size(); ++a)
      if (file[a] != implied[a])
        return fail(line_, std::string(key) + "[" + std::to_string(a) + "]",
                    std::to_string(file[a]) + " but " + from + " give " + std::to_string(implied[a]));
    return true;
  }

  bool header() {
    const Manipulator& m = plan_.manipulator;
    const int axes = m.axes();
    std::string value;
    std::int64_t count = 0;
    if (!expect_key("axes", value)) return false;
    if (!parse_integer(value, count))
      return fail(line_, "axes", "expected a whole number, got '" + excerpt(value) + "'");
    if (count != axes)
      return fail(
          line_, "axes",
          value + " but the manipulator has " + std::to_string(axes) + " axes (3 cables per section + feed)");
    Counts file;
    next_line();
    if (!expect_key("node_ids", value) || !integers("node_ids", value, axes, file)) return false;
    if (!derived("node_ids", file, m.node_id.cast<std::int64_t>(), "the manipulator's node ids"))
      return false;
    // (check_expected_arm has made sure the arm has as many axes.)
    if (options_.expected &&
        !derived("node_ids", file, options_.expected->node_id.cast<std::int64_t>(), "the drives of this arm"))
      return false;
    next_line();
    if (!expect_key("units", value)) return false;
    if (split(value) != split(units_line))
      return fail(line_, "units", "expected '" + std::string(units_line) + "', got '" + excerpt(value) + "'");
    next_line();
    if (!expect_key("min_position", value) || !integers("min_position", value, axes, file) ||
        !derived("min_position", file, plan_.limits.min_position, "the joint limits"))
      return false;
    next_line();
    if (!expect_key("max_position", value) || !integers("max_position", value, axes, file) ||
        !derived("max_position", file, plan_.limits.max_position, "the joint limits"))
      return false;
    next_line();
    if (!expect_key("max_velocity", value) || !integers("max_velocity", value, axes, file) ||
        !derived("max_velocity", file, plan_.limits.max_velocity, "the drive limits of the manipulator"))
      return false;
    next_line();
    if (!expect_key("max_acceleration", value) || !integers("max_acceleration", value, axes, file) ||
        !derived("max_acceleration", file, plan_.limits.max_acceleration,
                 "the drive limits of the manipulator"))
      return false;
    next_line();
    if (!expect_key("end_tolerance_s", value)) return false;
    double tolerance = 0;
    const RealKind kind = parse_real(value, tolerance);
    if (kind != RealKind::number || !(tolerance > 0) || !(tolerance <= max_end_tolerance_s))
      return fail(line_, "end_tolerance_s",
                  "expected a finite time > 0 s and <= 0.1 s, got '" + excerpt(value) + "'");
    plan_.limits.end_tolerance = tolerance;
    const std::string invalid = validation_error(m, plan_.limits);
    if (!invalid.empty()) return fail(line_, "end_tolerance_s", invalid);
    next_line();
    if (!expect_key("steps", value)) return false;
    if (!parse_integer(value, count) || count < 1 || count > max_plan_steps)
      return fail(line_, "steps",
                  "expected a whole number of steps, 1 .. " + std::to_string(max_plan_steps) + ", got '" +
                      excerpt(value) + "'");
    steps_ = static_cast<int>(count);
    steps_line_ = line_;
    next_line();
    if (!expect_key("columns", value)) return false;
    names_ = column_names(m.sections());
    const std::vector<std::string> got = split(value);
    if (got.size() != names_.size())
      return fail(line_, "columns",
                  "expected " + std::to_string(names_.size()) + " names, got " + std::to_string(got.size()));
    for (size_t c = 0; c < got.size(); ++c)
      if (got[c] != names_[c])
        return fail(line_, "columns",
                    "column " + std::to_string(c + 1) + " is '" + excerpt(got[c]) + "', expected '" +
                        names_[c] + "'");
    return true;
  }

  // -- the steps -----------------------------------------------------------------------------------

  bool steps() {
    const Manipulator& m = plan_.manipulator;
    const int axes = m.axes(), M = steps_;
    int capacity = 0;
    MotionWorkspace ws(m);
    Counts targets(axes);
    int s = 0;
    while (next_line()) {
      if (s >= M)
        return fail(line_, "step",
                    "more step lines than 'steps = " + std::to_string(M) + "' (line " +
                        std::to_string(steps_line_) + ")");
      if (s == capacity) reserve(capacity = std::min(M, std::max(64, 2 * capacity)));
      if (!step_line(s, ws, targets)) return false;
      ++s;
    }
    if (s < M)
      return fail(steps_line_, "steps",
                  std::to_string(M) + " but the file has " + std::to_string(s) + " step lines");
    return true;
  }

  // Room for `steps` step rows, keeping the rows read (storage grows with the lines read).
  void reserve(int steps) {
    const int axes = plan_.manipulator.axes(), n = plan_.manipulator.sections();
    plan_.duration.conservativeResize(steps);
    plan_.base.conservativeResize(steps);
    plan_.target.conservativeResize(steps, axes);
    plan_.velocity.conservativeResize(steps, axes);
    plan_.acceleration.conservativeResize(steps, axes);
    plan_.angles.conservativeResize(steps, 2 * n);
  }

  bool step_line(int s, MotionWorkspace& ws, Counts& targets) {
    const Manipulator& m = plan_.manipulator;
    const DriveLimits& limits = plan_.limits;
    const int axes = m.axes(), n = m.sections();
    const std::vector<std::string> words = split(text_);
    if (words.size() != names_.size())
      return fail(
          line_, "columns",
          "expected " + std::to_string(names_.size()) + " values, got " + std::to_string(words.size()));
    size_t c = 0;
    const auto whole = [&](std::int64_t& out) {
      if (parse_integer(words[c], out)) return true;
      return fail(line_, names_[c], "expected a whole number, got '" + excerpt(words[c]) + "'");
    };
    const auto real = [&](double& out) {
      const RealKind kind = parse_real(words[c], out);
      if (kind == RealKind::number) return true;
      return fail(line_, names_[c],
                  kind == RealKind::non_finite ? "expected a finite number, got '" + excerpt(words[c]) + "'"
                                               : "expected a number, got '" + excerpt(words[c]) + "'");
    };
    std::int64_t index = 0;
    if (!whole(index)) return false;
    if (index != s)
      return fail(line_, "step",
                  words[c] + ": expected " + std::to_string(s) + " (steps are numbered 0, 1, ... in order)");
    ++c;
    double duration = 0;
    if (!real(duration)) return false;
    if (!(duration >= 0)) return fail(line_, "duration_s", words[c] + ": expected a duration >= 0 s");
    plan_.duration[s] = duration;
    ++c;
    for (int a = 0; a < axes; ++a, ++c) {
      std::int64_t& t = plan_.target(s, a);
      if (!whole(t)) return false;
      if (t < limits.min_position[a] || t > limits.max_position[a])
        return fail(line_, names_[c],
                    words[c] + " outside the software position limits [" +
                        std::to_string(limits.min_position[a]) + ", " +
                        std::to_string(limits.max_position[a]) + "]");
    }
    for (int which = 0; which < 2; ++which)
      for (int a = 0; a < axes; ++a, ++c) {
        std::int64_t& x = which == 0 ? plan_.velocity(s, a) : plan_.acceleration(s, a);
        if (!whole(x)) return false;
        const std::int64_t hi = which == 0 ? limits.max_velocity[a] : limits.max_acceleration[a];
        if (x < 0 || x > hi)
          return fail(line_, names_[c],
                      words[c] + ": expected 0 .. " + std::to_string(hi) +
                          (which == 0 ? " counts/s" : " counts/s^2") + " (the drive limit)");
      }
    double& base = plan_.base[s];
    if (!real(base)) return false;
    if (!(base >= 0 && base <= m.rail_stroke))
      return fail(line_, "base_mm",
                  words[c] + ": expected 0 .. " + format_number(m.rail_stroke) + " mm (the rail)");
    ++c;
    for (int j = 0; j < n; ++j)
      for (int axis = 0; axis < 2; ++axis, ++c) {
        double& q = plan_.angles(s, 2 * j + axis);
        if (!real(q)) return false;
      }
    const Eigen::Map<const Angles> q = plan_.angles_of(s);
    const LimitViolation violation = check_limits(m, q);
    if (!violation.ok()) {
      const std::string joint = std::to_string(violation.joint);
      const std::string field = (violation.axis == Axis::yaw ? "alpha_" : "theta_") + joint;
      return fail(line_, field,
                  format_number(violation.value) + " rad beyond the " + axis_name(violation.axis) +
                      " limit " + format_number(violation.limit) + " rad of joint " + joint);
    }
    if (options_.verify_arrangements) {
      const MotionResult r = arrangement_targets(m, limits, ws, q, base, targets);
      (void)r;  // targets outside the limits were refused above; the comparison below decides
      for (int a = 0; a < axes; ++a)
        if (targets[a] != plan_.target(s, a))
          return fail(line_, "target[" + std::to_string(a) + "]",
                      std::to_string(plan_.target(s, a)) +
                          " but the arrangement (base_mm and the angles through " +
                          "the cable model and drive scaling) gives " + std::to_string(targets[a]));
    }
    return profiles(s);
  }

  bool profiles(int s) {
    const DriveLimits& limits = plan_.limits;
    const int axes = plan_.manipulator.axes();
    const double duration = plan_.duration[s];
    const auto column = [&](const char* what, int a) {
      return std::string(what) + "[" + std::to_string(a) + "]";
    };
    int moving = 0;
    for (int a = 0; a < axes; ++a) {
      const std::int64_t v = plan_.velocity(s, a), acc = plan_.acceleration(s, a);
      const std::int64_t d = s == 0 ? 0 : plan_.target(s, a) - plan_.target(s - 1, a);
      if (d == 0) {
        const char* why = s == 0 ? "step 0 is the start and moves nothing: expected 0"
                                 : "the axis does not move in this step: expected 0";
        if (v != 0) return fail(line_, column("velocity", a), std::to_string(v) + ": " + why);
        if (acc != 0) return fail(line_, column("acceleration", a), std::to_string(acc) + ": " + why);
        continue;
      }
      ++moving;
      const std::string moves = "the axis moves " + std::to_string(std::abs(d)) + " counts: expected 1 .. ";
      if (v < 1)
        return fail(line_, column("velocity", a), "0: " + moves + std::to_string(limits.max_velocity[a]));
      if (acc < 1)
        return fail(line_, column("acceleration", a),
                    "0: " + moves + std::to_string(limits.max_acceleration[a]));
    }
    if (moving == 0) {
      if (duration != 0)
        return fail(line_, "duration_s",
                    format_fixed6(duration) + ": no axis moves in this step, expected 0");
      return true;
    }
    if (!(duration > 0))
      return fail(line_, "duration_s", "0: axes move in this step, expected a duration > 0 s");
    const double tolerance = limits.end_tolerance;
    for (int a = 0; a < axes; ++a) {
      const std::int64_t d = plan_.target(s, a) - plan_.target(s - 1, a);
      if (d == 0) continue;
      const std::int64_t v = plan_.velocity(s, a), acc = plan_.acceleration(s, a);
      const double end = profile_duration(d, v, acc);
      if (end > duration + tolerance)
        return fail(line_, column("velocity", a),
                    "the axis ends at " + format_fixed6(end) + " s (velocity " + std::to_string(v) +
                        ", acceleration " + std::to_string(acc) + "), after the step's duration_s " +
                        format_fixed6(duration) + " + end_tolerance_s");
      std::int64_t better_v = 0, better_a = 0;
      if (end < duration - tolerance &&
          find_profile_ending_within(d, duration - tolerance, duration + tolerance, limits.max_velocity[a],
                                     limits.max_acceleration[a], better_v, better_a))
        return fail(line_, column("velocity", a),
                    "the axis ends at " + format_fixed6(end) +
                        " s, more than end_tolerance_s before the step's " + format_fixed6(duration) +
                        " s (velocity " + std::to_string(better_v) + " and acceleration " +
                        std::to_string(better_a) + " would end within it)");
    }
    return true;
  }

  std::istream& in_;
  Plan& plan_;
  const PlanReadOptions& options_;
  std::string raw_, text_;
  int line_ = 0;
  bool at_end_ = false;
  PlanError error_;
  int key_line_[manipulator_key_count] = {};
  Value values_[manipulator_key_count];
  int steps_ = 0, steps_line_ = 0;
  std::vector<std::string> names_;
};

}  // namespace detail::plan_text

/// Reads and validates a plan; on error `plan` is unspecified and the error names the line and
/// the field at fault.
inline PlanError read_plan(std::istream& in, Plan& plan, const PlanReadOptions& options = {}) {
  detail::plan_text::Reader reader(in, plan, options);
  return reader.run();
}

/// `read_plan` from a file; an unreadable file is an error at line 0.
inline PlanError read_plan_file(const std::string& path, Plan& plan, const PlanReadOptions& options = {}) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {0, "file", "cannot open '" + path + "'"};
  return read_plan(in, plan, options);
}

/// Writes `plan` in format version 1: the exact bytes the Python writer produces for the same
/// plan (so a plan read and written again is unchanged).
inline void write_plan(std::ostream& out, const Plan& plan) {
  namespace text = detail::plan_text;
  const Manipulator& m = plan.manipulator;
  const int axes = m.axes(), steps = plan.steps();
  const auto row = [&](const char* key, const Counts& values) {
    out << key << " =";
    for (Eigen::Index a = 0; a < values.size(); ++a) out << ' ' << values[a];
    out << '\n';
  };
  out << plan_format_name << ' ' << plan_format_version << '\n';
  for (const char* line : text::comment_lines) out << line << '\n';
  for (const auto& [key, value] : plan.manipulator_entries)
    out << "manipulator." << key << " = " << value << '\n';
  out << "axes = " << axes << '\n';
  row("node_ids", m.node_id.cast<std::int64_t>());
  out << "units = " << text::units_line << '\n';
  row("min_position", plan.limits.min_position);
  row("max_position", plan.limits.max_position);
  row("max_velocity", plan.limits.max_velocity);
  row("max_acceleration", plan.limits.max_acceleration);
  out << "end_tolerance_s = " << text::format_fixed6(plan.limits.end_tolerance) << '\n';
  out << "steps = " << steps << '\n';
  out << "columns =";
  for (const std::string& name : text::column_names(m.sections())) out << ' ' << name;
  out << '\n';
  for (int s = 0; s < steps; ++s) {
    out << s << ' ' << text::format_fixed6(plan.duration[s]);
    for (const CountMatrix* block : {&plan.target, &plan.velocity, &plan.acceleration})
      for (int a = 0; a < axes; ++a) out << ' ' << (*block)(s, a);
    out << ' ' << text::format_exact(plan.base[s]);
    for (Eigen::Index c = 0; c < plan.angles.cols(); ++c) out << ' ' << text::format_exact(plan.angles(s, c));
    out << '\n';
  }
}

/// Fills the steps of `plan` (whose manipulator and limits are set, e.g. by reading a plan)
/// from arrangements: `angles` steps x 2N (alpha_1, theta_1, ...), `base` per step. Step 0 is
/// the start; every later step is synchronised from the one before. Fails on the first
/// arrangement outside the limits, naming its step (as `line`) and axis.
inline PlanError set_arrangements(Plan& plan, const StepAngles& angles, const Eigen::VectorXd& base) {
  const Manipulator& m = plan.manipulator;
  const int steps = static_cast<int>(base.size()), axes = m.axes();
  if (angles.rows() != steps || angles.cols() != 2 * m.sections())
    return {0, "angles",
            "expected " + std::to_string(steps) + " x " + std::to_string(2 * m.sections()) + ", got " +
                std::to_string(angles.rows()) + " x " + std::to_string(angles.cols())};
  plan.angles = angles.array() + 0.0;  // -0 is written as 0
  plan.base = base.array() + 0.0;
  plan.duration.resize(steps);
  plan.target.resize(steps, axes);
  plan.velocity.resize(steps, axes);
  plan.acceleration.resize(steps, axes);
  MotionWorkspace ws(m);
  StepSetpoints out(m);
  Counts from(axes);
  for (int s = 0; s < steps; ++s) {
    const LimitViolation violation = check_limits(m, plan.angles_of(s));
    if (!violation.ok())
      return {
          s, std::string(violation.axis == Axis::yaw ? "alpha_" : "theta_") + std::to_string(violation.joint),
          "beyond the joint limits"};
    MotionResult r = arrangement_targets(m, plan.limits, ws, plan.angles_of(s), base[s], out.target);
    if (!r.ok())
      return {s, r.axis >= 0 ? "target[" + std::to_string(r.axis) + "]" : "angles", status_name(r.status)};
    if (s == 0) from = out.target;
    r = synchronize(plan.limits, from, out.target, out.velocity, out.acceleration);
    plan.duration[s] = r.duration;
    plan.target.row(s) = out.target.transpose();
    plan.velocity.row(s) = out.velocity.transpose();
    plan.acceleration.row(s) = out.acceleration.transpose();
    from = out.target;
  }
  return {};
}

}  // namespace serpentine
