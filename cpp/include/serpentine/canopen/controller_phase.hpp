#pragma once
// Where a Controller is (controller.hpp, docs/design.md §9): its phases in the order a run passes
// through them, and what `tick` returns. Kept apart from the controller so that the fault record,
// which names the phase it happened in, and the bindings need not include the whole executor.

#include <cstdint>

namespace serpentine::canopen {

enum class ControllerPhase : std::uint8_t {
  idle,             ///< before start()
  pre_operational,  ///< NMT enter pre-operational sent; settling
  configuring,      ///< SDO bring-up
  starting,         ///< NMT start sent; waiting for a TPDO1 of every drive
  enabling,         ///< the CiA 402 FSA towards operation enabled
  profiles,         ///< step k: SDO 0x6081/0x6083/0x6084
  moving,           ///< step k: set-points sent; waiting for target reached
  streaming,        ///< continuous: a set-point every SYNC; steps complete as they are passed
  holding,          ///< step k completed; waiting for step_recorded(k)
  disarming,        ///< heartbeat consumers off, NMT pre-operational
  completed,        ///< every step done
  stopping,         ///< fault reaction sent; waiting for standstill
  stopped,          ///< after a fault or an operator stop
};

inline const char* phase_name(ControllerPhase phase) noexcept {
  switch (phase) {
    case ControllerPhase::idle:
      return "idle";
    case ControllerPhase::pre_operational:
      return "pre-operational";
    case ControllerPhase::configuring:
      return "configuring";
    case ControllerPhase::starting:
      return "starting";
    case ControllerPhase::enabling:
      return "enabling";
    case ControllerPhase::profiles:
      return "writing profiles";
    case ControllerPhase::moving:
      return "moving";
    case ControllerPhase::streaming:
      return "streaming";
    case ControllerPhase::holding:
      return "recording the step";
    case ControllerPhase::disarming:
      return "disarming";
    case ControllerPhase::completed:
      return "completed";
    case ControllerPhase::stopping:
      return "stopping";
    case ControllerPhase::stopped:
      return "stopped";
  }
  return "?";
}

enum class ControllerStatus : std::uint8_t {
  running,
  completed,  ///< every step done, drives disarmed
  stopped,    ///< a fault or an operator stop; see fault()
};

}  // namespace serpentine::canopen
