#pragma once
// What stops a run (docs/design.md §9): the fault classes the Controller detects, the reaction of
// each, the bus backend's events, and the fault record with its description in words. One place
// for them, so that the executable, the history and the Python layer name a fault the same way.
//
//   class               detected by
//   heartbeat_missing   no heartbeat of a configured drive for 2.5 producer periods
//   emcy                an EMCY with an error code other than 0x0000 (error reset)
//   drive_fault         statusword fault / fault reaction active, or an enabled drive leaving
//                       operation enabled by itself
//   following_error     statusword bit 13, or EMCY 0x8611; continuous: |0x6064 - the set-point
//                       sent the SYNC before| beyond `following_error_window` (own check)
//   sdo_abort           an SDO abort from a drive, or a malformed SDO answer
//   sdo_timeout         no SDO answer within `sdo_timeout_ns` (an abort is sent to the drive)
//   bus_error           bus-off, error passive, controller overflow, the bus closed or failing
//   tx_queue_full       the frame at the front of the queue still refused (ENOBUFS) on a retry
//                       more than `tx_deadline_ns` after its first refusal, or the
//                       controller's own queue full
//   unexpected_boot_up  a boot-up of a drive once its configuration began (after the settle
//                       time), or a heartbeat state other than operational while the steps run
//   step_overrun        a step not done within duration + end tolerance + margin; continuous: an
//                       axis not within target_window of the waypoint the stream stopped on by
//                       end tolerance + margin + one SYNC period
//   bring_up            not a CiA 402 drive, mode not taken, an FSA transition not made in time,
//                       a fault after the drive's one fault reset, the bring-up deadline passed
//   set_point_refused   no set-point acknowledge in time (bit 11: outside the software limits)
//   start_mismatch      a drive not at the plan's start (without `approach_start`)
//   pdo_timeout         no TPDO1 answering SYNCs for `pdo_timeout_ns`
//   history             the caller could not record a step (`history_failed`)
//   operator_stop       `request_stop` (SIGINT / SIGTERM in the executable)

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "serpentine/canopen/cia402.hpp"
#include "serpentine/canopen/controller_phase.hpp"
#include "serpentine/canopen/emcy.hpp"
#include "serpentine/canopen/object_dictionary.hpp"
#include "serpentine/canopen/pdo_config.hpp"
#include "serpentine/canopen/sdo.hpp"

