#pragma once
// The plan file reader. `read_plan` validates everything before anything moves and names the
// line and the field at fault: the format and version, every manipulator key (TOML values, built
// by the manipulator description's own rules, manipulator_description.hpp), the header lines
// against what the manipulator implies (axes, node ids, software position limits, drive limits),
// every column of every step (whole numbers where counts are due, finite numbers, targets within
// the software limits, velocities and accelerations within the drive limits, angles within the
// joint limits, base on the rail), the targets against the arrangement, the profiles against the
// step's duration, and (version 2) the motion: its parameters, and every step's time_s and the
// motion_duration_s against the times plan_timing.hpp computes (within one SYNC period for a
// continuous motion, 1 us for stop and go). Version 1 files read as stop-and-go plans. Bounds: at most
// max_sections sections, node ids 1..127 (a plan is for drives on one bus), at most max_plan_steps steps;
// storage grows with the step lines read. Text from the file in a message is an excerpt() (escaped, cut).
// Reading allocates (it is setup code); the plan it fills holds every step in fixed arrays for the control
// loop.

#include <algorithm>
#include <fstream>
#include <istream>
#include <string>
#include <vector>

#include "serpentine/kinematics.hpp"
#include "serpentine/manipulator_toml.hpp"
#include "serpentine/plan_format.hpp"
#include "serpentine/plan_timing.hpp"

namespace serpentine {

namespace detail::plan_text {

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
    if (!timing()) return error_;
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
    if (version < 1 || version > plan_format_version)
      return fail(line_, "version",
                  "unknown version " + words[1] + " (this reader knows 1 .. " +
                      std::to_string(plan_format_version) + ")");
    plan_.version = static_cast<int>(version);
    return true;
  }

  // -- the manipulator ---------------------------------------------------------------------------

  bool manipulator_block() {
    plan_.manipulator_entries.clear();
    for (int i = 0; i < description_key_count; ++i) key_line_[i] = 0;
    while (next_line()) {
      std::string key, value;
      if (!key_value(key, value) || key.rfind("manipulator.", 0) != 0) break;
      const std::string short_key = key.substr(12);
      const std::size_t dot = short_key.find('.');
      const int index = dot == std::string::npos
                            ? -1
                            : description_file_key_index(short_key.substr(0, dot), short_key.substr(dot + 1));
      if (index < 0)
        return fail(line_, excerpt(key),
                    "unknown manipulator key (the plan format knows the keys of the manipulator "
                    "description: [arm], [joints], [cables], [rail], [drives], [encoders])");
      if (key_line_[index] != 0)
        return fail(line_, key, "given twice (first on line " + std::to_string(key_line_[index]) + ")");
      std::string why;
      if (!parse_description_value(value, values_[index], why)) return fail(line_, key, why);
      key_line_[index] = line_;
      plan_.manipulator_entries.emplace_back(short_key, value);
    }
    const int end_line = line_;
    for (int i = 0; i < description_key_count; ++i)
      if (key_line_[i] == 0 && i != key_total_bend_limit)
        return fail(end_line, key_field(i),
                    at_end_ ? "missing, and the file ends"
                            : "missing (every manipulator key but "
                              "joints.total_bend_limit_deg is required)");
    return build_manipulator(end_line) && check_expected_arm();
  }

  // Field and line of manipulator key `i`.
  static std::string key_field(int i) {
    return std::string("manipulator.") + description_keys[i].table + "." + description_keys[i].key;
  }
  bool key_fail(int i, const std::string& message) { return fail(key_line_[i], key_field(i), message); }

