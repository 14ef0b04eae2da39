#pragma once
// What the planner binding shares with the bindings that hold a planner (teleop's executor).

#include <pybind11/pybind11.h>

#include "serpentine/planner.hpp"

namespace serpentine::python {

/// Current angles (N, 2), base, joints (N+1, 3) and section deviation (N,) of the planner, the
/// arrays read-only: what Python's Arrangement holds, made in one call.
pybind11::tuple planner_current(const Planner& p);

}  // namespace serpentine::python
