#pragma once
// A small plan for the controller tests: the prototype bends a little more and the base moves
// 2 mm every step.

#include <stdexcept>

#include "serpentine/motion.hpp"
#include "serpentine/plan_file.hpp"

namespace serpentine::test {

inline Plan make_plan(int steps) {
  Plan plan;
  plan.manipulator = Manipulator::prototype();
  plan.limits = drive_limits(plan.manipulator, 20.0, 100.0, 50.0, 200.0);
  StepAngles angles(steps, 2 * plan.manipulator.sections());
  Eigen::VectorXd base(steps);
  for (int s = 0; s < steps; ++s) {
    for (int j = 0; j < plan.manipulator.sections(); ++j) {
      angles(s, 2 * j) = 0.01 * s * (j % 2 ? 1.0 : -1.0);
      angles(s, 2 * j + 1) = 0.005 * s;
    }
    base[s] = 2.0 * s;
  }
  const PlanError error = set_arrangements(plan, angles, base);
  if (!error.ok()) throw std::runtime_error(error.what());
  return plan;
}

}  // namespace serpentine::test
