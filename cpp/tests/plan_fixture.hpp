#pragma once
// Plans for the tests: a small one made in code for the controller tests, and the committed plan
// file cpp/tests/data/plan_v1.txt for the plan-file tests.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "serpentine/motion.hpp"
#include "serpentine/plan_file.hpp"

namespace serpentine::test {

// CMake names the data folder: __FILE__ may be relative (a compiler cache rewrites paths), and
// ctest runs the binaries from another folder.
inline std::string plan_v1_path() {
  return (std::filesystem::path(SERPENTINE_TEST_DATA) / "plan_v1.txt").string();
}

inline std::string plan_v1_text() {
  std::ifstream in(plan_v1_path(), std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (buffer.str().empty()) throw std::runtime_error("cannot read the fixture " + plan_v1_path());
  return buffer.str();
}

// The prototype bends a little more and the base moves 2 mm every step.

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
