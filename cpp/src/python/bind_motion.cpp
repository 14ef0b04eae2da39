// Motion (targets, synchronised profiles, software position limits) and the plan file
// bindings. serpentine.plan builds the Pythonic layer on these.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "serpentine/motion.hpp"
#include "serpentine/plan_file.hpp"

namespace serpentine::python {

namespace {

using IntArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

void require_int_shape(const char* name, const IntArray& a, const std::vector<py::ssize_t>& expected) {
  std::vector<py::ssize_t> got(a.shape(), a.shape() + a.ndim());
  bool ok = got.size() == expected.size();
  for (size_t i = 0; ok && i < got.size(); ++i) ok = expected[i] < 0 || expected[i] == got[i];
  if (!ok)
    throw py::value_error(std::string(name) + ": expected shape " + shape_string(expected) + ", got " +
                          shape_string(got));
}

Counts to_counts(const IntArray& a) { return Eigen::Map<const Counts>(a.data(), a.size()); }

DriveLimits limits_from(const Manipulator& model, const IntArray& max_velocity,
                        const IntArray& max_acceleration, const IntArray& min_position,
                        const IntArray& max_position, double end_tolerance) {
  const py::ssize_t axes = model.axes();
  require_int_shape("max_velocity", max_velocity, {axes});
  require_int_shape("max_acceleration", max_acceleration, {axes});
  require_int_shape("min_position", min_position, {axes});
  require_int_shape("max_position", max_position, {axes});
  DriveLimits limits{to_counts(max_velocity), to_counts(max_acceleration), to_counts(min_position),
                     to_counts(max_position), end_tolerance};
  const std::string error = validation_error(model, limits);
  if (!error.empty()) throw py::value_error("drive limits: " + error);
  return limits;
}

py::dict limits_dict(const DriveLimits& limits) {
  py::dict out;
  out["max_velocity"] = limits.max_velocity;
  out["max_acceleration"] = limits.max_acceleration;
  out["min_position"] = limits.min_position;
  out["max_position"] = limits.max_position;
  out["end_tolerance"] = limits.end_tolerance;
  return out;
}

PlanMotion motion_of(const std::string& name) {
  if (name == "continuous") return PlanMotion::continuous;
  if (name == "stop_and_go") return PlanMotion::stop_and_go;
  throw py::value_error("motion = '" + name + "': expected 'stop_and_go' or 'continuous'");
}

StreamOptions stream_of(double period, int grid, double margin, int capacity) {
  StreamOptions o;
  o.period = period, o.grid = grid, o.margin = margin, o.capacity = capacity;
  return o;
}

py::dict plan_dict(const Plan& plan) {
  py::dict out;
  out["version"] = plan.version;
  out["motion"] = motion_name(plan.motion);
  out["period"] = plan.stream.period;
  out["grid"] = plan.stream.grid;
  out["margin"] = plan.stream.margin;
  out["capacity"] = plan.stream.capacity;
  out["motion_duration"] = plan.motion_duration;
  out["time"] = plan.time;
  py::list entries;
  for (const auto& [key, value] : plan.manipulator_entries) entries.append(py::make_tuple(key, value));
  out["manipulator_entries"] = entries;
  out["limits"] = limits_dict(plan.limits);
  out["duration"] = plan.duration;
  out["target"] = plan.target;
  out["velocity"] = plan.velocity;
  out["acceleration"] = plan.acceleration;
  out["base"] = plan.base;
  out["angles"] = plan.angles;
  out["model"] = plan.manipulator;
  return out;
}

}  // namespace

void bind_motion(py::module_& m) {
  m.attr("MAX_PLAN_STEPS") = max_plan_steps;
  m.def(
      "excerpt", [](const py::bytes& text, std::size_t limit) { return excerpt(text, limit); },
      py::arg("text"), py::arg("limit") = 60,
      "Text from a file as a message shows it: printable ASCII as is (a backslash doubled), other bytes\n"
      "as \\xNN, cut after `limit` characters with '...'.");
  m.def(
      "plan_manipulator_keys",
      [] {
        std::vector<std::string> keys;
        for (const DescriptionKey& k : description_keys) keys.push_back(std::string(k.table) + "." + k.key);
        return keys;
      },
      "The manipulator keys of the plan format (\"<table>.<key>\"), in the order they are written.");
  m.def(
      "drive_limits",
      [](const Manipulator& model, double cable_max_velocity, double cable_max_acceleration,
         double feed_max_velocity, double feed_max_acceleration, double end_tolerance) {
        return limits_dict(drive_limits(model, cable_max_velocity, cable_max_acceleration, feed_max_velocity,
                                        feed_max_acceleration, end_tolerance));
      },
      py::arg("model"), py::arg("cable_max_velocity"), py::arg("cable_max_acceleration"),
      py::arg("feed_max_velocity"), py::arg("feed_max_acceleration"), py::arg("end_tolerance") = 1e-3,
      "Drive limits in counts (rounded down) from mm/s and mm/s^2, and the software position limits:\n"
      "dict of max_velocity, max_acceleration, min_position, max_position (int64, (A,)) and end_tolerance "
      "(s).");

  m.def(
      "axis_position_range",
      [](const Manipulator& model) {
        Eigen::VectorXd lo(model.axes()), hi(model.axes());
        axis_position_range(model, lo, hi);
        return py::make_tuple(lo, hi);
      },
      py::arg("model"),
      "Least and greatest position (mm) of every axis within the joint limits: (lo (A,), hi (A,)).");

  m.def(
      "software_position_limits",
      [](const Manipulator& model) {
        Counts lo(model.axes()), hi(model.axes());
        software_position_limits(model, lo, hi);
        return py::make_tuple(lo, hi);
      },
      py::arg("model"),
      "Software position limits 0x607D (counts) of every axis from the joint limits: (min (A,), max (A,)).");

  m.def(
      "gap_length_range",
      [](const Manipulator& model, double alpha_limit, double theta_limit, double phi) {
        const GapRange r = gap_length_range(model, alpha_limit, theta_limit, phi);
        return py::make_tuple(r.shortest, r.longest);
      },
      py::arg("model"), py::arg("alpha_limit"), py::arg("theta_limit"), py::arg("phi"),
      "Shortest and longest gap (mm) of cable angle phi across one joint within |alpha|, |theta| limits.");

  m.def(
      "arrangement_targets",
      [](const Manipulator& model, const Array& angles, const Array& base) {
        const int n = model.sections(), axes = model.axes();
        require_shape("angles", angles, {-1, n, 2});
        const py::ssize_t batch = angles.shape(0);
        require_shape("base", base, {batch});
        IntArray out({batch, static_cast<py::ssize_t>(axes)});
        CableMatrix dl(n, 3);
        for (py::ssize_t t = 0; t < batch; ++t) {
          Eigen::Map<const Angles> q(angles.data() + t * n * 2, n, 2);
          Eigen::Map<Counts> counts(out.mutable_data() + t * axes, axes);
          cable_displacements(model, q, dl);
          const int unheld = axis_counts(model, dl, base.data()[t], counts);
          if (unheld >= 0)
            throw py::value_error(
                "arrangement " + std::to_string(t) + ": " +
                drive_position_error(model, unheld,
                                     unheld == model.feed_axis()
                                         ? base.data()[t]
                                         : dl(unheld / cables_per_section, unheld % cables_per_section)));
        }
        return out;
      },
      py::arg("model"), py::arg("angles"), py::arg("base"),
      "Absolute targets (T, A) in counts of arrangements: angles (T, N, 2), base (T,) mm.");

  m.def(
      "plan_steps",
      [](const Manipulator& model, const IntArray& max_velocity, const IntArray& max_acceleration,
         const IntArray& min_position, const IntArray& max_position, double end_tolerance,
         const Array& angles, const Array& base) {
        const DriveLimits limits =
            limits_from(model, max_velocity, max_acceleration, min_position, max_position, end_tolerance);
        const int n = model.sections(), axes = model.axes();
        require_shape("angles", angles, {-1, n, 2});
        const py::ssize_t steps = angles.shape(0);
        require_shape("base", base, {steps});
        IntArray target({steps, static_cast<py::ssize_t>(axes)}),
            velocity({steps, static_cast<py::ssize_t>(axes)}),
            acceleration({steps, static_cast<py::ssize_t>(axes)});
        Array duration({steps}), spread({steps}), error({steps});
        py::array_t<int> pacing({steps});
        MotionWorkspace ws(model);
        StepSetpoints out(model);
        Counts from(axes);
        for (py::ssize_t s = 0; s < steps; ++s) {
          Eigen::Map<const Angles> q(angles.data() + s * n * 2, n, 2);
          MotionResult r = arrangement_targets(model, limits, ws, q, base.data()[s], out.target);
          if (!r.ok()) {
            std::ostringstream msg;
            msg << "step " << s << ": " << status_name(r.status);
            if (r.axis >= 0)
              msg << " on axis " << r.axis << " (target " << out.target[r.axis] << ", limits ["
                  << limits.min_position[r.axis] << ", " << limits.max_position[r.axis] << "])";
            throw py::value_error(msg.str());
          }
          if (s == 0) from = out.target;
          r = synchronize(limits, from, out.target, out.velocity, out.acceleration);
          std::copy(out.target.data(), out.target.data() + axes, target.mutable_data() + s * axes);
          std::copy(out.velocity.data(), out.velocity.data() + axes, velocity.mutable_data() + s * axes);
          std::copy(out.acceleration.data(), out.acceleration.data() + axes,
                    acceleration.mutable_data() + s * axes);
          duration.mutable_data()[s] = r.duration;
          spread.mutable_data()[s] = r.end_spread;
          error.mutable_data()[s] = r.end_error;
          pacing.mutable_data()[s] = r.moving_axes ? r.axis : -1;
          from = out.target;
        }
        py::dict result;
        result["target"] = target;
        result["velocity"] = velocity;
        result["acceleration"] = acceleration;
        result["duration"] = duration;
        result["end_spread"] = spread;
        result["end_error"] = error;
        result["pacing_axis"] = pacing;
        return result;
      },
      py::arg("model"), py::arg("max_velocity"), py::arg("max_acceleration"), py::arg("min_position"),
      py::arg("max_position"), py::arg("end_tolerance"), py::arg("angles"), py::arg("base"),
      "Targets and synchronised profiles of a sequence of arrangements (step 0 is the start, moving "
      "nothing):\n"
      "dict of target, velocity, acceleration (int64 (T, A)), duration, end_spread, end_error (s, (T,)) and\n"
      "pacing_axis ((T,), -1 when nothing moves). Raises ValueError naming the step and axis of a target "
      "beyond\n"
      "the software limits.");

  m.def(
      "profile_durations",
      [](const IntArray& distance, const IntArray& velocity, const IntArray& acceleration) {
        if (velocity.size() != distance.size() || acceleration.size() != distance.size())
          throw py::value_error("distance, velocity, acceleration: expected the same size, got " +
                                std::to_string(distance.size()) + ", " + std::to_string(velocity.size()) +
                                ", " + std::to_string(acceleration.size()));
        std::vector<py::ssize_t> shape(distance.shape(), distance.shape() + distance.ndim());
        Array out(shape);
        for (py::ssize_t i = 0; i < distance.size(); ++i)
          out.mutable_data()[i] =
              profile_duration(distance.data()[i], velocity.data()[i], acceleration.data()[i]);
        return out;
      },
      py::arg("distance"), py::arg("velocity"), py::arg("acceleration"),
      "How long each drive takes (s) to move distance counts from rest to rest with the given profile\n"
      "velocity and acceleration (elementwise; 0 for no move, inf when it could never end).");

  m.def("trapezoid_position",
        py::vectorize([](std::int64_t distance, std::int64_t velocity, std::int64_t acceleration, double t) {
          return trapezoid_travel(distance, velocity, acceleration, t);
        }),
        py::arg("distance"), py::arg("velocity"), py::arg("acceleration"), py::arg("t"),
        "Where a drive is (counts from its start, signed as distance) t s into the rest-to-rest profile of\n"
        "distance counts with the given profile velocity and acceleration (numpy broadcasting; 0 before the\n"
        "start or for a profile that cannot move, distance once it is over).");

  m.def(
      "find_profile_ending_within",
      [](std::int64_t distance, double earliest, double latest, std::int64_t max_velocity,
         std::int64_t max_acceleration) -> py::object {
        std::int64_t v = 0, a = 0;
        if (!find_profile_ending_within(distance, earliest, latest, max_velocity, max_acceleration, v, a))
          return py::none();
        return py::make_tuple(v, a);
      },
      py::arg("distance"), py::arg("earliest"), py::arg("latest"), py::arg("max_velocity"),
      py::arg("max_acceleration"),
      "An integer (velocity, acceleration) within the limits whose move ends within [earliest, latest] s,\n"
      "or None when the integer units allow none (an exhaustive search).");

  m.def(
      "read_plan_text",
      [](const std::string& text, bool verify_arrangements, const Manipulator* expected) -> py::tuple {
        std::istringstream in(text);
        Plan plan;
        PlanReadOptions options;
        options.verify_arrangements = verify_arrangements;
        options.expected = expected;
        const PlanError error = read_plan(in, plan, options);
        if (!error.ok())
          return py::make_tuple(py::make_tuple(error.line, error.field, error.message), py::none());
        return py::make_tuple(py::none(), plan_dict(plan));
      },
      py::arg("text"), py::arg("verify_arrangements") = true, py::arg("expected") = nullptr,
      "The C++ plan reader: (None, plan dict) or ((line, field, message), None).");

  m.def(
      "plan_timing",
      [](const Manipulator& model, const IntArray& max_velocity, const IntArray& max_acceleration,
         const IntArray& min_position, const IntArray& max_position, double end_tolerance,
         const CountMatrix& target, const Eigen::VectorXd& duration, const std::string& motion, double period,
         int grid, double margin, int capacity) {
        Plan plan;
        plan.limits =
            limits_from(model, max_velocity, max_acceleration, min_position, max_position, end_tolerance);
        if (target.cols() != model.axes() || target.rows() != duration.size())
          throw py::value_error("target: expected " + std::to_string(duration.size()) + " x " +
                                std::to_string(model.axes()) + ", got " + std::to_string(target.rows()) +
                                " x " + std::to_string(target.cols()));
        plan.target = target;
        plan.duration = duration;
        const PlanError error =
            set_plan_motion(plan, motion_of(motion), stream_of(period, grid, margin, capacity));
        if (!error.ok()) throw py::value_error(error.field + ": " + error.message);
        return py::make_tuple(plan.time, plan.motion_duration);
      },
      py::arg("model"), py::arg("max_velocity"), py::arg("max_acceleration"), py::arg("min_position"),
      py::arg("max_position"), py::arg("end_tolerance"), py::arg("target"), py::arg("duration"),
      py::arg("motion"), py::arg("period") = 0.01, py::arg("grid") = 16, py::arg("margin") = 0.97,
      py::arg("capacity") = 64,
      "When the plan's motion passes every step (plan_timing.hpp): (time s (M,), motion duration s).\n"
      "Raises ValueError naming a parameter no plan file takes ('sync_period_s: ...').");

  m.def(
      "plan_manipulator",
      [](const Manipulator& arm, double end_tolerance) {
        Plan plan;
        const PlanError error = set_plan_manipulator(arm, end_tolerance, plan);
        if (!error.ok()) throw py::value_error(error.field + ": " + error.message);
        py::list entries;
        for (const auto& [key, value] : plan.manipulator_entries) entries.append(py::make_tuple(key, value));
        return py::make_tuple(plan.manipulator, entries, limits_dict(plan.limits));
      },
      py::arg("arm"), py::arg("end_tolerance"),
      "The arm as a plan file describes it: (model, [(\"<table>.<key>\", value text)], drive limits dict).");

  m.def(
      "format_plan",
      [](const Manipulator& model, const std::vector<std::pair<std::string, std::string>>& entries,
         const IntArray& max_velocity, const IntArray& max_acceleration, const IntArray& min_position,
         const IntArray& max_position, double end_tolerance, const Eigen::VectorXd& duration,
         const CountMatrix& target, const CountMatrix& velocity, const CountMatrix& acceleration,
         const Eigen::VectorXd& base, const StepAngles& angles, int version, const std::string& motion,
         double period, int grid, double margin, int capacity, const Eigen::VectorXd& time,
         double motion_duration) {
        Plan plan;
        plan.version = version;
        plan.motion = motion_of(motion);
        plan.stream = stream_of(period, grid, margin, capacity);
        plan.motion_duration = motion_duration;
        plan.manipulator = model;
        plan.manipulator_entries = entries;
        plan.limits =
            limits_from(model, max_velocity, max_acceleration, min_position, max_position, end_tolerance);
        const Eigen::Index steps = duration.size(), axes = model.axes();
        for (const CountMatrix* block : {&target, &velocity, &acceleration})
          if (block->rows() != steps || block->cols() != axes)
            throw py::value_error("set-points: expected " + std::to_string(steps) + " x " +
                                  std::to_string(axes));
        if (base.size() != steps || angles.rows() != steps || angles.cols() != 2 * model.sections())
          throw py::value_error("arrangements: expected one per step");
        if (time.size() != steps) throw py::value_error("time: expected one per step");
        plan.time = time;
        plan.duration = duration;
        plan.target = target;
        plan.velocity = velocity;
        plan.acceleration = acceleration;
        plan.base = base;
        plan.angles = angles;
        std::ostringstream out;
        write_plan(out, plan);
        return out.str();
      },
      py::arg("model"), py::arg("entries"), py::arg("max_velocity"), py::arg("max_acceleration"),
      py::arg("min_position"), py::arg("max_position"), py::arg("end_tolerance"), py::arg("duration"),
      py::arg("target"), py::arg("velocity"), py::arg("acceleration"), py::arg("base"), py::arg("angles"),
      py::arg("version"), py::arg("motion"), py::arg("period"), py::arg("grid"), py::arg("margin"),
      py::arg("capacity"), py::arg("time"), py::arg("motion_duration"),
      "The text of a plan file (the C++ writer): the manipulator lines as given, then the limits, the\n"
      "motion and the steps (version 1 only for a stop-and-go plan; times as given).");

  m.def(
      "rewrite_plan_text",
      [](const std::string& text, bool replan) {
        std::istringstream in(text);
        Plan plan;
        PlanError error = read_plan(in, plan);
        if (!error.ok()) throw py::value_error(error.what());
        if (replan) {
          const StepAngles angles = plan.angles;
          const Eigen::VectorXd base = plan.base;
          error = set_arrangements(plan, angles, base);
          if (!error.ok()) throw py::value_error("step " + std::to_string(error.line) + ": " + error.message);
        }
        std::ostringstream out;
        write_plan(out, plan);
        return out.str();
      },
      py::arg("text"), py::arg("replan") = false,
      "Read a plan with the C++ reader and write it with the C++ writer; with replan, the steps are first\n"
      "computed again in C++ from the arrangements.");
}

}  // namespace serpentine::python
