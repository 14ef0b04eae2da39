// Continuous motion: the time parametrisation of a whole plan and the set-point stream.
// serpentine.trajectory builds the Pythonic layer on these.

#include <pybind11/eigen.h>

#include "arrays.hpp"
#include "serpentine/trajectory.hpp"

namespace serpentine::python {

namespace {

Eigen::VectorXd vector_of(const char* name, const Array& a, py::ssize_t size) {
  require_shape(name, a, {size});
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.size());
}

StreamOptions options_of(double period, int capacity, int grid, double margin) {
  StreamOptions o;
  o.period = period, o.capacity = capacity, o.grid = grid, o.margin = margin;
  return o;
}

}  // namespace

void bind_trajectory(py::module_& m) {
  m.def(
      "time_parametrise",
      [](const Array& setpoints, const Array& max_velocity, const Array& max_acceleration, double period,
         int grid, double margin) {
        require_shape("setpoints", setpoints, {-1, -1});
        const py::ssize_t k = setpoints.shape(0), axes = setpoints.shape(1);
        const Eigen::VectorXd v = vector_of("max_velocity", max_velocity, axes);
        const Eigen::VectorXd a = vector_of("max_acceleration", max_acceleration, axes);
        // (K, axes) row-major is (axes, K) column-major: one set-point per column.
        const Eigen::MatrixXd w = Eigen::Map<const Eigen::MatrixXd>(setpoints.data(), axes, k);
        Trajectory t;
        try {
          t = time_parametrise(v, a, w, options_of(period, 2, grid, margin));
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
        const Eigen::MatrixXd p = t.positions.transpose(), vel = t.velocities.transpose();
        return py::make_tuple(p, vel, t.duration, t.stops);
      },
      py::arg("setpoints"), py::arg("max_velocity"), py::arg("max_acceleration"), py::arg("period") = 1e-3,
      py::arg("grid") = 16, py::arg("margin") = 0.97,
      "The continuous trajectory through `setpoints` (K, A) counts within every axis' limits\n"
      "(counts/s, counts/s^2), sampled every `period` s: (positions (T, A), velocities (T, A),\n"
      "duration s, stops mid-path). See trajectory.hpp.");

  py::class_<SetpointStream>(m, "SetpointStream",
                             "A set-point stream extended waypoint by waypoint (setpoint_stream.hpp).")
      .def(py::init([](const Array& max_velocity, const Array& max_acceleration, const Array& start,
                       double period, int capacity, int grid, double margin) {
             require_shape("start", start, {-1});
             const py::ssize_t axes = start.shape(0);
             const Eigen::VectorXd s = Eigen::Map<const Eigen::VectorXd>(start.data(), axes);
             try {
               return SetpointStream(vector_of("max_velocity", max_velocity, axes),
                                     vector_of("max_acceleration", max_acceleration, axes), s,
                                     options_of(period, capacity, grid, margin));
             } catch (const std::invalid_argument& e) {
               throw py::value_error(e.what());
             }
           }),
           py::arg("max_velocity"), py::arg("max_acceleration"), py::arg("start"), py::arg("period") = 1e-3,
           py::arg("capacity") = 64, py::arg("grid") = 16, py::arg("margin") = 0.97)
      .def(
          "push",
          [](SetpointStream& s, const Array& targets) {
            require_shape("targets", targets, {s.axes()});
            return status_name(s.push(Eigen::Map<const Eigen::VectorXd>(targets.data(), targets.size())));
          },
          py::arg("targets"),
          "Adds a waypoint; returns 'ok' or why not ('waypoint equals the last one', 'stream full: ...').")
      .def("end", &SetpointStream::end)
      .def("halt", &SetpointStream::halt)
      .def("resume", &SetpointStream::resume)
      .def(
          "next",
          [](SetpointStream& s) {
            Eigen::VectorXd p(s.axes()), v(s.axes());
            s.next(p, v);
            return py::make_tuple(p, v);
          },
          "Advances one period: (set-points counts, velocities counts/s).")
      .def_property_readonly("moving", &SetpointStream::moving)
      .def_property_readonly("halted", &SetpointStream::halted)
      .def_property_readonly("idle", &SetpointStream::idle)
      .def_property_readonly("pending", &SetpointStream::pending)
      .def_property_readonly("time", &SetpointStream::time)
      .def_property_readonly("rest_time", &SetpointStream::rest_time);
}

}  // namespace serpentine::python
