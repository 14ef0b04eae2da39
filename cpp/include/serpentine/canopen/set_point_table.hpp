#pragma once
// What the Controller runs (docs/design.md §9): per step, the set-points of every axis as plain
// numbers, and the node ids and drive limits the bring-up writes. The Controller depends on this
// and not on the plan file (plan_file.hpp), so that whatever produces set-points (a plan file
// through `set_point_table(const Plan&)` in plan_set_points.hpp, a test, a stream) drives it the
// same way.

#include <Eigen/Core>

#include "serpentine/motion.hpp"
#include "serpentine/setpoint_stream.hpp"

namespace serpentine::canopen {

struct SetPointTable {
  Eigen::VectorXd duration;  ///< s, per step; step 0 is the start (nothing moves)
  CountMatrix target;        ///< counts, steps x axes (0x607A)
  CountMatrix velocity;      ///< counts/s, steps x axes (0x6081)
  CountMatrix acceleration;  ///< counts/s^2, steps x axes (0x6083 = 0x6084)
  Eigen::VectorXi node_id;   ///< CANopen node id per axis
  /// Per axis: 0x607F and the bring-up profile (max velocity / acceleration), 0x607D:1/2; and
  /// the end tolerance of every step.
  DriveLimits limits;
  /// How the plan moves through the steps: false, every step a profile-position move from rest
  /// to rest (stop and go); true, continuously: the steps' targets streamed through a
  /// SetpointStream with `stream` (its period the SYNC period), the profiles above being the
  /// fallback for drives without cyclic synchronous position (0x6502 bit 7).
  bool continuous = false;
  StreamOptions stream;
  /// s, per step: when the motion passes it (the plan file's time_s: for a continuous motion the
  /// stream fed as plan_timing.hpp feeds it, for stop and go the durations summed).
  Eigen::VectorXd time;

  int steps() const noexcept { return static_cast<int>(duration.size()); }
  int axes() const noexcept { return static_cast<int>(node_id.size()); }
};

}  // namespace serpentine::canopen
