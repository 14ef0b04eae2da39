#pragma once
// A plan file's steps as the Controller's set-point table (set_point_table.hpp): the one place
// where the plan format (plan_file.hpp) meets the CANopen executor.

#include "serpentine/canopen/set_point_table.hpp"
#include "serpentine/plan_file.hpp"

namespace serpentine::canopen {

inline SetPointTable set_point_table(const Plan& plan) {
  SetPointTable table;
  table.duration = plan.duration;
  table.target = plan.target;
  table.velocity = plan.velocity;
  table.acceleration = plan.acceleration;
  table.node_id = plan.manipulator.node_id;
  table.limits = plan.limits;
  table.continuous = plan.motion == PlanMotion::continuous;
  table.stream = plan.stream;
  table.time = plan.time;
  return table;
}

}  // namespace serpentine::canopen
