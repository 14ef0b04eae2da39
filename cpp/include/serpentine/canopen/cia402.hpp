#pragma once
// The CiA 402 drive state machine ("power drive system" FSA) in both directions: the
// statusword 0x6041 decoded into a state with the standard masks, the controlword 0x6040
// commands, the transition table the drive applies, and the bits profile position mode adds.
// The drive simulator applies the same table, so host and simulator cannot drift apart.
// Last, the PDO mapping this project uses for the cyclic exchange with each drive.

#include <cstdint>
#include <optional>

#include "serpentine/canopen/frame.hpp"

namespace serpentine::canopen {

enum class DriveState : std::uint8_t {
  not_ready_to_switch_on,
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault_reaction_active,
  fault,
  unknown,  ///< a statusword matching none of the patterns (a broken drive or a bad mapping)
};

inline const char* drive_state_name(DriveState state) noexcept {
  switch (state) {
    case DriveState::not_ready_to_switch_on:
      return "not ready to switch on";
    case DriveState::switch_on_disabled:
      return "switch on disabled";
    case DriveState::ready_to_switch_on:
      return "ready to switch on";
    case DriveState::switched_on:
      return "switched on";
    case DriveState::operation_enabled:
      return "operation enabled";
    case DriveState::quick_stop_active:
      return "quick stop active";
    case DriveState::fault_reaction_active:
      return "fault reaction active";
    case DriveState::fault:
      return "fault";
    case DriveState::unknown:
      return "unknown";
  }
  return "unknown";
}

/// Statusword bits.
namespace statusword {
inline constexpr std::uint16_t ready_to_switch_on = 1u << 0;
inline constexpr std::uint16_t switched_on = 1u << 1;
inline constexpr std::uint16_t operation_enabled = 1u << 2;
inline constexpr std::uint16_t fault = 1u << 3;
inline constexpr std::uint16_t voltage_enabled = 1u << 4;
inline constexpr std::uint16_t quick_stop = 1u << 5;  ///< 0 = a quick stop is in progress
inline constexpr std::uint16_t switch_on_disabled = 1u << 6;
inline constexpr std::uint16_t warning = 1u << 7;
inline constexpr std::uint16_t remote = 1u << 9;  ///< the controlword is being obeyed
inline constexpr std::uint16_t target_reached = 1u << 10;
inline constexpr std::uint16_t internal_limit_active = 1u << 11;
inline constexpr std::uint16_t set_point_acknowledge = 1u << 12;  ///< profile position mode
inline constexpr std::uint16_t following_error = 1u << 13;        ///< profile position mode

/// The state is coded in bits 0-3, 5 and 6; which of those matter depends on the state.
inline constexpr std::uint16_t mask_without_quick_stop = 0x004F;  // bits 0-3, 6
inline constexpr std::uint16_t mask_with_quick_stop = 0x006F;     // bits 0-3, 5, 6
}  // namespace statusword

/// The masks and values of CiA 402 "state coding": exactly one matches a valid statusword.
struct StatePattern {
  DriveState state;
  std::uint16_t mask;
  std::uint16_t value;
};
inline constexpr StatePattern state_patterns[] = {
    {DriveState::not_ready_to_switch_on, statusword::mask_without_quick_stop, 0x0000},
    {DriveState::switch_on_disabled, statusword::mask_without_quick_stop, 0x0040},
    {DriveState::ready_to_switch_on, statusword::mask_with_quick_stop, 0x0021},
    {DriveState::switched_on, statusword::mask_with_quick_stop, 0x0023},
    {DriveState::operation_enabled, statusword::mask_with_quick_stop, 0x0027},
    {DriveState::quick_stop_active, statusword::mask_with_quick_stop, 0x0007},
    {DriveState::fault_reaction_active, statusword::mask_without_quick_stop, 0x000F},
    {DriveState::fault, statusword::mask_without_quick_stop, 0x0008},
};

constexpr DriveState decode_statusword(std::uint16_t word) noexcept {
  for (const StatePattern& pattern : state_patterns)
    if ((word & pattern.mask) == pattern.value) return pattern.state;
  return DriveState::unknown;
}

/// The state bits a drive reports in `state` (0 for unknown); a drive ORs in bit 4 and the
/// mode-specific bits.
constexpr std::uint16_t statusword_state_bits(DriveState state) noexcept {
  for (const StatePattern& pattern : state_patterns)
    if (pattern.state == state) return pattern.value;
  return 0;
}

constexpr bool target_reached(std::uint16_t word) noexcept { return word & statusword::target_reached; }
constexpr bool set_point_acknowledged(std::uint16_t word) noexcept {
  return word & statusword::set_point_acknowledge;
}
constexpr bool following_error(std::uint16_t word) noexcept { return word & statusword::following_error; }
constexpr bool internal_limit_active(std::uint16_t word) noexcept {
  return word & statusword::internal_limit_active;
}

/// Controlword bits and the command patterns of CiA 402.
namespace controlword {
inline constexpr std::uint16_t switch_on_bit = 1u << 0;
inline constexpr std::uint16_t enable_voltage_bit = 1u << 1;
inline constexpr std::uint16_t quick_stop_bit = 1u << 2;  ///< active low: 0 requests a quick stop
inline constexpr std::uint16_t enable_operation_bit = 1u << 3;
inline constexpr std::uint16_t new_set_point = 1u << 4;           ///< profile position: rising edge
inline constexpr std::uint16_t change_set_immediately = 1u << 5;  ///< profile position
inline constexpr std::uint16_t relative = 1u << 6;                ///< profile position: 0 = absolute
inline constexpr std::uint16_t fault_reset_bit = 1u << 7;         ///< rising edge
inline constexpr std::uint16_t halt = 1u << 8;

inline constexpr std::uint16_t shutdown = 0x0006;
inline constexpr std::uint16_t switch_on = 0x0007;
inline constexpr std::uint16_t disable_operation = 0x0007;
inline constexpr std::uint16_t enable_operation = 0x000F;
inline constexpr std::uint16_t disable_voltage = 0x0000;
inline constexpr std::uint16_t quick_stop = 0x0002;
inline constexpr std::uint16_t fault_reset = 0x0080;

/// The bits of the FSA commands; the rest (4-6, 8, 9) belong to the operation mode.
inline constexpr std::uint16_t command_mask = 0x008F;
}  // namespace controlword

/// A controlword as the drive reads it (bits 0-3; fault reset is an edge of bit 7 and is
/// recognised by the caller, who has the previous word).
enum class DriveCommand : std::uint8_t {
  disable_voltage,   ///< xxxx xx0x
  quick_stop,        ///< xxxx x01x
  shutdown,          ///< xxxx x110
  switch_on,         ///< xxxx 0111, also "disable operation"
  enable_operation,  ///< xxxx 1111
};

inline const char* drive_command_name(DriveCommand command) noexcept {
  switch (command) {
    case DriveCommand::disable_voltage:
      return "disable voltage";
    case DriveCommand::quick_stop:
      return "quick stop";
    case DriveCommand::shutdown:
      return "shutdown";
    case DriveCommand::switch_on:
      return "switch on / disable operation";
    case DriveCommand::enable_operation:
      return "enable operation";
  }
  return "?";
}

constexpr DriveCommand decode_controlword(std::uint16_t word) noexcept {
  if (!(word & controlword::enable_voltage_bit)) return DriveCommand::disable_voltage;
  if (!(word & controlword::quick_stop_bit)) return DriveCommand::quick_stop;
  if (!(word & controlword::switch_on_bit)) return DriveCommand::shutdown;
  if (!(word & controlword::enable_operation_bit)) return DriveCommand::switch_on;
  return DriveCommand::enable_operation;
}

constexpr bool fault_reset_edge(std::uint16_t previous, std::uint16_t word) noexcept {
  return !(previous & controlword::fault_reset_bit) && (word & controlword::fault_reset_bit);
}

/// One step of the FSA for a command (transitions 2-12 of CiA 402; 15, the fault reset, is
/// `fault_reset_edge` in `fault`). The automatic transitions (0, 1, 13, 14 and the end of a
/// quick stop) belong to the drive and are not here. Quick stop option code 2 is assumed:
/// "enable operation" does not leave quick stop active (transition 16 is not allowed).
/// "Enable operation" in ready to switch on gives transition 3; applying the same command
/// again gives 4, as drives do for a 0x0F sent one step early.
constexpr DriveState next_state(DriveState state, DriveCommand command) noexcept {
  switch (state) {
    case DriveState::switch_on_disabled:
      return command == DriveCommand::shutdown ? DriveState::ready_to_switch_on : state;  // 2
    case DriveState::ready_to_switch_on:
      switch (command) {
        case DriveCommand::switch_on:
        case DriveCommand::enable_operation:
          return DriveState::switched_on;  // 3
        case DriveCommand::disable_voltage:
        case DriveCommand::quick_stop:
          return DriveState::switch_on_disabled;  // 7
        case DriveCommand::shutdown:
          return state;
      }
      return state;
    case DriveState::switched_on:
      switch (command) {
        case DriveCommand::enable_operation:
          return DriveState::operation_enabled;  // 4
        case DriveCommand::shutdown:
          return DriveState::ready_to_switch_on;  // 6
        case DriveCommand::disable_voltage:
        case DriveCommand::quick_stop:
          return DriveState::switch_on_disabled;  // 10
        case DriveCommand::switch_on:
          return state;
      }
      return state;
    case DriveState::operation_enabled:
      switch (command) {
        case DriveCommand::switch_on:
          return DriveState::switched_on;  // 5
        case DriveCommand::shutdown:
          return DriveState::ready_to_switch_on;  // 8
        case DriveCommand::disable_voltage:
          return DriveState::switch_on_disabled;  // 9
        case DriveCommand::quick_stop:
          return DriveState::quick_stop_active;  // 11
        case DriveCommand::enable_operation:
          return state;
      }
      return state;
    case DriveState::quick_stop_active:
      return command == DriveCommand::disable_voltage ? DriveState::switch_on_disabled : state;  // 12
    case DriveState::not_ready_to_switch_on:
    case DriveState::fault_reaction_active:
    case DriveState::fault:
    case DriveState::unknown:
      return state;
  }
  return state;
}

/// The host's next controlword on the way to operation enabled (docs/design.md §9.3: 0x06 -> 0x07 ->
/// 0x0F, and from fault 0x00 then 0x80 so that bit 7 has a rising edge). `previous` is the
/// controlword last sent. Empty while the drive is in a state it leaves by itself (not ready
/// to switch on, fault reaction active) or in a statusword that decodes to nothing.
constexpr std::optional<std::uint16_t> controlword_towards_operation_enabled(
    DriveState state, std::uint16_t previous) noexcept {
  switch (state) {
    case DriveState::switch_on_disabled:
      return controlword::shutdown;
    case DriveState::ready_to_switch_on:
      return controlword::switch_on;
    case DriveState::switched_on:
    case DriveState::operation_enabled:
      return controlword::enable_operation;
    case DriveState::quick_stop_active:
      return controlword::disable_voltage;
    case DriveState::fault:
      return previous == controlword::disable_voltage ? controlword::fault_reset
                                                      : controlword::disable_voltage;
    case DriveState::not_ready_to_switch_on:
    case DriveState::fault_reaction_active:
    case DriveState::unknown:
      return std::nullopt;
  }
  return std::nullopt;
}

/// Modes of operation (0x6060 / 0x6061) this project uses.
namespace operation_mode {
inline constexpr std::int8_t none = 0;
inline constexpr std::int8_t profile_position = 1;
inline constexpr std::int8_t cyclic_synchronous_position = 8;  ///< CSP: a 0x607A every SYNC
/// 0x6502 bit of cyclic synchronous position (bit 0 is profile position).
inline constexpr std::uint32_t csp_supported_bit = 1u << 7;
}  // namespace operation_mode

/// Object indices of the CiA 402 and CiA 301 objects a bring-up touches.
namespace object {
inline constexpr std::uint16_t device_type = 0x1000;
inline constexpr std::uint16_t error_register = 0x1001;
inline constexpr std::uint16_t consumer_heartbeat_time = 0x1016;
inline constexpr std::uint16_t producer_heartbeat_time = 0x1017;
inline constexpr std::uint16_t controlword = 0x6040;
inline constexpr std::uint16_t statusword = 0x6041;
inline constexpr std::uint16_t modes_of_operation = 0x6060;
inline constexpr std::uint16_t modes_of_operation_display = 0x6061;
inline constexpr std::uint16_t position_actual = 0x6064;
inline constexpr std::uint16_t following_error_window = 0x6065;
inline constexpr std::uint16_t interpolation_time_period = 0x60C2;  ///< sub 1 value, sub 2 index (10^i s)
inline constexpr std::uint16_t target_position = 0x607A;
inline constexpr std::uint16_t software_position_limit = 0x607D;  ///< sub 1 min, sub 2 max
inline constexpr std::uint16_t max_profile_velocity = 0x607F;
inline constexpr std::uint16_t profile_velocity = 0x6081;
inline constexpr std::uint16_t profile_acceleration = 0x6083;
inline constexpr std::uint16_t profile_deceleration = 0x6084;
inline constexpr std::uint16_t error_code = 0x603F;
inline constexpr std::uint16_t abort_connection_option_code = 0x6007;
inline constexpr std::uint16_t quick_stop_option_code = 0x605A;
inline constexpr std::uint16_t position_window = 0x6067;
inline constexpr std::uint16_t velocity_actual = 0x606C;
inline constexpr std::uint16_t quick_stop_deceleration = 0x6085;
inline constexpr std::uint16_t supported_drive_modes = 0x6502;
}  // namespace object

// ---------------------------------------------------------------------------------------------
// The PDO mapping of this project (the drive simulator implements it; a real drive is given
// it at bring-up through 0x1600 / 0x1A00):
//
//   RPDO1  0x200 + node, 6 bytes, asynchronous (transmission type 255: applied on receipt)
//          bytes 0-1 controlword 0x6040, bytes 2-5 target position 0x607A (INTEGER32)
//   TPDO1  0x180 + node, 6 bytes, synchronous (transmission type 1: after every SYNC)
//          bytes 0-1 statusword 0x6041, bytes 2-5 position actual 0x6064 (INTEGER32)
//
// A drive takes the target of an RPDO1 before its controlword, so that a new-set-point edge
// starts the move to the target carried in the same frame.

inline constexpr std::uint8_t rpdo1_length = 6;
inline constexpr std::uint8_t tpdo1_length = 6;

inline CanFrame rpdo1_frame(std::uint8_t node, std::uint16_t control, std::int32_t target_position) noexcept {
  CanFrame frame{cob::rpdo(1, node), rpdo1_length, {}};
  put_u16(&frame.data[0], control);
  put_i32(&frame.data[2], target_position);
  return frame;
}

inline CanFrame tpdo1_frame(std::uint8_t node, std::uint16_t status, std::int32_t position_actual) noexcept {
  CanFrame frame{cob::tpdo(1, node), tpdo1_length, {}};
  put_u16(&frame.data[0], status);
  put_i32(&frame.data[2], position_actual);
  return frame;
}

/// What a drive reports in its TPDO1.
struct DriveFeedback {
  std::uint8_t node = 0;
  std::uint16_t statusword = 0;
  std::int32_t position_actual = 0;
  DriveState state() const noexcept { return decode_statusword(statusword); }
};

/// False unless the frame is a TPDO1 of a valid node with at least the 6 mapped bytes.
inline bool decode_tpdo1(const CanFrame& frame, DriveFeedback& feedback) noexcept {
  const CobId cob_id = classify(frame.id);
  if (cob_id.function != CobFunction::tpdo1 || frame.dlc < tpdo1_length) return false;
  feedback.node = cob_id.node;
  feedback.statusword = get_u16(&frame.data[0]);
  feedback.position_actual = get_i32(&frame.data[2]);
  return true;
}

/// What a host commands in its RPDO1.
struct DriveSetPoint {
  std::uint8_t node = 0;
  std::uint16_t controlword = 0;
  std::int32_t target_position = 0;
};

/// False unless the frame is an RPDO1 of a valid node with at least the 6 mapped bytes.
inline bool decode_rpdo1(const CanFrame& frame, DriveSetPoint& set_point) noexcept {
  const CobId cob_id = classify(frame.id);
  if (cob_id.function != CobFunction::rpdo1 || frame.dlc < rpdo1_length) return false;
  set_point.node = cob_id.node;
  set_point.controlword = get_u16(&frame.data[0]);
  set_point.target_position = get_i32(&frame.data[2]);
  return true;
}

}  // namespace serpentine::canopen