namespace serpentine::canopen {

enum class FaultClass : std::uint8_t {
  none,
  heartbeat_missing,
  emcy,
  drive_fault,
  following_error,
  sdo_abort,
  sdo_timeout,
  bus_error,
  tx_queue_full,
  unexpected_boot_up,
  step_overrun,
  bring_up,
  set_point_refused,
  start_mismatch,
  pdo_timeout,
  history,
  operator_stop,
};

inline const char* fault_class_name(FaultClass kind) noexcept {
  switch (kind) {
    case FaultClass::none:
      return "none";
    case FaultClass::heartbeat_missing:
      return "heartbeat missing";
    case FaultClass::emcy:
      return "EMCY";
    case FaultClass::drive_fault:
      return "drive fault";
    case FaultClass::following_error:
      return "following error";
    case FaultClass::sdo_abort:
      return "SDO abort";
    case FaultClass::sdo_timeout:
      return "SDO timeout";
    case FaultClass::bus_error:
      return "bus error";
    case FaultClass::tx_queue_full:
      return "TX queue full";
    case FaultClass::unexpected_boot_up:
      return "unexpected boot-up";
    case FaultClass::step_overrun:
      return "step overrun";
    case FaultClass::bring_up:
      return "bring-up failed";
    case FaultClass::set_point_refused:
      return "set-point refused";
    case FaultClass::start_mismatch:
      return "not at the start";
    case FaultClass::pdo_timeout:
      return "TPDO timeout";
    case FaultClass::history:
      return "history failure";
    case FaultClass::operator_stop:
      return "operator stop";
  }
  return "?";
}

enum class Reaction : std::uint8_t { none, quick_stop, halt };

inline const char* reaction_name(Reaction reaction) noexcept {
  switch (reaction) {
    case Reaction::none:
      return "none (no drive was started)";
    case Reaction::quick_stop:
      return "quick stop on every axis";
    case Reaction::halt:
      return "halt on every axis";
  }
  return "?";
}

/// The defined reaction of every fault class once the drives are operational.
constexpr Reaction reaction_of(FaultClass kind) noexcept {
  switch (kind) {
    case FaultClass::none:
      return Reaction::none;
    case FaultClass::operator_stop:
    case FaultClass::history:
      return Reaction::halt;  // nothing is wrong with the motion: stop on the profile ramps
    default:
      return Reaction::quick_stop;
  }
}

/// What a bus backend reports besides frames (SocketCAN error frames, the fd closing, ...).
enum class BusEvent : std::uint8_t {
  bus_off,
  error_passive,
  error_warning,
  controller_overflow,  ///< RX or TX buffer overflow in the CAN controller: frames were lost
  protocol_violation,
  no_ack,
  transceiver,
  restarted,  ///< the controller left bus-off again
  closed,     ///< the bus connection ended (the other end of an fd closed)
  io_error,   ///< a read or write failed with something other than "try again"
  other,
};

inline const char* bus_event_name(BusEvent event) noexcept {
  switch (event) {
    case BusEvent::bus_off:
      return "bus-off";
    case BusEvent::error_passive:
      return "error passive";
    case BusEvent::error_warning:
      return "error warning level reached";
    case BusEvent::controller_overflow:
      return "CAN controller RX/TX overflow (frames lost)";
    case BusEvent::protocol_violation:
      return "protocol violation";
    case BusEvent::no_ack:
      return "no acknowledge on transmission";
    case BusEvent::transceiver:
      return "transceiver status";
    case BusEvent::restarted:
      return "controller restarted";
    case BusEvent::closed:
      return "bus connection closed";
    case BusEvent::io_error:
      return "bus read/write failed";
    case BusEvent::other:
      return "other error frame";
  }
  return "?";
}

/// The bus events that stop the arm; the others are counted.
constexpr bool bus_event_is_fatal(BusEvent event) noexcept {
  return event == BusEvent::bus_off || event == BusEvent::error_passive ||
         event == BusEvent::controller_overflow || event == BusEvent::closed || event == BusEvent::io_error;
}

/// What went wrong, with the numbers a person needs; `describe_fault` puts it into words.
struct Fault {
  FaultClass kind = FaultClass::none;
  int axis = -1;
  std::uint8_t node = 0;
  int step = -1;  ///< the step being run, -1 during the bring-up
  ControllerPhase phase = ControllerPhase::idle;
  std::int64_t time_ns = 0;
  std::uint32_t code = 0;   ///< EMCY code, SDO abort code, statusword, controlword or BusEvent
  std::uint32_t extra = 0;  ///< EMCY error register, expected state, ...
  std::uint16_t index = 0;  ///< SDO object
  std::uint8_t sub = 0;
  std::int64_t value = 0;       ///< a position, a controlword, ...
  std::int64_t expected = 0;    ///< what it should have been
  std::int64_t elapsed_ns = 0;  ///< how long it was waited for
  const char* detail = "";      ///< static text
  Reaction reaction = Reaction::none;
  explicit operator bool() const noexcept { return kind != FaultClass::none; }
};

/// The fault in words into `out` (always terminated), starting with its class name; returns
/// the length written.
inline std::size_t describe_fault(const Fault& f, char* out, std::size_t size) noexcept {
  if (size == 0) return 0;
  char who[48] = "the bus";
  if (f.axis >= 0) std::snprintf(who, sizeof who, "node %u (axis %d)", f.node, f.axis);
  const long long ms = static_cast<long long>(f.elapsed_ns / 1'000'000);
  const long long value = static_cast<long long>(f.value), expected = static_cast<long long>(f.expected);
  const char* sep = *f.detail ? ": " : "";
  const char* name = fault_class_name(f.kind);
  const auto emcy_text = [&](std::uint32_t code) {
    return emcy_code_message(static_cast<std::uint16_t>(code));
  };
  const auto state_text = [&](std::uint32_t word) {
    return drive_state_name(decode_statusword(static_cast<std::uint16_t>(word)));
  };
  int n = 0;
  switch (f.kind) {
    case FaultClass::none:
      n = std::snprintf(out, size, "no fault");
      break;
    case FaultClass::heartbeat_missing:
      n = std::snprintf(out, size, "%s: no heartbeat from %s for more than 2.5 producer periods (%lld ms)",
                        name, who, ms);
      break;
    case FaultClass::emcy:
      n = std::snprintf(out, size, "%s: %s sent error code 0x%04X (%s), error register 0x%02X", name, who,
                        f.code, emcy_text(f.code), f.extra);
      break;
    case FaultClass::drive_fault:
      n = std::snprintf(out, size, "%s: %s reports statusword 0x%04X, state %s%s%s", name, who, f.code,
                        state_text(f.code), sep, f.detail);
      break;
    case FaultClass::following_error:
      if (f.index == object::position_actual)
        n = std::snprintf(out, size,
                          "%s: %s at %lld counts, %lld from the set-point %lld sent the SYNC before "
                          "(following_error_window %u counts; the controller's own check)",
                          name, who, value, std::llabs(value - expected), expected, f.extra);
      else if (f.index == object::statusword)
        n = std::snprintf(out, size, "%s: %s reports statusword 0x%04X (bit 13) at position %lld", name, who,
                          f.code, value);
      else
        n = std::snprintf(out, size, "%s: %s sent EMCY 0x%04X (%s), error register 0x%02X", name, who, f.code,
                          emcy_text(f.code), f.extra);
      break;
    case FaultClass::sdo_abort:
      if (*f.detail)
        n = std::snprintf(out, size, "%s: protocol error with %s on 0x%04X:%02X: %s", name, who, f.index,
                          f.sub, f.detail);
      else
        n = std::snprintf(out, size, "%s: %s aborted 0x%04X:%02X: %s (0x%08X)", name, who, f.index, f.sub,
                          sdo_abort_message(f.code), f.code);
      break;
    case FaultClass::sdo_timeout:
      n = std::snprintf(out, size, "%s: %s did not answer on 0x%04X:%02X within %lld ms", name, who, f.index,
                        f.sub, ms);
      break;
    case FaultClass::bus_error:
      n = std::snprintf(out, size, "%s: %s", name, bus_event_name(static_cast<BusEvent>(f.code)));
      break;
    case FaultClass::tx_queue_full:
      if (*f.detail)
        n = std::snprintf(out, size, "%s: %s", name, f.detail);
      else
        n = std::snprintf(out, size, "%s: a frame was refused (ENOBUFS) for more than %lld ms", name, ms);
      break;
    case FaultClass::unexpected_boot_up:
      if (*f.detail)
        n = std::snprintf(out, size, "%s: unexpected NMT state of %s: %s", name, who, f.detail);
      else
        n = std::snprintf(out, size, "%s: %s rebooted and lost its configuration", name, who);
      break;
    case FaultClass::step_overrun:
      if (*f.detail)  // continuous: the stream stopped on the step's waypoint
        n = std::snprintf(out, size,
                          "%s: step %d: %s at %lld counts, target %lld, %lld ms after the stream stopped: %s",
                          name, f.step, who, value, expected, ms, f.detail);
      else
        n = std::snprintf(
            out, size,
            "%s: step %d not done %lld ms after its set-points (planned %lld ms plus tolerance and "
            "margin); %s at %lld counts, target %lld",
            name, f.step, ms, static_cast<long long>(f.code), who, value, expected);
      break;
    case FaultClass::bring_up:
      if (f.index == object::controlword)
        n = std::snprintf(out, size,
                          "%s: %s still %s (statusword 0x%04X) %lld ms after controlword 0x%04llX, "
                          "expected %s%s%s",
                          name, who, state_text(f.code), f.code, ms, value,
                          drive_state_name(static_cast<DriveState>(f.extra)), sep, f.detail);
      else if (f.index == object::statusword)
        n = std::snprintf(out, size, "%s: %s: %s (statusword 0x%04X, state %s, %lld ms into the bring-up)",
                          name, who, f.detail, f.code, state_text(f.code), ms);
      else if (f.value != 0)  // an SDO abort during the bring-up: `value` holds the abort code
        n = std::snprintf(
            out, size, "%s: %s: %s (0x%04X:%02X %s: %s, 0x%08llX)", name, who, f.detail, f.index, f.sub,
            *object_name(f.index)      ? object_name(f.index)
            : pdo_object_name(f.index) ? pdo_object_name(f.index)
                                       : "",
            sdo_abort_message(static_cast<std::uint32_t>(f.value)), static_cast<unsigned long long>(f.value));
      else if (f.sub != 0 || pdo_object_name(f.index))
        n = std::snprintf(out, size, "%s: %s: %s (0x%04X:%02X is 0x%X, expected 0x%X)", name, who, f.detail,
                          f.index, f.sub, f.code, f.extra);
      else
        n = std::snprintf(out, size, "%s: %s: %s (0x%04X is 0x%X, expected 0x%X)", name, who, f.detail,
                          f.index, f.code, f.extra);
      break;
    case FaultClass::set_point_refused:
      n = std::snprintf(out, size, "%s: %s, target %lld, statusword 0x%04X%s%s", name, who, expected, f.code,
                        sep, f.detail);
      break;
    case FaultClass::start_mismatch:
      n = std::snprintf(
          out, size,
          "%s: %s is at %lld counts, the plan starts at %lld (more than %u counts off; retract, or "
          "run with --approach)",
          name, who, value, expected, f.extra);
      break;
    case FaultClass::pdo_timeout:
      n = std::snprintf(out, size, "%s: no TPDO1 from %s for %lld ms%s%s", name, who, ms, sep, f.detail);
      break;
    case FaultClass::history:
      n = std::snprintf(out, size, "%s: %s", name, *f.detail ? f.detail : "a step could not be recorded");
      break;
    case FaultClass::operator_stop:
      n = std::snprintf(out, size, "%s%s%s", name, sep, f.detail);
      break;
  }
  if (n < 0) n = 0;
  return std::min(static_cast<std::size_t>(n), size - 1);
}

}  // namespace serpentine::canopen
