#pragma once
// One operator command per control period (docs/design.md §14): what the stick, the dead-man and
// the buttons say at one sample. The executor (teleop/executor.hpp) turns it into a planner step.

#include <cmath>

namespace serpentine::teleop {

/// One sample of the operator's input.
struct Command {
  double t = 0.0;           ///< s: when it was sampled (the input log's clock)
  double yaw = 0.0;         ///< [-1, 1]: turn of the tip direction about the distal frame's z, full rate at 1
  double pitch = 0.0;       ///< [-1, 1]: turn about the distal frame's x (> 0 turns the tip up)
  double feed = 0.0;        ///< [-1, 1]: > 0 advances along the steered direction, < 0 retracts
  bool enable = false;      ///< the dead-man: released (false) means halt
  bool quick_stop = false;  ///< the quick-stop button
  bool aim = false;         ///< held with feed 0: yaw/pitch aim the distal section
};

/// The input-log keys, in the order a log line writes them.
inline constexpr const char* command_keys[] = {"t", "yaw", "pitch", "feed", "enable", "quick_stop", "aim"};

/// True when every number is finite and the deflections lie in [-1, 1].
inline bool valid(const Command& c) noexcept {
  const auto unit = [](double v) { return std::isfinite(v) && v >= -1.0 && v <= 1.0; };
  return std::isfinite(c.t) && unit(c.yaw) && unit(c.pitch) && unit(c.feed);
}

}  // namespace serpentine::teleop
