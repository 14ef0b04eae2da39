// serpentine._core: the compiled core. One init function per concept, each in its own file.

#include <pybind11/pybind11.h>

namespace py = pybind11;

namespace serpentine::python {
void bind_manipulator(py::module_& m);
void bind_kinematics(py::module_& m);
void bind_cables(py::module_& m);
void bind_motion(py::module_& m);
void bind_planner(py::module_& m);
void bind_encoders(py::module_& m);
void bind_canopen(py::module_& m);
void bind_trajectory(py::module_& m);
void bind_history(py::module_& m);
void bind_teleop(py::module_& m);
void bind_probe(py::module_& m);  // after bind_canopen: into its canopen submodule
}  // namespace serpentine::python

PYBIND11_MODULE(_core, m) {
  m.doc() = "The compiled C++ core of serpentine. Use the Python package, not this module.";
  serpentine::python::bind_manipulator(m);
  serpentine::python::bind_kinematics(m);
  serpentine::python::bind_cables(m);
  serpentine::python::bind_motion(m);
  serpentine::python::bind_planner(m);
  serpentine::python::bind_encoders(m);
  serpentine::python::bind_canopen(m);
  serpentine::python::bind_trajectory(m);
  serpentine::python::bind_history(m);
  serpentine::python::bind_teleop(m);
  serpentine::python::bind_probe(m);
}
