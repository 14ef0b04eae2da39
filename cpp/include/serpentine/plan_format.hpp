#pragma once
// The plan file (format "serpentine-plan", version 1): a versioned, self-describing text file
// of CiA 402 profile-position set-points, one line per step, with the manipulator it was made
// for and the arrangement of every step (serpentine.plan's docstring is the format's reference).
// This header holds what the reader (plan_reader.hpp) and the writer (plan_writer.hpp) share:
// the format's constants, the plan, the error, and the number and line syntax.

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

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

inline constexpr const char* units_line = "counts counts/s counts/s^2 s mm rad";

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

}  // namespace detail::plan_text

}  // namespace serpentine
