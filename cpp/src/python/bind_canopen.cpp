// The sans-IO CANopen core (docs/design.md §9) in the submodule serpentine._core.canopen: CAN frames,
// candump text, the CiA 301 / CiA 402 codecs, the CiA 402 drive simulator with its fault injection
// and the simulated network of drives. Time is an int of monotonic nanoseconds chosen by the
// caller, as in C++. serpentine.can is the Pythonic layer over this (python-can buses, plan runner,
// log decoding).

// One file per concept: bind_canopen_{names,frames,codecs,simulator,controller}.cpp and
// bind_bring_up.cpp; this one makes the submodule and registers them in the order their types
// are needed.

#include <pybind11/pybind11.h>

namespace py = pybind11;

namespace serpentine::python {
void bind_bring_up(py::module_& m);  // bind_bring_up.cpp
namespace canopen_binding {
void bind_names(py::module_& m);       // bind_canopen_names.cpp
void bind_frames(py::module_& m);      // bind_canopen_frames.cpp
void bind_codecs(py::module_& m);      // bind_canopen_codecs.cpp
void bind_simulator(py::module_& m);   // bind_canopen_simulator.cpp
void bind_controller(py::module_& m);  // bind_canopen_controller.cpp
}  // namespace canopen_binding

void bind_canopen(py::module_& parent) {
  py::module_ m = parent.def_submodule(
      "canopen",
      "The sans-IO CANopen core: CAN frames, candump text, CiA 301 / CiA 402 codecs, and a CiA 402 drive\n"
      "simulator with fault injection. Times are ints of monotonic nanoseconds chosen by the caller.");
  bind_bring_up(m);
  canopen_binding::bind_names(m);
  canopen_binding::bind_frames(m);
  canopen_binding::bind_codecs(m);
  canopen_binding::bind_simulator(m);
  canopen_binding::bind_controller(m);
}

}  // namespace serpentine::python
