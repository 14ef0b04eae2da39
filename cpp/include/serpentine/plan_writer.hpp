#pragma once
// The plan file writer, and the steps of a plan from its arrangements: the bytes every face
// writes (serpentine.plan calls it), which the reader (plan_reader.hpp) reads back unchanged.

#include <ostream>
#include <stdexcept>
#include <string>
#include <utility>

#include "serpentine/manipulator_toml.hpp"
#include "serpentine/plan_format.hpp"
#include "serpentine/plan_timing.hpp"

namespace serpentine {

/// Writes `plan` (serpentine.plan writes through it too) in format version 2, or 1 when it was
/// read from a version 1 file and moves stop and go, so that a plan read and written again is
/// unchanged. Its `time` must hold one time per step (set_plan_motion, set_arrangements and the
/// reader fill it): std::invalid_argument otherwise.
inline void write_plan(std::ostream& out, const Plan& plan) {
  namespace text = detail::plan_text;
  const Manipulator& m = plan.manipulator;
  const int axes = m.axes(), steps = plan.steps();
  const int version = plan.version == 1 && plan.motion == PlanMotion::stop_and_go ? 1 : plan_format_version;
  if (version >= 2 && plan.time.size() != steps)
    throw std::invalid_argument("write_plan: expected a time per step (" + std::to_string(steps) + "), got " +
                                std::to_string(plan.time.size()));
  const auto row = [&](const char* key, const Counts& values) {
    out << key << " =";
    for (Eigen::Index a = 0; a < values.size(); ++a) out << ' ' << values[a];
    out << '\n';
  };
  out << plan_format_name << ' ' << version << '\n';
  if (version == 1)
    for (const char* line : text::comment_lines_v1) out << line << '\n';
  else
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
  if (version >= 2) {
    out << "motion = " << motion_name(plan.motion) << '\n';
    if (plan.motion == PlanMotion::continuous) {
      out << "sync_period_s = " << text::format_fixed6(plan.stream.period) << '\n';
      out << "stream_grid = " << plan.stream.grid << '\n';
      out << "stream_margin = " << text::format_short(plan.stream.margin) << '\n';
      out << "stream_capacity = " << plan.stream.capacity << '\n';
    }
    out << "motion_duration_s = " << text::format_fixed6(plan.motion_duration) << '\n';
  }
  out << "steps = " << steps << '\n';
  out << "columns =";
  for (const std::string& name : text::column_names(m.sections(), version)) out << ' ' << name;
  out << '\n';
  for (int s = 0; s < steps; ++s) {
    out << s << ' ' << text::format_fixed6(plan.duration[s]);
    if (version >= 2) out << ' ' << text::format_fixed6(plan.time[s]);
    for (const CountMatrix* block : {&plan.target, &plan.velocity, &plan.acceleration})
      for (int a = 0; a < axes; ++a) out << ' ' << (*block)(s, a);
    out << ' ' << text::format_exact(plan.base[s]);
    for (Eigen::Index c = 0; c < plan.angles.cols(); ++c) out << ' ' << text::format_exact(plan.angles(s, c));
    out << '\n';
  }
}

/// How `plan` moves (`stream` for a continuous motion), and the times of that motion through its
/// steps (plan_timing.hpp). Fails, changing nothing, on a parameter no plan file takes, naming it
/// as the file does (`line` 0).
inline PlanError set_plan_motion(Plan& plan, PlanMotion motion, const StreamOptions& stream = {}) {
  namespace text = detail::plan_text;
  PlanTiming timing;
  if (motion == PlanMotion::continuous) {
    for (const auto& [field, why] :
         {std::pair{"sync_period_s", text::sync_period_error(stream.period)},
          std::pair{"stream_grid", text::stream_grid_error(stream.grid)},
          std::pair{"stream_margin", text::stream_margin_error(stream.margin)},
          std::pair{"stream_capacity", text::stream_capacity_error(stream.capacity, stream.grid)}})
      if (!why.empty()) return {0, field, why};
    try {
      timing = continuous_timing(plan.limits, plan.target, stream);
    } catch (const std::exception& e) {
      return {0, "motion_duration_s", e.what()};
    }
  } else {
    timing = stop_and_go_timing(plan.duration);
  }
  plan.motion = motion;
  plan.stream = motion == PlanMotion::continuous ? stream : StreamOptions{};
  plan.time = timing.time;
  plan.motion_duration = timing.duration;
  return {};
}

/// Fills the steps of `plan` (whose manipulator and limits are set, e.g. by reading a plan)
/// from arrangements: `angles` steps x 2N (alpha_1, theta_1, ...), `base` per step. Step 0 is
/// the start; every later step is synchronised from the one before; the times follow the plan's
/// motion (set_plan_motion). Fails on the first arrangement outside the limits, naming its step
/// (as `line`) and axis.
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
  return set_plan_motion(plan, plan.motion, plan.stream);
}

/// Sets the manipulator of `plan` as a plan file describes `arm` (the entries of its description
/// file, read back by the description's rules: angles in degrees to 12 digits) and the drive
/// limits it implies; the steps then come from set_arrangements. Fails when the limits do not
/// fit the drives (a speed below one count/s, for instance), naming the speed.
inline PlanError set_plan_manipulator(const Manipulator& arm, double end_tolerance, Plan& plan) {
  plan.manipulator_entries.clear();
  std::vector<DescriptionValue> values(description_key_count);
  DescriptionValues given{};
  for (const auto& [k, text] : description_entries(arm)) {
    const DescriptionKey& d = description_keys[k];
    plan.manipulator_entries.emplace_back(std::string(d.table) + "." + d.key, text);
    std::string why;
    if (!parse_description_value(text, values[static_cast<std::size_t>(k)], why)) return {0, d.key, why};
    given[static_cast<std::size_t>(k)] = &values[static_cast<std::size_t>(k)];
  }
  const DescriptionError e = build_manipulator(given, DescriptionUnits::file, plan.manipulator);
  if (!e.ok()) return {0, "manipulator", e.message()};
  const DriveSpeeds& s = plan.manipulator.speeds;
  try {
    plan.limits = drive_limits(plan.manipulator, s.cable_max_velocity, s.cable_max_acceleration,
                               s.feed_max_velocity, s.feed_max_acceleration, end_tolerance);
  } catch (const std::invalid_argument& error) {
    return {0, "drive limits", error.what()};
  }
  return {};
}

}  // namespace serpentine
