// The follow-the-leader planner. Steps return a StepResult; the Python layer turns refusals
// into PlanningError and builds arrangements.

#include "bind_planner.hpp"

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "serpentine/planner.hpp"

namespace serpentine::python {

namespace {

/// A 3-vector argument: float64 or what converts to it safely (not complex, say), shape (3,).
using Vector = py::array_t<double, py::array::c_style>;

Vec3 vec3(const char* name, const Vector& a) {
  if (a.ndim() != 1 || a.shape(0) != 3)
    throw py::value_error(std::string(name) + ": expected shape (3,), got " +
                          shape_string(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim())));
  return {a.data()[0], a.data()[1], a.data()[2]};
}

/// Makes `a` read-only for Python (an arrangement is immutable), once it has been filled.
Array& read_only(Array& a) {
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

}  // namespace

/// Current angles (N, 2), base, joints (N+1, 3) and section deviation (N,) of the planner, the
/// arrays read-only: what Python's Arrangement holds, made in one call (a single step's cost
/// through Python is mostly such calls).
py::tuple planner_current(const Planner& p) {
  const int n = p.model().sections();
  Array angles = new_array({n, 2}), joints = new_array({n + 1, 3}), deviation = new_array({n});
  Eigen::Map<Angles>(angles.mutable_data(), n, 2) = p.angles();
  Eigen::Map<Points>(joints.mutable_data(), n + 1, 3) = p.joints();
  Eigen::Map<Eigen::RowVectorXd>(deviation.mutable_data(), n) = p.history_deviation(p.history_size() - 1);
  return py::make_tuple(read_only(angles), p.base(), read_only(joints), read_only(deviation));
}

void bind_planner(py::module_& m) {
  py::enum_<Status>(m, "Status", "Outcome of a planner step.")
      .value("ok", Status::ok)
      .value("angle_limit", Status::angle_limit)
      .value("rail_exit", Status::rail_exit)
      .value("stroke", Status::stroke)
      .value("unreachable", Status::unreachable)
      .value("invalid_input", Status::invalid_input)
      .value("capacity", Status::capacity)
      .value("history", Status::history)
      .value("backward", Status::backward)
      .value("out_of_reach", Status::out_of_reach)
      .value("too_many_steps", Status::too_many_steps);

  m.attr("min_step") = min_step;
  m.attr("max_follow_steps") = max_follow_steps;
  m.attr("leg_step_slack") = leg_step_slack;
  m.def("leg_steps", &leg_steps, py::arg("distance"), py::arg("step"),
        "Steps a follow leg of `distance` mm takes at `step` mm: ceil(distance / step) within "
        "leg_step_slack, 0 below min_step.");
  m.def(
      "reach_excess",
      [](const Manipulator& model, const Vector& target) {
        return reach_excess(model, vec3("target", target));
      },
      py::arg("model"), py::arg("target"),
      "How far `target` lies beyond the reach of the rail and the arm, mm (<= 0 within it).");

  py::class_<StepResult>(m, "StepResult", "What a planner step did, or why it was refused.")
      .def_readonly("status", &StepResult::status)
      .def_readonly("step", &StepResult::step)
      .def_readonly("joint", &StepResult::joint)
      .def_property_readonly("axis", [](const StepResult& r) { return axis_name(r.axis); })
      .def_readonly("value", &StepResult::value)
      .def_readonly("limit", &StepResult::limit)
      .def_readonly("target", &StepResult::target)
      .def_property_readonly("ok", &StepResult::ok)
      .def_property_readonly("message", [](const StepResult& r) { return describe(r); });

  py::class_<Planner::FollowCursor>(m, "FollowCursor",
                                    "Where a follow stands between the slices Planner.follow_slice takes.")
      .def(py::init<>())
      .def_readonly("target", &Planner::FollowCursor::target)
      .def_readonly("steps_taken", &Planner::FollowCursor::steps_taken)
      .def_readonly("total_steps", &Planner::FollowCursor::total_steps)
      .def_readonly("started", &Planner::FollowCursor::started);

  py::class_<Planner>(m, "Planner", "The geometric follow-the-leader planner of the C++ core.")
      .def(py::init([](const Manipulator& model, std::size_t path_capacity, std::size_t history_capacity,
                       bool track_deviation) {
             return Planner(model, PlannerOptions{path_capacity, history_capacity, track_deviation});
           }),
           py::arg("model"), py::arg("path_capacity") = 1 << 12, py::arg("history_capacity") = 1 << 12,
           py::arg("track_deviation") = false)
      .def(
          "copy", [](const Planner& p) { return Planner(p); }, "An independent copy (for trial runs).")
      .def("reserve", &Planner::reserve, py::arg("path_points"), py::arg("history_entries"),
           py::arg("undo_points") = 0,
           "Grow the reserved storage (path points, history entries, undo points).")
      .def_property_readonly(
          "capacities",
          [](const Planner& p) {
            return py::make_tuple(p.path().capacity(), p.history_capacity(), p.undo_capacity());
          },
          "(path points, history entries, undo points) reserved.")
      .def_property_readonly("segments_visited", &Planner::segments_visited,
                             "Path segments the joint searches looked at since the start.")
      .def("advance", &Planner::advance, py::arg("step"))
      .def(
          "steer",
          [](Planner& p, const Vector& d, double step) { return p.steer(vec3("direction", d), step); },
          py::arg("direction"), py::arg("step"))
      .def("steer_relative", &Planner::steer_relative, py::arg("yaw"), py::arg("pitch"), py::arg("step"))
      .def(
          "move_tip_to", [](Planner& p, const Vector& t) { return p.move_tip_to(vec3("point", t)); },
          py::arg("point"))
      .def(
          "aim", [](Planner& p, const Vector& d) { return p.aim(vec3("direction", d)); },
          py::arg("direction"))
      .def("retract", &Planner::retract, py::arg("steps"))
      .def(
          "follow",
          [](Planner& p, const Array& targets, double step) {
            require_shape("targets", targets, {-1, 3});
            Eigen::Map<const Points> t(targets.data(), targets.shape(0), 3);
            int target_index = 0, steps_taken = 0;
            const StepResult r = p.follow(t, step, target_index, steps_taken);
            return py::make_tuple(r, target_index, steps_taken);
          },
          py::arg("targets"), py::arg("step"), "(StepResult, target index reached, steps taken).")
      .def(
          "follow_slice",
          [](Planner& p, const Array& targets, double step, Planner::FollowCursor& cursor, long max_steps) {
            require_shape("targets", targets, {-1, 3});
            const StepResult r = p.follow(Eigen::Map<const Points>(targets.data(), targets.shape(0), 3), step,
                                          cursor, max_steps);
            return py::make_tuple(r,
                                  cursor.done(Eigen::Map<const Points>(targets.data(), targets.shape(0), 3)));
          },
          py::arg("targets"), py::arg("step"), py::arg("cursor"), py::arg("max_steps"),
          "At most max_steps more steps of the follow `cursor` holds: (StepResult, whether the follow is "
          "done). The same targets and step for every slice.")
      .def(
          "follow_steps",
          [](const Planner& p, const Array& targets, double step) {
            require_shape("targets", targets, {-1, 3});
            return p.follow_steps(Eigen::Map<const Points>(targets.data(), targets.shape(0), 3), step);
          },
          py::arg("targets"), py::arg("step"),
          "Steps follow(targets, step) takes from the tip now (a float).")
      .def("current", &planner_current,
           "(angles (N, 2), base mm, joints (N+1, 3), deviation (N,)) now, read-only.")
      .def(
          "history_arrays",
          [](const Planner& p, int start, int stop) {
            const int n = p.model().sections();
            if (start < 0 || stop > p.history_size() || start > stop)
              throw py::index_error("history range [" + std::to_string(start) + ", " + std::to_string(stop) +
                                    ") outside [0, " + std::to_string(p.history_size()) + ")");
            Array angles = new_array({stop - start, n, 2});
            Array base = new_array({stop - start});
            Array deviation = new_array({stop - start, n});
            for (int i = start; i < stop; ++i) {
              p.history_angles(i, Eigen::Map<Angles>(angles.mutable_data() + (i - start) * n * 2, n, 2));
              base.mutable_data()[i - start] = p.history_base(i);
              Eigen::Map<Eigen::RowVectorXd>(deviation.mutable_data() + (i - start) * n, n) =
                  p.history_deviation(i);
            }
            return py::make_tuple(read_only(angles), read_only(base), read_only(deviation));
          },
          py::arg("start"), py::arg("stop"),
          "Angles (T, N, 2), base (T,) and section deviation (T, N; NaN when not tracked) of entries "
          "[start, stop), read-only.")
      .def(
          "history_joints",
          [](const Planner& p, int start, int stop) {
            const int n = p.model().sections();
            if (start < 0 || stop > p.history_size() || start > stop)
              throw py::index_error("history range outside [0, " + std::to_string(p.history_size()) + ")");
            Array joints = new_array({stop - start, n + 1, 3});
            for (int i = start; i < stop; ++i)
              p.history_joints(
                  i, Eigen::Map<Points>(joints.mutable_data() + (i - start) * (n + 1) * 3, n + 1, 3));
            return read_only(joints);
          },
          py::arg("start"), py::arg("stop"),
          "Joint points (T, N+1, 3) of entries [start, stop), exact on the path (read-only); valid for "
          "entries recorded since the last aim.")
      .def_property_readonly("history_size", &Planner::history_size)
      .def_property_readonly("path",
                             [](const Planner& p) {
                               Points out(p.path().size(), 3);
                               for (std::size_t i = 0; i < p.path().size(); ++i)
                                 out.row(i) = p.path()[i].transpose();
                               return out;
                             })
      .def_property_readonly(
          "path_size", [](const Planner& p) { return p.path().size(); }, "Points in the path.")
      .def_property_readonly("rail_exit", &Planner::rail_exit)
      .def_property_readonly("tip_direction", &Planner::tip_direction)
      .def("section_deviation", &Planner::section_deviation, "Chord deviation of every section now, mm.");
}

}  // namespace serpentine::python
