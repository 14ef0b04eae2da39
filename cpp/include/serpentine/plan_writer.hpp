#pragma once
// The plan file writer, and the steps of a plan from its arrangements: the bytes every face
// writes (serpentine.plan calls it), which the reader (plan_reader.hpp) reads back unchanged.

#include <ostream>
#include <string>

#include "serpentine/manipulator_toml.hpp"
#include "serpentine/plan_format.hpp"

namespace serpentine {

/// Writes `plan` in format version 1 (serpentine.plan writes through it too), so that a plan read
/// and written again is unchanged.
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
  plan.cable_max_velocity = s.cable_max_velocity;
  plan.cable_max_acceleration = s.cable_max_acceleration;
  plan.feed_max_velocity = s.feed_max_velocity;
  plan.feed_max_acceleration = s.feed_max_acceleration;
  try {
    plan.limits = drive_limits(plan.manipulator, s.cable_max_velocity, s.cable_max_acceleration,
                               s.feed_max_velocity, s.feed_max_acceleration, end_tolerance);
  } catch (const std::invalid_argument& error) {
    return {0, "drive limits", error.what()};
  }
  return {};
}

}  // namespace serpentine
