#pragma once
// The plan file (format "serpentine-plan", version 2; version 1 is still read): a versioned,
// self-describing text file of CiA 402 set-points, one line per step, with the manipulator it was
// made for, the arrangement of every step, and how the arm moves through them: stop and go (a
// profile-position trapezoid per step, rest to rest) or continuously (the set-point stream of
// setpoint_stream.hpp through every step's targets, with its parameters and the time it passes
// each step). serpentine.plan's docstring is the format's reference.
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
#include "serpentine/setpoint_stream.hpp"

namespace serpentine {

inline constexpr const char* plan_format_name = "serpentine-plan";
/// The version writers write; readers also read every version from 1 on.
inline constexpr int plan_format_version = 2;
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

/// How the arm moves through the steps of a plan.
enum class PlanMotion : std::uint8_t {
  /// Every step a profile-position move from rest to rest (design §7.2): the arm stops at every
  /// step. What version 1 files hold, and the fallback for drives without cyclic synchronous
  /// position.
  stop_and_go,
  /// Without stopping: the set-point stream (setpoint_stream.hpp) with the plan's StreamOptions
  /// through every step's targets, one 0x607A per SYNC period (design §15).
  continuous,
};

inline const char* motion_name(PlanMotion motion) noexcept {
  return motion == PlanMotion::continuous ? "continuous" : "stop_and_go";
}

/// The bounds of the continuous motion's parameters in a plan file.
/// The SYNC period in whole milliseconds, 1 .. 255 ms: the controller writes it to 0x60C2:1
/// (interpolation time period, UNSIGNED8 with index -3: ms).
inline constexpr double min_sync_period_s = 1e-3, max_sync_period_s = 0.255;
inline constexpr int max_stream_capacity = 4096, max_stream_grid = 4096;
/// capacity * grid: the stream holds that many phase-plane grid points (memory and the time of
/// one backward pass).
inline constexpr int max_stream_grid_points = 65536;

/// A motion plan: the manipulator, the drive limits, how the arm moves, then per step (rows) the
/// duration, the time the motion passes it, the set-points of every axis (columns: 3N cables
/// section-major, then the feed) and the arrangement. Step 0 is the start: nothing moves.
struct Plan {
  /// The format version the plan was read from, and that write_plan writes: 1 only for a
  /// stop-and-go plan (a version 1 file read and written again is unchanged).
  int version = plan_format_version;
  /// The manipulator keys as written (key without "manipulator.", value text), in file order.
  std::vector<std::pair<std::string, std::string>> manipulator_entries;
  /// The arm as the file describes it; its `speeds` are the description's mm/s and mm/s^2, of
  /// which `limits` are the whole counts.
  Manipulator manipulator;
  DriveLimits limits;
  PlanMotion motion = PlanMotion::stop_and_go;
  /// Continuous motion: the stream's parameters; `period` is the SYNC period (one set-point each).
  /// Unused by stop-and-go.
  StreamOptions stream;
  /// s: when the motion has passed every step and is at rest (stop-and-go: the sum of the
  /// durations).
  double motion_duration = 0;
  /// s, per step: when the motion passes it (stop-and-go: when the step ends, the durations
  /// summed; continuous: the end of the SYNC period in which the stream passes its targets).
  Eigen::VectorXd time;
  Eigen::VectorXd duration;  ///< s, per step: its profile-position move (both motions)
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

/// Why a continuous motion's parameter cannot be in a plan file, or "" (a NaN or -1 for a value
/// that is not a number).
inline std::string sync_period_error(double period) {
  const double ms = period * 1e3;
  if (!(period >= min_sync_period_s - 1e-12 && period <= max_sync_period_s + 1e-12) ||
      std::abs(ms - std::round(ms)) > 1e-9)
    return "expected a SYNC period of whole milliseconds, 0.001 .. 0.255 s (0x60C2:1 is in ms)";
  return {};
}
inline std::string stream_grid_error(std::int64_t grid) {
  if (grid < 1 || grid > max_stream_grid)
    return "expected 1 .. " + std::to_string(max_stream_grid) + " grid points per segment";
  return {};
}
inline std::string stream_margin_error(double margin) {
  if (!(margin > 0 && margin <= 1)) return "expected a share of the limits, 0 < margin <= 1";
  return {};
}
inline std::string stream_capacity_error(std::int64_t capacity, std::int64_t grid) {
  // 3 at least: the path to a waypoint is final once the one after it is held, so a window of 2
  // would never move.
  if (capacity < 3 || capacity > max_stream_capacity)
    return "expected 3 .. " + std::to_string(max_stream_capacity) + " waypoints";
  if (capacity * grid > max_stream_grid_points)
    return "with stream_grid " + std::to_string(grid) + ", expected at most " +
           std::to_string(max_stream_grid_points / grid) + " waypoints (" +
           std::to_string(max_stream_grid_points) + " grid points in the window)";
  return {};
}

inline constexpr const char* units_line = "counts counts/s counts/s^2 s mm rad";

/// The comment lines of version 1 files (writers of version 1 plans write them again).
inline const char* comment_lines_v1[] = {
    "# serpentine motion plan. Header lines are `key = value`; manipulator.* is the manipulator",
    "# description (its TOML keys, file units mm and degrees). One line per step after `columns`:",
    "# step, duration_s, then per axis (3N cables section-major, then the feed) the absolute",
    "# target, profile velocity and profile acceleration (= deceleration), then the arrangement",
    "# (base_mm, alpha_j and theta_j rad). Step 0 is the start and moves nothing; step s moves",
    "# every axis from its step s-1 target, rest to rest, all axes ending together after",
    "# duration_s. An axis that does not move has velocity 0 and acceleration 0.",
};

inline const char* comment_lines[] = {
    "# serpentine motion plan. Header lines are `key = value`; manipulator.* is the manipulator",
    "# description (its TOML keys, file units mm and degrees). `motion` says how the arm moves:",
    "# stop_and_go (every step from rest to rest) or continuous (the set-point stream with the",
    "# sync_period_s and stream_* parameters through every step's targets, without stopping).",
    "# One line per step after `columns`: step, duration_s (its rest-to-rest move), time_s (when",
    "# the motion passes the step), then per axis (3N cables section-major, then the feed) the",
    "# absolute target, profile velocity and profile acceleration (= deceleration), then the",
    "# arrangement (base_mm, alpha_j and theta_j rad). Step 0 is the start and moves nothing;",
    "# stop and go, step s moves every axis from its step s-1 target, rest to rest, all axes",
    "# ending together after duration_s. An axis that does not move has velocity 0 and",
    "# acceleration 0.",
};

/// The step columns of a file of `version` (version 2 adds time_s).
inline std::vector<std::string> column_names(int sections, int version = plan_format_version) {
  const int axes = cables_per_section * sections + 1;
  std::vector<std::string> names{"step", "duration_s"};
  if (version >= 2) names.push_back("time_s");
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

/// The shortest decimal that reads back as x (0.97, not 0.96999999999999997).
inline std::string format_short(double x) {
  char buffer[64];
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(buffer, sizeof buffer, "%.*g", digits, x);
    if (std::strtod(buffer, nullptr) == x) break;
  }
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