  // The manipulator by the description's rules (node ids 1..127: a plan is for drives on one
  // bus), then the drive limits in counts it implies.
  bool build_manipulator(int end_line) {
    DescriptionValues given{};
    for (int i = 0; i < description_key_count; ++i)
      if (key_line_[i] != 0) given[static_cast<std::size_t>(i)] = &values_[i];
    Manipulator& m = plan_.manipulator;
    const DescriptionError e =
        serpentine::build_manipulator(given, DescriptionUnits::file, m, largest_node_id);
    if (!e.ok()) return e.key < 0 ? fail(end_line, "manipulator", e.message()) : key_fail(e.key, e.message());
    const DriveSpeeds& speeds = m.speeds;
    // Drive limits in counts, rounded down; every one must be at least 1.
    plan_.limits.max_velocity.resize(m.axes());
    plan_.limits.max_acceleration.resize(m.axes());
    for (int axis = 0; axis < m.axes(); ++axis) {
      const bool feed = axis == m.feed_axis();
      const double per_mm = std::abs(counts_per_mm(m, axis));
      const double v = std::floor((feed ? speeds.feed_max_velocity : speeds.cable_max_velocity) * per_mm);
      const double a =
          std::floor((feed ? speeds.feed_max_acceleration : speeds.cable_max_acceleration) * per_mm);
      const int v_key = feed ? key_feed_max_velocity : key_cable_max_velocity;
      const int a_key = feed ? key_feed_max_acceleration : key_cable_max_acceleration;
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
      const std::string name = key;
      const std::size_t dot = name.find('.');
      const int i = description_file_key_index(name.substr(0, dot), name.substr(dot + 1));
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
    if (!motion()) return false;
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
    names_ = column_names(m.sections(), plan_.version);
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

  // Version 2: `motion`, a continuous motion's parameters, `motion_duration_s` (version 1: stop
  // and go, the times summed from the durations after the steps).
  bool motion() {
    plan_.motion = PlanMotion::stop_and_go;
    plan_.stream = StreamOptions{};
    if (plan_.version < 2) return true;
    std::string value;
    next_line();
    if (!expect_key("motion", value)) return false;
    if (value == "continuous")
      plan_.motion = PlanMotion::continuous;
    else if (value != "stop_and_go")
      return fail(line_, "motion", "expected stop_and_go or continuous, got '" + excerpt(value) + "'");
    if (plan_.motion == PlanMotion::continuous) {
      StreamOptions& o = plan_.stream;
      std::int64_t whole = 0;
      next_line();
      if (!expect_key("sync_period_s", value)) return false;
      if (parse_real(value, o.period) != RealKind::number) o.period = -1;
      if (const std::string why = sync_period_error(o.period); !why.empty())
        return fail(line_, "sync_period_s", "'" + excerpt(value) + "': " + why);
      next_line();
      if (!expect_key("stream_grid", value)) return false;
      if (!parse_integer(value, whole)) whole = -1;
      if (const std::string why = stream_grid_error(whole); !why.empty())
        return fail(line_, "stream_grid", "'" + excerpt(value) + "': " + why);
      o.grid = static_cast<int>(whole);
      next_line();
      if (!expect_key("stream_margin", value)) return false;
      if (parse_real(value, o.margin) != RealKind::number) o.margin = -1;
      if (const std::string why = stream_margin_error(o.margin); !why.empty())
        return fail(line_, "stream_margin", "'" + excerpt(value) + "': " + why);
      next_line();
      if (!expect_key("stream_capacity", value)) return false;
      if (!parse_integer(value, whole)) whole = -1;
      if (const std::string why = stream_capacity_error(whole, o.grid); !why.empty())
        return fail(line_, "stream_capacity", "'" + excerpt(value) + "': " + why);
      o.capacity = static_cast<int>(whole);
    }
    next_line();
    if (!expect_key("motion_duration_s", value)) return false;
    if (parse_real(value, plan_.motion_duration) != RealKind::number || !(plan_.motion_duration >= 0))
      return fail(line_, "motion_duration_s", "expected a finite time >= 0 s, got '" + excerpt(value) + "'");
    duration_line_ = line_;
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
    plan_.time.conservativeResize(steps);
    step_lines_.resize(static_cast<std::size_t>(steps));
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
    step_lines_[static_cast<std::size_t>(s)] = line_;
    if (plan_.version >= 2) {
      if (!real(plan_.time[s])) return false;
      ++c;
    }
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

  // The times of the motion against what it gives (plan_timing.hpp). Version 1 files have none:
  // they get the stop-and-go times.
  bool timing() {
    PlanTiming expected;
    double tolerance = 1e-6;  // stop and go: the file's %.6f
    if (plan_.motion == PlanMotion::continuous) {
      try {
        expected = continuous_timing(plan_.limits, plan_.target, plan_.stream);
      } catch (const std::exception& e) {
        return fail(duration_line_, "motion_duration_s", e.what());
      }
      tolerance = plan_.stream.period;
    } else {
      expected = stop_and_go_timing(plan_.duration);
    }
    if (plan_.version < 2) {
      plan_.time = expected.time;
      plan_.motion_duration = expected.duration;
      return true;
    }
    const char* how =
        plan_.motion == PlanMotion::continuous
            ? " s (the continuous motion through the steps' targets), more than one sync_period_s apart"
            : " s (the durations summed), more than 1e-6 s apart";
    for (int s = 0; s < plan_.steps(); ++s)
      if (!(std::abs(plan_.time[s] - expected.time[s]) <= tolerance))
        return fail(step_lines_[static_cast<std::size_t>(s)], "time_s",
                    format_fixed6(plan_.time[s]) + " but the motion passes step " + std::to_string(s) +
                        " at " + format_fixed6(expected.time[s]) + how);
    if (!(std::abs(plan_.motion_duration - expected.duration) <= tolerance))
      return fail(duration_line_, "motion_duration_s",
                  format_fixed6(plan_.motion_duration) + " but the motion ends at " +
                      format_fixed6(expected.duration) + how);
    return true;
  }

  std::istream& in_;
  Plan& plan_;
  const PlanReadOptions& options_;
  std::string raw_, text_;
  int line_ = 0;
  bool at_end_ = false;
  PlanError error_;
  int key_line_[description_key_count] = {};
  DescriptionValue values_[description_key_count];
  int steps_ = 0, steps_line_ = 0, duration_line_ = 0;
  std::vector<int> step_lines_;  // the line of every step read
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

}  // namespace serpentine
