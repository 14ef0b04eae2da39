#pragma once
// The plan executor (docs/design.md §9): a sans-IO CANopen master that brings up every drive of a
// plan and runs its steps in CiA 402 profile position mode. Frames and time in (`receive`,
// `bus_event`, `tick`), frames out (`tx_front` / `tx_pop`), status codes out. No sockets, no
// clock, no exceptions and no allocation after construction: the same object runs in the
// serpentine-can executable, against the drive simulator in the tests, and over a recorded log.
//
// Sequence (every timeout is a ControllerConfig field):
//   1. NMT "enter pre-operational" to all nodes, then per drive by expedited SDO, all drives in
//      parallel (bring_up.hpp, object_dictionary.hpp, pdo_config.hpp): upload 0x1000 (must be a
//      CiA 402 device); without an EDS upload the required objects (a missing one refuses, named);
//      0x6502 (profile position must be supported), 0x1001 and 0x603F (reported); the RPDO and
//      TPDO of the drive's PdoLayout written in CiA 301 order and read back; its other TPDOs
//      disabled; 0x6060 = 1 with 0x6061 polled until it shows 1 (`mode_timeout_ns`); software
//      limits 0x607D:1/2 and max velocity 0x607F from the plan, profile velocity / acceleration /
//      deceleration 0x6081/0x6083/0x6084 (the drive limits), quick stop option 0x605A and
//      deceleration 0x6085; 0x1016:0 and its entries read, our consumer entry (our node,
//      `drive_consumer_ms`) written to a free sub-index; producer 0x1017. An optional object the
//      drive lacks (its EDS, or abort 0x06020000 / 0x06090011) is skipped and noted. From the
//      0x1017 confirmation on, that drive's heartbeat is watched (2.5 periods).
//   2. NMT start; SYNC every `sync_period_ns`; the TPDO (statusword, position) answers SYNCs.
//   3. CiA 402 FSA by RPDO1, one command at a time per drive, each checked in a TPDO1 that
//      answers a SYNC sent after the command: fault -> 0x00 -> 0x80, then 0x06 -> 0x07 -> 0x0F.
//      A drive found already in operation enabled (a previous session) first gets 0x07, so that
//      no halted or buffered move of that session resumes. One fault reset per drive per
//      bring-up: a fault that 0x80 does not clear, or a fault after that reset, is a bring-up
//      fault; the whole bring-up (start() to every drive enabled) has `bring_up_timeout_ns`.
//   4. Step 0 (the start): every axis must be within `start_window` counts of the step-0
//      targets (or, with `approach_start`, is moved there with profiles `synchronize` computes
//      from the actual positions at `approach_speed_fraction` of the drive limits); every axis
//      then gets its step-0 target as a set-point, so that "target reached" means the start.
//   5. Step k: SDO 0x6081/0x6083/0x6084 of every axis that moves (values the drive already has
//      are not written again), then in one cycle RPDO1 target + new set-point (bit 4) to every
//      moving axis; on set-point acknowledge (bit 12) bit 4 is cleared; the axis is done when a
//      later TPDO1 shows bit 12 clear, target reached (bit 10) and the position within
//      `target_window` of the target. Axes that do not move must show the same. All done within
//      duration + end tolerance + margin, or the step overruns.
//   6. "Step k completed" goes to the observer only then; with `hold_after_step` the next step
//      waits for `step_recorded(k)` (the history row is durable).
//   7. After the last step: the drives' heartbeat consumer entries are switched off (0x1016:n = 0) and
//      NMT "enter pre-operational" stops the PDOs; the drives stay enabled at the last targets.
//      The NMT command waits until every drive has sent a heartbeat after the last step was
//      confirmed (the watch runs on), so that a producer lost during the last step is reported.
//
// Faults: the first one wins (later ones are counted); the TX queue is flushed of everything
// not yet sent (no set-point leaves after a fault) and the reaction goes to every axis by
// RPDO1: quick stop (0x02) for a fault, halt (0x10F) for an operator stop or a history failure.
// A drive whose heartbeat says it is not operational ignores RPDO1: it gets the same controlword
// by SDO download to 0x6040 (after an NMT "enter pre-operational" to it if it is stopped), and
// its standstill is read by SDO (0x6041, 0x6064). The controller then waits until every axis
// reports standstill in what it observed after the reaction (out of operation enabled / quick
// stop active, or an unchanged position in two TPDOs or two SDO reads, or halted with bit 10),
// or rebooted (a boot-up: power stage off), or `stop_timeout_ns` passes. A drive that sent an
// EMCY is asked for 0x1001 and 0x603F meanwhile, and the answers go to the observer as notes. Before NMT
// start nothing can move, so the reaction is none. If the bus cannot carry the reaction (TX full, bus-off)
// the drives' own heartbeat consumers (0x1016, `drive_consumer_ms`) stop them when our heartbeat stops.
//
//   class               detected by
//   heartbeat_missing   no heartbeat of a configured drive for 2.5 producer periods
//   emcy                an EMCY with an error code other than 0x0000 (error reset)
//   drive_fault         statusword fault / fault reaction active, or an enabled drive leaving
//                       operation enabled by itself
//   following_error     statusword bit 13, or EMCY 0x8611
//   sdo_abort           an SDO abort from a drive, or a malformed SDO answer
//   sdo_timeout         no SDO answer within `sdo_timeout_ns` (an abort is sent to the drive)
//   bus_error           bus-off, error passive, controller overflow, the bus closed or failing
//   tx_queue_full       the frame at the front of the queue still refused (ENOBUFS) on a retry
//                       more than `tx_deadline_ns` after its first refusal, or the
//                       controller's own queue full
//   unexpected_boot_up  a boot-up of a drive once its configuration began (after the settle
//                       time), or a heartbeat state other than operational while the steps run
//   step_overrun        a step not done within duration + end tolerance + margin
//   bring_up            not a CiA 402 drive, mode not taken, an FSA transition not made in time,
//                       a fault after the drive's one fault reset, the bring-up deadline passed
//   set_point_refused   no set-point acknowledge in time (bit 11: outside the software limits)
//   start_mismatch      a drive not at the plan's start (without `approach_start`)
//   pdo_timeout         no TPDO1 answering SYNCs for `pdo_timeout_ns`
//   history             the caller could not record a step (`history_failed`)
//   operator_stop       `request_stop` (SIGINT / SIGTERM in the executable)

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "serpentine/canopen/bring_up.hpp"
#include "serpentine/canopen/cia402.hpp"
#include "serpentine/canopen/emcy.hpp"
#include "serpentine/canopen/frame.hpp"
#include "serpentine/canopen/nmt.hpp"
#include "serpentine/canopen/sdo.hpp"
#include "serpentine/motion.hpp"
#include "serpentine/plan_file.hpp"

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

enum class ControllerPhase : std::uint8_t {
  idle,             ///< before start()
  pre_operational,  ///< NMT enter pre-operational sent; settling
  configuring,      ///< SDO bring-up
  starting,         ///< NMT start sent; waiting for a TPDO1 of every drive
  enabling,         ///< the CiA 402 FSA towards operation enabled
  profiles,         ///< step k: SDO 0x6081/0x6083/0x6084
  moving,           ///< step k: set-points sent; waiting for target reached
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
      if (f.index == object::statusword)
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

struct ControllerConfig {
  std::uint8_t host_node_id = 0x7F;                   ///< our heartbeat is 0x700 + this
  std::int64_t sync_period_ns = 10'000'000;           ///< SYNC, and so TPDO1 of every drive
  std::uint16_t host_heartbeat_ms = 100;              ///< our heartbeat period
  std::uint16_t drive_heartbeat_ms = 100;             ///< 0x1017 of every drive
  std::uint16_t drive_consumer_ms = 250;              ///< 0x1016:n of every drive: our heartbeat within
  std::int64_t settle_ns = 10'000'000;                ///< after NMT enter pre-operational
  std::int64_t sdo_timeout_ns = 100'000'000;          ///< per expedited transfer
  std::int64_t state_timeout_ns = 500'000'000;        ///< per FSA transition; also first TPDO1
  std::int64_t bring_up_timeout_ns = 10'000'000'000;  ///< start() to every drive operation enabled
  std::int64_t pdo_timeout_ns = 100'000'000;          ///< TPDO1 silence while SYNCs go out
  std::int64_t set_point_timeout_ns = 100'000'000;    ///< new set-point -> acknowledge
  std::int64_t step_margin_ns = 100'000'000;          ///< step deadline: duration + tolerance + this
  double step_margin_fraction = 0.1;                  ///< ... + this fraction of the duration
  std::int64_t tx_deadline_ns = 50'000'000;           ///< ENOBUFS retried this long
  std::int64_t stop_timeout_ns = 1'000'000'000;       ///< standstill after a fault confirmed within
  std::int64_t record_timeout_ns = 10'000'000'000;    ///< hold_after_step: step_recorded within
  std::int32_t target_window = 10;                    ///< counts: |actual - target| for done
  std::int32_t start_window = 10;                     ///< counts: the drives must be this near step 0
  bool approach_start = false;                        ///< move to step 0 instead of requiring it
  double approach_speed_fraction = 0.25;              ///< of the drive limits, for that move
  bool hold_after_step = false;                       ///< wait for step_recorded(k) before step k+1
  bool disarm_at_end = true;                          ///< 0x1016:n = 0 and NMT pre-op when done
  int last_step = -1;                                 ///< run steps 0..last_step (-1: all)
  std::int64_t mode_timeout_ns = 1'000'000'000;       ///< 0x6061 polled until it shows mode 1
  std::uint16_t quick_stop_option = 2;                ///< 0x605A: quick stop ramp, then disabled
  double quick_stop_deceleration_factor = 2.0;        ///< 0x6085 = this x the max acceleration
  std::vector<DriveSetup> drives;                     ///< per node; others: default PDOs, probed

  /// Empty when usable, else what is wrong.
  std::string validation_error() const {
    const auto bad = [](const char* name, const std::string& why) { return std::string(name) + ": " + why; };
    if (!valid_node_id(host_node_id)) return bad("host_node_id", "expected 1..127");
    if (sync_period_ns < 1'000'000) return bad("sync_period_ns", "expected >= 1 ms");
    if (host_heartbeat_ms == 0 || drive_heartbeat_ms == 0) return bad("heartbeat", "expected > 0 ms");
    if (drive_consumer_ms < 2 * host_heartbeat_ms)
      return bad("drive_consumer_ms", "expected at least two host heartbeat periods");
    for (const std::int64_t t :
         {sdo_timeout_ns, state_timeout_ns, bring_up_timeout_ns, pdo_timeout_ns, set_point_timeout_ns,
          tx_deadline_ns, stop_timeout_ns, record_timeout_ns, mode_timeout_ns})
      if (t <= 0) return bad("timeouts", "expected > 0");
    if (pdo_timeout_ns <= sync_period_ns) return bad("pdo_timeout_ns", "expected more than one SYNC period");
    if (step_margin_ns < 0 || !(step_margin_fraction >= 0)) return bad("step margin", "expected >= 0");
    if (target_window < 0 || start_window < 0) return bad("windows", "expected >= 0 counts");
    if (!(approach_speed_fraction > 0 && approach_speed_fraction <= 1))
      return bad("approach_speed_fraction", "expected 0 < f <= 1");
    if (!(quick_stop_deceleration_factor >= 1 && quick_stop_deceleration_factor <= 100))
      return bad("quick_stop_deceleration_factor", "expected 1 .. 100");
    for (const DriveSetup& d : drives) {
      if (!valid_node_id(d.node))
        return bad("drives", "node id expected 1..127, got " + std::to_string(d.node));
      const std::string pdo = d.pdo.validation_error();
      if (!pdo.empty()) return bad("drives", "node " + std::to_string(d.node) + ": " + pdo);
    }
    return {};
  }
};

/// Told about progress; called from inside receive/tick, so it must not block.
class ControllerObserver {
 public:
  virtual ~ControllerObserver() = default;
  /// Every axis has reported target reached at the step's targets.
  virtual void step_completed(int step, std::int64_t now_ns) noexcept = 0;
  virtual void fault_raised(const Fault& fault) noexcept { (void)fault; }
  /// Something of the bring-up a person should know that is not a fault (bring_up.hpp).
  virtual void note(const DriveNote& note) noexcept { (void)note; }
  virtual void phase_changed(ControllerPhase phase, std::int64_t now_ns) noexcept {
    (void)phase;
    (void)now_ns;
  }
};

struct ControllerStats {
  std::uint64_t frames_sent = 0, frames_received = 0;
  std::uint64_t syncs_sent = 0, rpdos_sent = 0, sdo_requests_sent = 0, nmt_sent = 0, heartbeats_sent = 0;
  std::uint64_t tpdos_received = 0, sdo_responses_received = 0, emcys_received = 0, emcy_resets = 0;
  std::uint64_t heartbeats_received = 0, ignored_frames = 0;
  std::uint64_t tx_blocked = 0;  ///< ENOBUFS answers, retried
  std::size_t max_tx_queue = 0;
  std::uint64_t bus_events = 0, suppressed_faults = 0;
  std::uint64_t sdo_writes_skipped = 0;  ///< profile values the drive already had
  std::uint64_t syncs_skipped = 0;       ///< SYNC periods passed while the previous SYNC waited to go out
};

class Controller {
 public:
  /// Setup: throws std::invalid_argument for a configuration or plan it cannot run. `plan` and
  /// `observer` must outlive the controller.
  Controller(const Plan& plan, const ControllerConfig& config, ControllerObserver* observer = nullptr)
      : plan_(plan), config_(config), observer_(observer) {
    const std::string error = config.validation_error();
    if (!error.empty()) throw std::invalid_argument("controller config: " + error);
    const Manipulator& m = plan.manipulator;
    axes_count_ = m.axes();
    if (plan.steps() < 1) throw std::invalid_argument("plan: expected at least one step");
    if (plan.target.rows() != plan.steps() || plan.target.cols() != axes_count_ ||
        plan.velocity.rows() != plan.steps() || plan.acceleration.rows() != plan.steps() ||
        m.node_id.size() != axes_count_ || plan.limits.max_velocity.size() != axes_count_)
      throw std::invalid_argument("plan: inconsistent sizes");
    if (!(plan.limits.end_tolerance > 0 && plan.limits.end_tolerance <= max_end_tolerance_s))
      throw std::invalid_argument("plan: end_tolerance expected > 0 s and <= 0.1 s");
    last_step_ = config.last_step < 0 ? plan.steps() - 1 : std::min(config.last_step, plan.steps() - 1);
    node_axis_.fill(-1);
    axes_.reserve(static_cast<std::size_t>(axes_count_));
    for (int a = 0; a < axes_count_; ++a) {
      const int node = m.node_id[a];
      if (!valid_node_id(static_cast<unsigned>(node)))
        throw std::invalid_argument("node id of axis " + std::to_string(a) + ": expected 1..127, got " +
                                    std::to_string(node));
      if (node == config.host_node_id)
        throw std::invalid_argument("node id " + std::to_string(node) + " of axis " + std::to_string(a) +
                                    " is the host's own node id");
      if (node_axis_[static_cast<std::size_t>(node)] >= 0)
        throw std::invalid_argument("node id " + std::to_string(node) + " used twice");
      node_axis_[static_cast<std::size_t>(node)] = static_cast<std::int16_t>(a);
      axes_.emplace_back(static_cast<std::uint8_t>(node), config);
    }
    for (const DriveSetup& d : config_.drives) {
      const int a = node_axis_[d.node];
      if (a < 0)
        throw std::invalid_argument("drive setup for node " + std::to_string(d.node) +
                                    ": no axis has that node");
      AxisState& x = axes_[static_cast<std::size_t>(a)];
      if (x.setup)
        throw std::invalid_argument("drive setup for node " + std::to_string(d.node) + " given twice");
      x.setup = &d;
      x.layout = fit_pdo_layout(d.pdo, d.objects);
      check_objects(a, d, x.layout);
    }
    tx_.resize(static_cast<std::size_t>(8 * axes_count_ + 64));
    approach_limits_ = plan.limits;
    for (int a = 0; a < axes_count_; ++a) {
      approach_limits_.max_velocity[a] = std::max<std::int64_t>(
          1, static_cast<std::int64_t>(plan.limits.max_velocity[a] * config.approach_speed_fraction));
      approach_limits_.max_acceleration[a] = std::max<std::int64_t>(
          1, static_cast<std::int64_t>(plan.limits.max_acceleration[a] * config.approach_speed_fraction));
    }
    approach_from_ = Counts::Zero(axes_count_);
    approach_to_ = Counts::Zero(axes_count_);
    approach_velocity_ = Counts::Zero(axes_count_);
    approach_acceleration_ = Counts::Zero(axes_count_);
  }

  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  /// What the bring-up needs of a drive described by an EDS: the required objects and the PDOs
  /// of its layout; throws std::invalid_argument naming the node, the object and the file.
  void check_objects(int a, const DriveSetup& d, const PdoLayout& layout) const {
    if (!d.objects.known) return;
    const auto lacks = [&](std::uint16_t index, std::uint8_t sub, const char* what) {
      char text[64];
      std::snprintf(text, sizeof text, "0x%04X:%02X", index, sub);
      throw std::invalid_argument("node " + std::to_string(d.node) + " (axis " + std::to_string(a) +
                                  "): " + d.objects.source + " has no " + text + " (" + what +
                                  "), which serpentine needs to run a plan");
    };
    for (const std::uint16_t index : required_objects)
      if (!d.objects.find(index, 0)) lacks(index, 0, object_name(index));
    for (const std::uint16_t index : {layout.rpdo_communication(), layout.tpdo_communication()})
      for (const std::uint8_t sub : {1, 2})
        if (!d.objects.find(index, sub)) lacks(index, sub, pdo_object_name(index));
    for (const std::uint16_t index : {layout.rpdo_mapping(), layout.tpdo_mapping()})
      for (const std::uint8_t sub : {0, 1, 2})
        if (!d.objects.find(index, sub)) lacks(index, sub, pdo_object_name(index));
  }

  // -------------------------------------------------------------------------------------------
  // Input.

  /// Begins the bring-up.
  void start(std::int64_t now_ns) noexcept {
    if (phase_ != ControllerPhase::idle) return;
    start_ns_ = now_ns;
    next_heartbeat_ns_ = now_ns;
    enqueue(nmt_frame(NmtCommand::enter_pre_operational, 0));
    phase_deadline_ns_ = now_ns + config_.settle_ns;
    set_phase(ControllerPhase::pre_operational, now_ns);
  }

  void receive(const CanFrame& frame, std::int64_t now_ns) noexcept {
    ++stats_.frames_received;
    if (phase_ == ControllerPhase::idle) return;
    const CobId id = classify(frame.id);
    const int a = id.node <= max_node_id ? node_axis_[id.node] : -1;
    if (a < 0) {
      ++stats_.ignored_frames;
      return;
    }
    switch (id.function) {
      case CobFunction::heartbeat:
        on_heartbeat(a, frame, now_ns);
        break;
      case CobFunction::emcy:
        on_emcy(a, frame, now_ns);
        break;
      case CobFunction::tpdo1:
      case CobFunction::tpdo2:
      case CobFunction::tpdo3:
      case CobFunction::tpdo4:
        if (frame.id == axes_[a].layout.tpdo_cob_id(axes_[a].node))
          on_tpdo1(a, frame, now_ns);
        else
          ++stats_.ignored_frames;  // a TPDO of the drive the controller does not use
        break;
      case CobFunction::sdo_tx:
        ++stats_.sdo_responses_received;
        if (!axes_[a].sdo.receive(frame, now_ns)) ++stats_.ignored_frames;
        break;
      default:
        ++stats_.ignored_frames;
        break;
    }
  }

  /// An event of the bus backend (an error frame, the connection closing).
  void bus_event(BusEvent event, std::int64_t now_ns) noexcept {
    ++stats_.bus_events;
    last_bus_event_ = event;
    if (!bus_event_is_fatal(event) || phase_ == ControllerPhase::idle) return;
    Fault f;
    f.kind = FaultClass::bus_error;
    f.code = static_cast<std::uint32_t>(event);
    fail(f, now_ns);
  }

  /// SIGINT / SIGTERM: halt every axis and stop. `why` must be a static string.
  void request_stop(std::int64_t now_ns, const char* why = "") noexcept {
    Fault f;
    f.kind = FaultClass::operator_stop;
    f.detail = why;
    fail(f, now_ns);
  }

  /// With hold_after_step: step `step` is durable; the next one may start.
  void step_recorded(int step) noexcept {
    if (step > recorded_step_) recorded_step_ = step;
  }
  /// The caller could not record a step: halt. `why` must be a static string.
  void history_failed(std::int64_t now_ns, const char* why = "") noexcept {
    Fault f;
    f.kind = FaultClass::history;
    f.detail = why;
    fail(f, now_ns);
  }

  /// Lets time pass: timeouts, SYNC, heartbeat, the state machine. Call once per cycle.
  ControllerStatus tick(std::int64_t now_ns) noexcept {
    now_ns_ = now_ns;
    if (phase_ == ControllerPhase::idle) return ControllerStatus::running;
    produce_cyclic(now_ns);
    watch_heartbeats(now_ns);
    watch_pdos(now_ns);
    if (phase_ != ControllerPhase::stopping && phase_ != ControllerPhase::stopped &&
        phase_ != ControllerPhase::completed)
      for (int a = 0; a < axes_count_ && phase_ != ControllerPhase::stopping; ++a) service_sdo(a, now_ns);
    if (phase_ >= ControllerPhase::pre_operational && phase_ <= ControllerPhase::enabling && !fault_ &&
        now_ns - start_ns_ > config_.bring_up_timeout_ns)
      bring_up_overdue(now_ns);
    switch (phase_) {
      case ControllerPhase::pre_operational:
        if (now_ns >= phase_deadline_ns_) begin_configuring(now_ns);
        break;
      case ControllerPhase::configuring:
        if (all_jobs_done()) begin_starting(now_ns);
        break;
      case ControllerPhase::starting:
        tick_starting(now_ns);
        break;
      case ControllerPhase::enabling:
        tick_enabling(now_ns);
        break;
      case ControllerPhase::profiles:
        if (all_jobs_done()) send_set_points(now_ns);
        break;
      case ControllerPhase::moving:
        tick_moving(now_ns);
        break;
      case ControllerPhase::holding:
        if (recorded_step_ >= step_) {
          advance(now_ns);
        } else if (now_ns - completed_ns_ > config_.record_timeout_ns) {
          history_failed(now_ns, "the step was not recorded in time");
        }
        break;
      case ControllerPhase::disarming:
        tick_disarming(now_ns);
        break;
      case ControllerPhase::stopping:
        tick_stopping(now_ns);
        break;
      case ControllerPhase::idle:
      case ControllerPhase::completed:
      case ControllerPhase::stopped:
        break;
    }
    for (AxisState& x : axes_) x.fresh = false;
    return status();
  }

  // -------------------------------------------------------------------------------------------
  // Output: the frames to send, oldest first.

  bool tx_pending() const noexcept { return tx_count_ > 0; }
  std::size_t tx_size() const noexcept { return tx_count_; }
  const CanFrame& tx_front() const noexcept { return tx_[tx_head_]; }
  /// The front frame went out.
  void tx_pop(std::int64_t now_ns) noexcept {
    if (tx_count_ == 0) return;
    const CanFrame& frame = tx_[tx_head_];
    ++stats_.frames_sent;
    switch (classify(frame.id).function) {
      case CobFunction::sync:
        ++stats_.syncs_sent;
        ++syncs_sent_;
        --syncs_in_queue_;
        for (AxisState& x : axes_)
          if (x.sync_answered) {
            x.sync_answered = false;
            x.sync_waiting_since_ns = now_ns;
          }
        break;
      case CobFunction::rpdo1:
      case CobFunction::rpdo2:
      case CobFunction::rpdo3:
      case CobFunction::rpdo4:
        ++stats_.rpdos_sent;
        break;
      case CobFunction::sdo_rx:
        ++stats_.sdo_requests_sent;
        break;
      case CobFunction::nmt:
        ++stats_.nmt_sent;
        break;
      case CobFunction::heartbeat:
        ++stats_.heartbeats_sent;
        break;
      default:
        break;
    }
    tx_head_ = (tx_head_ + 1) % tx_.size();
    --tx_count_;
    tx_blocked_since_ns_ = -1;
  }
  /// The front frame was refused (ENOBUFS / EAGAIN): it stays, to be retried. A refusal more
  /// than tx_deadline_ns after the first one is a fault. Judged on attempts, not on time alone,
  /// so that a host that was descheduled for a while gets its retry before it gives up.
  void tx_blocked(std::int64_t now_ns) noexcept {
    ++stats_.tx_blocked;
    if (tx_blocked_since_ns_ < 0) {
      tx_blocked_since_ns_ = now_ns;
      return;
    }
    if (now_ns - tx_blocked_since_ns_ <= config_.tx_deadline_ns) return;
    Fault f;
    f.kind = FaultClass::tx_queue_full;
    f.elapsed_ns = now_ns - tx_blocked_since_ns_;
    tx_blocked_since_ns_ = -1;
    fail(f, now_ns);
  }

  // -------------------------------------------------------------------------------------------
  // Observation.

  ControllerStatus status() const noexcept {
    if (phase_ == ControllerPhase::completed) return ControllerStatus::completed;
    if (phase_ == ControllerPhase::stopped) return ControllerStatus::stopped;
    return ControllerStatus::running;
  }
  ControllerPhase phase() const noexcept { return phase_; }
  const Fault& fault() const noexcept { return fault_; }
  /// The last step completed, -1 for none.
  int completed_step() const noexcept { return completed_step_; }
  /// The step being run (or last run), -1 during the bring-up.
  int step() const noexcept { return step_; }
  int last_step() const noexcept { return last_step_; }
  int axes() const noexcept { return axes_count_; }
  const ControllerStats& stats() const noexcept { return stats_; }
  const ControllerConfig& config() const noexcept { return config_; }
  const Plan& plan() const noexcept { return plan_; }
  /// When the bring-up ended (every drive operation enabled), or -1.
  std::int64_t enabled_ns() const noexcept { return enabled_ns_; }
  std::int64_t start_ns() const noexcept { return start_ns_; }
  /// After a fault: how many axes reported standstill, and whether all did in time.
  int axes_standing_still() const noexcept {
    int n = 0;
    for (const AxisState& x : axes_) n += x.still ? 1 : 0;
    return n;
  }
  bool standstill_confirmed() const noexcept { return standstill_confirmed_; }
  /// The last TPDO1 of an axis.
  std::uint16_t statusword(int axis) const noexcept { return axes_[axis].statusword; }
  std::int32_t position(int axis) const noexcept { return axes_[axis].position; }
  std::uint16_t controlword(int axis) const noexcept { return axes_[axis].controlword; }
  std::uint8_t node(int axis) const noexcept { return axes_[axis].node; }
  /// The heartbeat consumer sub-index of 0x1016 the bring-up chose (0: none).
  std::uint8_t consumer_sub(int axis) const noexcept { return axes_[axis].consumer_sub; }
  /// The PDO layout in use for an axis.
  const PdoLayout& pdo_layout(int axis) const noexcept { return axes_[axis].layout; }
  /// Duration of the approach move (approach_start), s.
  double approach_duration() const noexcept { return approach_duration_; }

 private:
  enum class JobCheck : std::uint8_t {
    none,
    device_type,
    mode_display,
    arm_heartbeat,
    velocity,
    acceleration,
    deceleration,
    reaction,         // the fault reaction by SDO (0x6040)
    poll_statusword,  // standstill by SDO: 0x6041
    poll_position,    // ... and 0x6064
    probe,            // a required object, uploaded to see that it exists
    supported_modes,  // 0x6502: profile position (bit 0) must be there
    verify,           // a read-back that must equal the job's value
    error_register,   // 0x1001, reported
    error_code,       // 0x603F, reported
    consumer_count,   // 0x1016:0, then its entries
    consumer_entry,   // 0x1016:n, looking for a free one
    pdo_done,         // the last read-back of a PDO: reported
  };
  struct SdoJob {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    std::uint8_t size = 0;
    bool upload = false;
    std::uint32_t value = 0;
    JobCheck check = JobCheck::none;
    bool optional = false;  // absent on the drive (abort 0x06020000 / 0x06090011): skipped
  };
  enum class SetPoint : std::uint8_t { requested, acknowledged, cleared, reached };

  struct AxisState {
    AxisState(std::uint8_t node_id, const ControllerConfig& c) noexcept
        : node(node_id),
          sdo(node_id, c.sdo_timeout_ns),
          heartbeat(node_id, c.drive_heartbeat_ms * 1'000'000ll) {}
    std::uint8_t node;
    SdoClient sdo;
    HeartbeatConsumer heartbeat;
    const DriveSetup* setup = nullptr;
    PdoLayout layout;
    std::array<SdoJob, 96> jobs{};
    std::uint8_t job_count = 0, job_next = 0;
    bool job_issued = false;
    bool armed = false;  // heartbeat watched
    // TPDO1
    bool have_tpdo = false, fresh = false, have_previous = false;
    std::uint16_t statusword = 0;
    std::int32_t position = 0, previous_position = 0;
    std::int64_t tpdo_ns = 0;
    std::uint64_t tpdo_sync = 0;  // SYNCs sent when it arrived
    bool sync_answered = true;
    std::int64_t sync_waiting_since_ns = 0;
    // commands
    std::uint16_t controlword = 0xFFFF;  // unknown: a fault is reset with 0x00 then 0x80
    std::int64_t target = 0;
    std::uint64_t command_sync = 0;  // SYNCs enqueued when the command was enqueued
    // FSA
    bool enabled = false, commanded = false, awaiting = false;
    DriveState expected = DriveState::unknown;
    std::int64_t deadline_ns = 0;
    std::uint8_t fault_resets = 0;  // 0x80 sent in this bring-up: at most one
    // step
    SetPoint set_point = SetPoint::reached;
    bool moves = false;
    // what the drive holds in 0x6081 / 0x6083 / 0x6084
    std::uint32_t velocity = 0, acceleration = 0, deceleration = 0;
    // fault reaction
    bool still = false;
    int unchanged = 0;
    // ... by SDO, for a drive that is not operational (it ignores RPDO1)
    bool sdo_reaction = false, reacted = false, polled_status = false, polled_position = false;
    bool have_polled = false;
    std::uint16_t polled_statusword = 0;
    std::int32_t polled_position_value = 0, last_polled_position = 0;
    int polled_unchanged = 0;
    std::int64_t poll_due_ns = 0;
    // bring-up
    bool has_deceleration = true;  // 0x6084 (some drives use 0x6083 for both ramps)
    std::int64_t mode_deadline_ns = 0;
    std::uint8_t consumer_count = 0, consumer_sub = 0, consumer_free = 0;
    bool diagnose = false;  // an EMCY came: read 0x1001 / 0x603F and say what they mean
  };

  // --- helpers ---------------------------------------------------------------------------------

  void set_phase(ControllerPhase phase, std::int64_t now_ns) noexcept {
    phase_ = phase;
    if (observer_) observer_->phase_changed(phase, now_ns);
  }

  void enqueue(const CanFrame& frame) noexcept {
    if (tx_count_ == tx_.size()) {
      if (!fault_) {
        Fault f;
        f.kind = FaultClass::tx_queue_full;
        f.detail = "the controller's own queue is full (frames are not leaving)";
        fail(f, now_ns_);
      }
      return;
    }
    tx_[(tx_head_ + tx_count_) % tx_.size()] = frame;
    ++tx_count_;
    stats_.max_tx_queue = std::max(stats_.max_tx_queue, tx_count_);
    if (frame.id == cob::sync) {
      ++syncs_enqueued_;
      ++syncs_in_queue_;
    }
  }

  void command(int a, std::uint16_t controlword, std::int64_t target) noexcept {
    AxisState& x = axes_[a];
    x.controlword = controlword;
    x.target = target;
    x.command_sync = syncs_enqueued_;
    CanFrame frame = rpdo1_frame(x.node, controlword, static_cast<std::int32_t>(target));
    frame.id = x.layout.rpdo_cob_id(x.node);
    enqueue(frame);
  }

  // A TPDO1 that answers a SYNC sent after the axis's last command.
  bool evidence(const AxisState& x) const noexcept {
    return x.fresh && x.have_tpdo && x.tpdo_sync > x.command_sync;
  }

  Fault axis_fault(FaultClass kind, int a) const noexcept {
    Fault f;
    f.kind = kind;
    f.axis = a;
    f.node = axes_[a].node;
    return f;
  }

  bool operational_phase() const noexcept {
    return phase_ >= ControllerPhase::starting && phase_ <= ControllerPhase::holding;
  }
  bool stepping_phase() const noexcept {
    return phase_ == ControllerPhase::profiles || phase_ == ControllerPhase::moving ||
           phase_ == ControllerPhase::holding;
  }

  void produce_cyclic(std::int64_t now_ns) noexcept {
    if (phase_ == ControllerPhase::completed || phase_ == ControllerPhase::stopped) return;
    if (now_ns >= next_heartbeat_ns_) {
      enqueue(heartbeat_frame(config_.host_node_id, NmtState::operational));
      const std::int64_t period = config_.host_heartbeat_ms * 1'000'000ll;
      next_heartbeat_ns_ += period;
      if (next_heartbeat_ns_ <= now_ns) next_heartbeat_ns_ = now_ns + period;
    }
    if (sync_running_ && now_ns >= next_sync_ns_) {
      // While the bus refuses frames, one SYNC waits in the queue, not one per period.
      if (syncs_in_queue_ == 0)
        enqueue(CanFrame{cob::sync, 0, {}});
      else
        ++stats_.syncs_skipped;
      next_sync_ns_ += config_.sync_period_ns;
      if (next_sync_ns_ <= now_ns) next_sync_ns_ = now_ns + config_.sync_period_ns;
    }
  }

  // --- faults --------------------------------------------------------------------------------

  void fail(Fault f, std::int64_t now_ns) noexcept {
    if (fault_ || phase_ == ControllerPhase::completed || phase_ == ControllerPhase::stopped) {
      ++stats_.suppressed_faults;
      return;
    }
    f.time_ns = now_ns;
    f.step = step_;
    f.phase = phase_;
    // Before NMT start no drive takes a PDO, and this session has commanded nothing.
    f.reaction = phase_ < ControllerPhase::starting ? Reaction::none : reaction_of(f.kind);
    fault_ = f;
    // Nothing queued before the fault may leave after it: no new set-point, no SDO.
    tx_head_ = 0;
    tx_count_ = 0;
    syncs_in_queue_ = 0;
    tx_blocked_since_ns_ = -1;
    for (AxisState& x : axes_) {
      x.job_count = x.job_next = 0;
      x.job_issued = false;
      x.sdo.reset();
      x.still = false;
      x.unchanged = 0;
      x.enabled = false;
    }
    if (observer_) observer_->fault_raised(fault_);
    stop_deadline_ns_ = now_ns + config_.stop_timeout_ns;
    if (f.reaction == Reaction::none) {
      set_phase(ControllerPhase::stopped, now_ns);
      return;
    }
    const std::uint16_t word = reaction_controlword();
    for (int a = 0; a < axes_count_; ++a) command(a, word, axes_[a].target);
    set_phase(ControllerPhase::stopping, now_ns);
  }

  std::uint16_t reaction_controlword() const noexcept {
    return fault_.reaction == Reaction::halt
               ? static_cast<std::uint16_t>(controlword::enable_operation | controlword::halt)
               : controlword::quick_stop;
  }

  // A boot-up during the fault reaction: the drive's power stage is off, nothing of this session
  // runs on it.
  void rebooted_while_stopping(int a) noexcept {
    AxisState& x = axes_[a];
    x.still = true;
    x.job_count = x.job_next = 0;
    x.job_issued = false;
    x.sdo.reset();
  }

  // --- received frames -------------------------------------------------------------------------

  void on_heartbeat(int a, const CanFrame& frame, std::int64_t now_ns) noexcept {
    AxisState& x = axes_[a];
    const HeartbeatEvent event = x.heartbeat.receive(frame, now_ns);
    if (event == HeartbeatEvent::none) {
      ++stats_.ignored_frames;
      return;
    }
    ++stats_.heartbeats_received;
    const NmtState state = x.heartbeat.state();
    if (state == NmtState::boot_up) {
      // Boot-ups while settling are the drives powering up with the host; from the first SDO
      // request on, a boot-up loses what was configured (and any enabled state).
      if (phase_ >= ControllerPhase::configuring && phase_ <= ControllerPhase::disarming)
        fail(axis_fault(FaultClass::unexpected_boot_up, a), now_ns);
      if (phase_ == ControllerPhase::stopping) rebooted_while_stopping(a);
      return;
    }
    if (stepping_phase() && state != NmtState::operational) {
      Fault f = axis_fault(FaultClass::unexpected_boot_up, a);
      f.detail = state == NmtState::pre_operational ? "heartbeat says pre-operational while the steps run"
                                                    : "heartbeat says stopped while the steps run";
      fail(f, now_ns);
    }
  }

  void on_emcy(int a, const CanFrame& frame, std::int64_t now_ns) noexcept {
    Emcy emcy;
    if (!decode_emcy(frame, emcy)) {
      ++stats_.ignored_frames;
      return;
    }
    ++stats_.emcys_received;
    if (emcy.is_error_reset()) {
      ++stats_.emcy_resets;
      return;
    }
    const bool following = emcy.error_code == emcy_code::following_error;
    Fault f = axis_fault(following ? FaultClass::following_error : FaultClass::emcy, a);
    f.code = emcy.error_code;
    f.extra = emcy.error_register;
    axes_[a].diagnose = true;  // 0x1001 and 0x603F are read while the arm stops
    fail(f, now_ns);
  }

  void on_tpdo1(int a, const CanFrame& frame, std::int64_t now_ns) noexcept {
    DriveFeedback feedback;
    CanFrame as_tpdo1 = frame;  // the layout's TPDO carries what TPDO1 carries in cia402.hpp
    as_tpdo1.id = cob::tpdo(1, axes_[a].node);
    if (!decode_tpdo1(as_tpdo1, feedback)) {
      ++stats_.ignored_frames;
      return;
    }
    ++stats_.tpdos_received;
    AxisState& x = axes_[a];
    x.previous_position = x.position;
    x.have_previous = x.have_tpdo;
    x.statusword = feedback.statusword;
    x.position = feedback.position_actual;
    x.have_tpdo = true;
    x.fresh = true;
    x.tpdo_ns = now_ns;
    x.tpdo_sync = syncs_sent_;
    x.sync_answered = true;
    if (!x.enabled) return;
    const DriveState state = decode_statusword(x.statusword);
    if (state == DriveState::fault || state == DriveState::fault_reaction_active) {
      Fault f = axis_fault(FaultClass::drive_fault, a);
      f.code = x.statusword;
      fail(f, now_ns);
    } else if (x.statusword & statusword::following_error) {
      Fault f = axis_fault(FaultClass::following_error, a);
      f.code = x.statusword;
      f.index = object::statusword;  // seen in the statusword, not in an EMCY
      f.value = x.position;
      fail(f, now_ns);
    } else if (state != DriveState::operation_enabled) {
      Fault f = axis_fault(FaultClass::drive_fault, a);
      f.code = x.statusword;
      f.detail = "the drive left operation enabled by itself";
      fail(f, now_ns);
    }
  }

  // --- time-driven watches ---------------------------------------------------------------------

  void watch_heartbeats(std::int64_t now_ns) noexcept {
    if (phase_ == ControllerPhase::completed || phase_ == ControllerPhase::stopped) return;
    for (int a = 0; a < axes_count_; ++a) {
      AxisState& x = axes_[a];
      if (!x.armed) continue;
      if (x.heartbeat.tick(now_ns) == HeartbeatEvent::missing && !fault_) {
        Fault f = axis_fault(FaultClass::heartbeat_missing, a);
        f.elapsed_ns = now_ns - x.heartbeat.last_heartbeat_ns();
        fail(f, now_ns);
      }
    }
  }

  void watch_pdos(std::int64_t now_ns) noexcept {
    if (!operational_phase() || phase_ == ControllerPhase::starting || fault_) return;
    for (int a = 0; a < axes_count_; ++a) {
      const AxisState& x = axes_[a];
      if (!x.sync_answered && now_ns - x.sync_waiting_since_ns > config_.pdo_timeout_ns) {
        Fault f = axis_fault(FaultClass::pdo_timeout, a);
        f.elapsed_ns = now_ns - x.sync_waiting_since_ns;
        f.detail = "SYNCs went out unanswered";
        fail(f, now_ns);
        return;
      }
    }
  }

  // --- SDO jobs --------------------------------------------------------------------------------

  void add_job(int a, std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
               JobCheck check = JobCheck::none, bool upload = false) noexcept {
    AxisState& x = axes_[a];
    if (x.job_count == x.jobs.size()) return;  // sized for the longest list below
    x.jobs[x.job_count++] = SdoJob{index, sub, size, upload, value, check};
  }

  void emit_note(const DriveNote& note) noexcept {
    if (observer_) observer_->note(note);
  }
  DriveNote axis_note(NoteKind kind, int a, std::uint16_t index, std::uint8_t sub) const noexcept {
    DriveNote n;
    n.kind = kind;
    n.axis = a;
    n.node = axes_[a].node;
    n.index = index;
    n.sub = sub;
    n.time_ns = now_ns_;
    return n;
  }

  // An object the drive may lack: left out (and noted) when its EDS does not list it, or lists it
  // read-only for a write; else tried, and skipped on abort 0x06020000 / 0x06090011.
  bool add_optional(int a, std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                    JobCheck check = JobCheck::none, bool upload = false) noexcept {
    AxisState& x = axes_[a];
    if (x.setup && x.setup->objects.known) {
      const DictionaryEntry* e = x.setup->objects.find(index, sub);
      if (!e) {
        skipped(a, SdoJob{index, sub, size, upload, value, check, true}, 0);
        return false;
      }
      if (!upload && !e->writable()) {
        emit_note(axis_note(NoteKind::read_only, a, index, sub));
        return false;
      }
    }
    add_job(a, index, sub, value, size, check, upload);
    x.jobs[x.job_count - 1].optional = true;
    return true;
  }

  // What a skipped optional object means for the rest of the bring-up and the steps.
  void skipped(int a, const SdoJob& job, std::uint32_t code) noexcept {
    AxisState& x = axes_[a];
    DriveNote n =
        axis_note(job.check == JobCheck::supported_modes ? NoteKind::modes_unchecked : NoteKind::skipped, a,
                  job.index, job.sub);
    n.code = code;
    emit_note(n);
    if (job.index == object::profile_deceleration) x.has_deceleration = false;
    if (job.check == JobCheck::consumer_count ||
        (job.check == JobCheck::consumer_entry && job.sub == x.consumer_count))
      finish_heartbeat_jobs(a);
  }

  static bool absent(std::uint32_t abort_code) noexcept {
    return abort_code == sdo_abort::no_object || abort_code == sdo_abort::no_sub_index;
  }

  bool all_jobs_done() const noexcept {
    for (const AxisState& x : axes_)
      if (x.job_next < x.job_count || x.job_issued) return false;
    return true;
  }

  void service_sdo(int a, std::int64_t now_ns) noexcept {
    AxisState& x = axes_[a];
    if (x.job_issued) {
      const SdoStatus status = x.sdo.tick(now_ns);
      if (status == SdoStatus::in_progress) return;
      const SdoJob& job = x.jobs[x.job_next];
      x.job_issued = false;
      if (status == SdoStatus::done) {
        ++x.job_next;
        job_done(a, job, x.sdo.value(), now_ns);
        return;
      }
      if (status == SdoStatus::aborted && phase_ == ControllerPhase::configuring) {
        const std::uint32_t code = x.sdo.abort_code();
        if (job.optional && (absent(code) || job.upload)) {  // a report we can do without
          ++x.job_next;
          skipped(a, job, code);
          return;
        }
        if (job.check == JobCheck::probe && !absent(code)) {  // it exists (no value to read yet, say)
          ++x.job_next;
          return;
        }
        const bool pdo = pdo_object_name(job.index) != nullptr;
        if ((job.check == JobCheck::probe && absent(code)) || pdo) {
          Fault f = axis_fault(FaultClass::bring_up, a);
          f.detail = pdo ? "the drive did not take the PDO configuration"
                         : "the drive lacks an object serpentine needs";
          f.index = job.index;
          f.sub = job.sub;
          f.value = code;
          fail(f, now_ns);
          return;
        }
      }
      if (fault_ && (job.check == JobCheck::error_register || job.check == JobCheck::error_code)) {
        ++x.job_next;  // a diagnosis after the fault: what the drive does not answer is left out
        return;
      }
      Fault f =
          axis_fault(status == SdoStatus::timed_out ? FaultClass::sdo_timeout : FaultClass::sdo_abort, a);
      f.index = job.index;
      f.sub = job.sub;
      f.code = x.sdo.abort_code();
      f.elapsed_ns = config_.sdo_timeout_ns;
      if (status == SdoStatus::protocol_error) f.detail = x.sdo.error_message();
      const bool tell_server = x.sdo.should_send_abort();
      const CanFrame abort = x.sdo.abort_frame();
      fail(f, now_ns);
      if (tell_server) enqueue(abort);  // after fail(), which empties the queue
      return;
    }
    if (x.job_next >= x.job_count) return;
    const SdoJob& job = x.jobs[x.job_next];
    if (job.check == JobCheck::mode_display && now_ns < x.poll_due_ns) return;  // polled, not hammered
    CanFrame request;
    const SdoStartError started =
        job.upload ? x.sdo.upload(job.index, job.sub, now_ns, request)
                   : x.sdo.download(job.index, job.sub, job.value, job.size, now_ns, request);
    if (started != SdoStartError::none) return;  // busy cannot happen: one job at a time
    x.job_issued = true;
    enqueue(request);
  }

  void job_done(int a, const SdoJob& job, std::uint32_t value, std::int64_t now_ns) noexcept {
    AxisState& x = axes_[a];
    switch (job.check) {
      case JobCheck::none:
        if (job.index == object::modes_of_operation && !job.upload)
          x.mode_deadline_ns = now_ns + config_.mode_timeout_ns;  // 0x6061 has this long to show it
        break;
      case JobCheck::device_type:
        if ((value & 0xFFFF) != 0x0192) {
          Fault f = axis_fault(FaultClass::bring_up, a);
          f.detail = "not a CiA 402 drive";
          f.index = object::device_type;
          f.code = value;
          f.extra = 0x0192;
          fail(f, now_ns);
        }
        break;
      case JobCheck::mode_display:
        if ((value & 0xFF) != static_cast<std::uint8_t>(operation_mode::profile_position)) {
          if (now_ns < x.mode_deadline_ns) {  // real drives take a while to switch: ask again
            --x.job_next;
            x.poll_due_ns = now_ns + config_.sync_period_ns;
            break;
          }
          Fault f = axis_fault(FaultClass::bring_up, a);
          f.detail = "the drive did not take profile position mode";
          f.elapsed_ns = config_.mode_timeout_ns;
          f.index = object::modes_of_operation_display;
          f.code = value;
          f.extra = 1;
          fail(f, now_ns);
        }
        break;
      case JobCheck::arm_heartbeat:
        x.armed = true;
        x.heartbeat.start(now_ns);
        break;
      case JobCheck::velocity:
        x.velocity = job.value;
        break;
      case JobCheck::acceleration:
        x.acceleration = job.value;
        break;
      case JobCheck::deceleration:
        x.deceleration = job.value;
        break;
      case JobCheck::reaction:
        x.reacted = true;
        break;
      case JobCheck::poll_statusword:
        x.polled_statusword = static_cast<std::uint16_t>(value);
        x.polled_status = true;
        break;
      case JobCheck::poll_position:
        x.polled_position_value = static_cast<std::int32_t>(value);
        x.polled_position = true;
        break;
      case JobCheck::probe:
        break;
      case JobCheck::supported_modes:
        if (!(value & 1u)) {
          Fault f = axis_fault(FaultClass::bring_up, a);
          f.detail = "the drive does not support profile position mode (0x6502 bit 0)";
          f.index = job.index;
          f.code = value;
          f.extra = 1;
          fail(f, now_ns);
        }
        break;
      case JobCheck::verify:
      case JobCheck::pdo_done: {
        const std::uint32_t mask = job.size >= 4 ? 0xFFFFFFFFu : (1u << (8 * job.size)) - 1;
        if ((value & mask) != job.value) {
          Fault f = axis_fault(FaultClass::bring_up, a);
          f.detail = "the drive did not take the PDO configuration (read back)";
          f.index = job.index;
          f.sub = job.sub;
          f.code = value & mask;
          f.extra = job.value;
          fail(f, now_ns);
        } else if (job.check == JobCheck::pdo_done) {
          const bool receive = job.index == x.layout.rpdo_mapping();
          DriveNote n = axis_note(NoteKind::pdo_configured, a,
                                  receive ? x.layout.rpdo_communication() : x.layout.tpdo_communication(), 1);
          n.value = receive ? x.layout.rpdo_cob_id(x.node) : x.layout.tpdo_cob_id(x.node);
          n.code = receive ? x.layout.rpdo_transmission : x.layout.tpdo_transmission;
          emit_note(n);
        }
        break;
      }
      case JobCheck::error_register:
      case JobCheck::error_code: {
        DriveNote n =
            axis_note(job.check == JobCheck::error_register ? NoteKind::error_register : NoteKind::error_code,
                      a, job.index, 0);
        n.value = value & (job.check == JobCheck::error_register ? 0xFFu : 0xFFFFu);
        emit_note(n);
        break;
      }
      case JobCheck::consumer_count:
        x.consumer_count =
            static_cast<std::uint8_t>(std::min<std::uint32_t>(value & 0xFF, max_consumer_entries));
        x.consumer_free = 0;
        if (x.consumer_count == 0) {
          finish_heartbeat_jobs(a);
          break;
        }
        for (std::uint8_t sub = 1; sub <= x.consumer_count; ++sub) {
          add_job(a, object::consumer_heartbeat_time, sub, 0, 4, JobCheck::consumer_entry, true);
          x.jobs[x.job_count - 1].optional = true;  // unreadable: not taken as free
        }
        break;
      case JobCheck::consumer_entry: {
        // Ours already (a previous session), or free (node 0 or time 0): the first one wins.
        const std::uint32_t node = (value >> 16) & 0xFF, ms = value & 0xFFFF;
        if (x.consumer_free == 0 && (node == config_.host_node_id || node == 0 || ms == 0))
          x.consumer_free = job.sub;
        if (node == config_.host_node_id) x.consumer_free = job.sub;  // never two entries for us
        if (job.sub == x.consumer_count) finish_heartbeat_jobs(a);
        break;
      }
    }
  }

  static constexpr std::uint8_t max_consumer_entries = 16;

  // The heartbeat consumer entry (in the free sub-index found, if any), then the producer, from
  // whose confirmation on the drive's heartbeat is watched.
  void finish_heartbeat_jobs(int a) noexcept {
    AxisState& x = axes_[a];
    if (x.consumer_free != 0) {
      x.consumer_sub = x.consumer_free;
      const std::uint32_t entry = consumer_heartbeat_entry(config_.host_node_id, config_.drive_consumer_ms);
      add_job(a, object::consumer_heartbeat_time, x.consumer_sub, entry, 4);
      DriveNote n = axis_note(NoteKind::consumer_entry, a, object::consumer_heartbeat_time, x.consumer_sub);
      n.value = entry;
      emit_note(n);
    } else if (x.consumer_count > 0) {
      DriveNote n = axis_note(NoteKind::consumer_full, a, object::consumer_heartbeat_time, 0);
      n.value = x.consumer_count;
      emit_note(n);
    }
    add_job(a, object::producer_heartbeat_time, 0, config_.drive_heartbeat_ms, 2, JobCheck::arm_heartbeat);
  }

  void add_pdo(int a, const PdoSequence& sequence) noexcept {
    for (std::size_t k = 0; k < sequence.size(); ++k) {
      const PdoTransfer& t = sequence[k];
      const JobCheck check = !t.upload                  ? JobCheck::none
                             : k + 1 == sequence.size() ? JobCheck::pdo_done
                                                        : JobCheck::verify;
      add_job(a, t.index, t.sub, t.value, t.size, check, t.upload);
    }
  }

  // --- bring-up --------------------------------------------------------------------------------

  // The bring-up by SDO, per drive (DESIGN.md §5; the README lists it object by object).
  void begin_configuring(std::int64_t now_ns) noexcept {
    const DriveLimits& limits = plan_.limits;
    for (int a = 0; a < axes_count_; ++a) {
      AxisState& x = axes_[a];
      const auto u32 = [](std::int64_t v) { return static_cast<std::uint32_t>(v); };
      add_job(a, object::device_type, 0, 0, 4, JobCheck::device_type, true);
      if (!(x.setup && x.setup->objects.known))  // no EDS: the required objects must answer
        for (const std::uint16_t index : required_objects)
          if (index != object::device_type) add_job(a, index, 0, 0, 4, JobCheck::probe, true);
      add_optional(a, object::supported_drive_modes, 0, 0, 4, JobCheck::supported_modes, true);
      add_optional(a, object::error_register, 0, 0, 1, JobCheck::error_register, true);
      add_optional(a, object::error_code, 0, 0, 2, JobCheck::error_code, true);
      add_pdo(a, rpdo_sequence(x.layout, x.node));
      add_pdo(a, tpdo_sequence(x.layout, x.node));
      if (x.layout.disable_other_tpdos)
        for (int n = 1; n <= 4; ++n)
          if (n != x.layout.tpdo)
            add_optional(a, static_cast<std::uint16_t>(pdo::tpdo_communication + n - 1), 1,
                         cob::tpdo(n, x.node) | pdo::not_valid, 4);
      add_job(a, object::modes_of_operation, 0, static_cast<std::uint8_t>(operation_mode::profile_position),
              1);
      add_job(a, object::modes_of_operation_display, 0, 0, 1, JobCheck::mode_display, true);
      add_optional(a, object::software_position_limit, 1, u32(limits.min_position[a]), 4);
      add_optional(a, object::software_position_limit, 2, u32(limits.max_position[a]), 4);
      add_optional(a, object::max_profile_velocity, 0, u32(limits.max_velocity[a]), 4);
      add_job(a, object::profile_velocity, 0, u32(limits.max_velocity[a]), 4, JobCheck::velocity);
      add_job(a, object::profile_acceleration, 0, u32(limits.max_acceleration[a]), 4, JobCheck::acceleration);
      x.has_deceleration = add_optional(a, object::profile_deceleration, 0, u32(limits.max_acceleration[a]),
                                        4, JobCheck::deceleration);
      add_optional(a, object::quick_stop_option_code, 0, config_.quick_stop_option, 2);
      const double quick =
          static_cast<double>(limits.max_acceleration[a]) * config_.quick_stop_deceleration_factor;
      add_optional(a, object::quick_stop_deceleration, 0,
                   u32(std::min<double>(quick, std::numeric_limits<std::uint32_t>::max())), 4);
      x.consumer_count = x.consumer_sub = x.consumer_free = 0;
      if (!add_optional(a, object::consumer_heartbeat_time, 0, 0, 1, JobCheck::consumer_count, true))
        finish_heartbeat_jobs(a);
    }
    set_phase(ControllerPhase::configuring, now_ns);
  }

  void begin_starting(std::int64_t now_ns) noexcept {
    for (AxisState& x : axes_) x.job_count = x.job_next = 0;
    enqueue(nmt_frame(NmtCommand::start, 0));
    sync_running_ = true;
    next_sync_ns_ = now_ns;
    start_sync_ = syncs_enqueued_;
    phase_deadline_ns_ = now_ns + config_.state_timeout_ns;
    set_phase(ControllerPhase::starting, now_ns);
  }

  void tick_starting(std::int64_t now_ns) noexcept {
    bool all = true;
    for (int a = 0; a < axes_count_; ++a) {
      const AxisState& x = axes_[a];
      if (!(x.have_tpdo && x.tpdo_sync > start_sync_)) {
        all = false;
        if (now_ns > phase_deadline_ns_) {
          Fault f = axis_fault(FaultClass::pdo_timeout, a);
          f.elapsed_ns = config_.state_timeout_ns;
          f.detail = "none since NMT start";
          fail(f, now_ns);
          return;
        }
      }
    }
    if (!all) return;
    for (AxisState& x : axes_) {
      x.target = x.position;
      x.command_sync = start_sync_;
    }
    set_phase(ControllerPhase::enabling, now_ns);
  }

  static DriveState state_after(DriveState state, std::uint16_t word) noexcept {
    if (state == DriveState::fault)
      return word == controlword::fault_reset ? DriveState::switch_on_disabled : DriveState::fault;
    return next_state(next_state(state, decode_controlword(word)), decode_controlword(word));
  }

  Fault enabling_fault(int a, const char* why, std::int64_t now_ns) const noexcept {
    Fault f = axis_fault(FaultClass::bring_up, a);
    f.index = object::statusword;
    f.code = axes_[a].statusword;
    f.detail = why;
    f.elapsed_ns = now_ns - start_ns_;
    return f;
  }

  // The whole bring-up took too long (a drive that keeps changing state, or a slow bus).
  void bring_up_overdue(std::int64_t now_ns) noexcept {
    int a = 0;
    while (a + 1 < axes_count_ && axes_[a].enabled) ++a;
    if (phase_ == ControllerPhase::configuring)
      for (int b = 0; b < axes_count_; ++b)
        if (axes_[b].job_next < axes_[b].job_count || axes_[b].job_issued) {
          a = b;
          break;
        }
    fail(enabling_fault(a, "not operation enabled within the bring-up deadline", now_ns), now_ns);
  }

  void tick_enabling(std::int64_t now_ns) noexcept {
    bool all = true;
    for (int a = 0; a < axes_count_ && !fault_; ++a) {
      AxisState& x = axes_[a];
      if (x.enabled) continue;
      all = false;
      const bool seen = evidence(x);
      const DriveState state = decode_statusword(x.statusword);
      const bool faulted = state == DriveState::fault || state == DriveState::fault_reaction_active;
      if (x.awaiting) {
        if (seen && state == x.expected) {
          x.awaiting = false;
        } else if (seen && faulted && x.fault_resets > 0 && x.controlword != controlword::fault_reset) {
          // Cleared by its one reset, then faulted again (e.g. whenever its power stage is on).
          fail(enabling_fault(a, "faulted again after its one fault reset", now_ns), now_ns);
          return;
        } else if (seen && faulted && x.fault_resets == 0 && x.expected != DriveState::fault) {
          x.awaiting = false;  // a fault on the way: it gets its one reset below
        } else {
          if (now_ns > x.deadline_ns) {
            Fault f = axis_fault(FaultClass::bring_up, a);
            f.index = object::controlword;
            f.code = x.statusword;
            f.extra = static_cast<std::uint32_t>(x.expected);
            f.value = x.controlword;
            f.elapsed_ns = config_.state_timeout_ns;
            if (faulted && x.controlword == controlword::fault_reset)
              f.detail = "the fault persists after its fault reset";
            fail(f, now_ns);
          }
          continue;
        }
      } else if (!seen && x.commanded) {
        continue;
      }
      if (state == DriveState::operation_enabled && x.commanded) {
        x.enabled = true;
        continue;
      }
      if (faulted && x.fault_resets > 0) {  // never a second reset in one bring-up
        fail(enabling_fault(a, "faulted again after its one fault reset", now_ns), now_ns);
        return;
      }
      std::uint16_t word;
      if (state == DriveState::operation_enabled) {
        word = controlword::disable_operation;  // found enabled: re-enable, dropping old moves
      } else {
        const std::optional<std::uint16_t> next = controlword_towards_operation_enabled(state, x.controlword);
        if (!next) {  // a state the drive leaves by itself: wait, within the deadline
          x.commanded = true;
          x.awaiting = true;
          x.expected =
              state == DriveState::fault_reaction_active ? DriveState::fault : DriveState::switch_on_disabled;
          x.deadline_ns = now_ns + config_.state_timeout_ns;
          continue;
        }
        word = *next;
      }
      if (word == controlword::fault_reset) ++x.fault_resets;
      x.expected = state_after(state, word);
      x.awaiting = true;
      x.commanded = true;
      x.deadline_ns = now_ns + config_.state_timeout_ns;
      command(a, word, x.target);
    }
    if (fault_ || !all) return;
    for (AxisState& x : axes_)
      if (!x.enabled) return;
    enabled_ns_ = now_ns;
    begin_step(0, now_ns);
  }

  // --- steps -----------------------------------------------------------------------------------

  // Seconds to ns, saturated (no double -> int64 overflow for an absurd duration or tolerance).
  static std::int64_t to_ns(double s) noexcept {
    constexpr double most = 4e18;  // ns: 126 years, well inside int64
    const double ns = s * 1e9;
    if (!(ns > 0)) return 0;
    return ns < most ? static_cast<std::int64_t>(ns) : static_cast<std::int64_t>(most);
  }
  static std::int64_t saturating_add(std::int64_t a, std::int64_t b) noexcept {
    constexpr std::int64_t most = std::numeric_limits<std::int64_t>::max();
    return b > 0 && a > most - b ? most : a + b;
  }

  void begin_step(int k, std::int64_t now_ns) noexcept {
    step_ = k;
    if (k == 0) {
      for (int a = 0; a < axes_count_; ++a) {
        approach_from_[a] = axes_[a].position;
        approach_to_[a] = plan_.target(0, a);
      }
      if (config_.approach_start) {
        const MotionResult r = synchronize(approach_limits_, approach_from_, approach_to_, approach_velocity_,
                                           approach_acceleration_);
        approach_duration_ = r.duration;
      } else {
        approach_velocity_.setZero();
        approach_acceleration_.setZero();
        approach_duration_ = 0;
        for (int a = 0; a < axes_count_; ++a) {
          const std::int64_t off = approach_from_[a] - approach_to_[a];
          if (off > config_.start_window || -off > config_.start_window) {
            Fault f = axis_fault(FaultClass::start_mismatch, a);
            f.value = approach_from_[a];
            f.expected = approach_to_[a];
            f.extra = static_cast<std::uint32_t>(config_.start_window);
            fail(f, now_ns);
            return;
          }
        }
      }
    }
    for (int a = 0; a < axes_count_; ++a) {
      AxisState& x = axes_[a];
      const std::int64_t to = plan_.target(k, a);
      x.moves = k == 0 || to != plan_.target(k - 1, a);
      const std::int64_t v = k == 0 ? approach_velocity_[a] : plan_.velocity(k, a);
      const std::int64_t acc = k == 0 ? approach_acceleration_[a] : plan_.acceleration(k, a);
      if (!x.moves || v <= 0 || acc <= 0) continue;
      const auto u32 = [](std::int64_t value) { return static_cast<std::uint32_t>(value); };
      if (x.velocity != u32(v))
        add_job(a, object::profile_velocity, 0, u32(v), 4, JobCheck::velocity);
      else
        ++stats_.sdo_writes_skipped;
      if (x.acceleration != u32(acc))
        add_job(a, object::profile_acceleration, 0, u32(acc), 4, JobCheck::acceleration);
      else
        ++stats_.sdo_writes_skipped;
      if (x.deceleration != u32(acc) && x.has_deceleration)
        add_job(a, object::profile_deceleration, 0, u32(acc), 4, JobCheck::deceleration);
      else
        ++stats_.sdo_writes_skipped;
    }
    set_phase(ControllerPhase::profiles, now_ns);
  }

  void send_set_points(std::int64_t now_ns) noexcept {
    for (AxisState& x : axes_) x.job_count = x.job_next = 0;
    const int k = step_;
    const double duration = k == 0 ? approach_duration_ : plan_.duration[k];
    const double margin_s = duration * (1.0 + config_.step_margin_fraction) + plan_.limits.end_tolerance;
    step_budget_ns_ = saturating_add(to_ns(margin_s), config_.step_margin_ns);
    step_planned_ns_ = to_ns(duration);
    step_started_ns_ = now_ns;
    for (int a = 0; a < axes_count_; ++a) {
      AxisState& x = axes_[a];
      const std::int64_t to = plan_.target(k, a);
      if (x.moves) {
        command(a, controlword::enable_operation | controlword::new_set_point, to);
        x.set_point = SetPoint::requested;
      } else {
        x.command_sync = syncs_enqueued_;  // done is judged on TPDOs from now on
        x.set_point = SetPoint::cleared;
      }
    }
    set_phase(ControllerPhase::moving, now_ns);
  }

  void tick_moving(std::int64_t now_ns) noexcept {
    bool all = true;
    for (int a = 0; a < axes_count_ && !fault_; ++a) {
      AxisState& x = axes_[a];
      const std::uint16_t word = x.statusword;
      switch (x.set_point) {
        case SetPoint::requested:
          if (evidence(x) && (word & statusword::set_point_acknowledge)) {
            command(a, controlword::enable_operation, x.target);  // bit 4 cleared
            x.set_point = SetPoint::acknowledged;
          } else if (now_ns - step_started_ns_ > config_.set_point_timeout_ns) {
            Fault f = axis_fault(FaultClass::set_point_refused, a);
            f.code = word;
            f.expected = x.target;
            f.detail = (word & statusword::internal_limit_active)
                           ? "internal limit active (target outside the software position limits)"
                           : "no set-point acknowledge (statusword bit 12) in time";
            fail(f, now_ns);
          }
          break;
        case SetPoint::acknowledged:
          if (evidence(x) && !(word & statusword::set_point_acknowledge)) x.set_point = SetPoint::cleared;
          break;
        case SetPoint::cleared:
        case SetPoint::reached:
          break;
      }
      if (x.set_point == SetPoint::cleared && evidence(x) && (word & statusword::target_reached) &&
          !(word & statusword::set_point_acknowledge)) {
        const std::int64_t off = static_cast<std::int64_t>(x.position) - x.target;
        if (off <= config_.target_window && -off <= config_.target_window) x.set_point = SetPoint::reached;
      }
      if (x.set_point != SetPoint::reached) all = false;
    }
    if (fault_) return;
    if (all) {
      complete_step(now_ns);
      return;
    }
    if (now_ns - step_started_ns_ > step_budget_ns_) {
      for (int a = 0; a < axes_count_; ++a) {
        const AxisState& x = axes_[a];
        if (x.set_point == SetPoint::reached) continue;
        Fault f = axis_fault(FaultClass::step_overrun, a);
        f.value = x.position;
        f.expected = x.target;
        f.code = static_cast<std::uint32_t>(step_planned_ns_ / 1'000'000);
        f.elapsed_ns = now_ns - step_started_ns_;
        fail(f, now_ns);
        return;
      }
    }
  }

  void complete_step(std::int64_t now_ns) noexcept {
    completed_step_ = step_;
    completed_ns_ = now_ns;
    if (observer_) observer_->step_completed(step_, now_ns);
    if (fault_) return;
    if (config_.hold_after_step) {
      set_phase(ControllerPhase::holding, now_ns);
      return;
    }
    advance(now_ns);
  }

  void advance(std::int64_t now_ns) noexcept {
    if (step_ < last_step_) {
      begin_step(step_ + 1, now_ns);
      return;
    }
    begin_disarming(now_ns, ControllerPhase::completed);
  }

  void begin_disarming(std::int64_t now_ns, ControllerPhase end) noexcept {
    end_phase_ = end;
    if (!config_.disarm_at_end && end != ControllerPhase::completed) {
      set_phase(end, now_ns);
      return;
    }
    for (int a = 0; a < axes_count_; ++a) {
      axes_[a].job_count = axes_[a].job_next = 0;
      axes_[a].job_issued = false;
      axes_[a].sdo.reset();
      if (config_.disarm_at_end && axes_[a].consumer_sub != 0)
        add_job(a, object::consumer_heartbeat_time, axes_[a].consumer_sub, 0, 4);
    }
    disarm_sent_ = !config_.disarm_at_end;  // without disarming: only the heartbeat check below
    phase_deadline_ns_ = now_ns + config_.stop_timeout_ns;
    set_phase(ControllerPhase::disarming, now_ns);
  }

  // Every watched drive has sent a heartbeat since the last step was confirmed: a producer lost
  // during that step is not let go unreported (the watch keeps running until then, and reports
  // it after 2.5 periods).
  bool heartbeats_after_last_step() const noexcept {
    for (const AxisState& x : axes_)
      if (x.armed && !(x.heartbeat.seen() && x.heartbeat.last_heartbeat_ns() > completed_ns_)) return false;
    return true;
  }

  void tick_disarming(std::int64_t now_ns) noexcept {
    if (!all_jobs_done()) {
      if (end_phase_ == ControllerPhase::stopped && now_ns > phase_deadline_ns_)
        set_phase(end_phase_, now_ns);
      return;
    }
    // Still operational (PDOs, and so a quick stop by RPDO1, work) until every heartbeat is in.
    if (end_phase_ == ControllerPhase::completed && !heartbeats_after_last_step()) return;
    if (!disarm_sent_) {
      enqueue(nmt_frame(NmtCommand::enter_pre_operational, 0));
      sync_running_ = false;
      disarm_sent_ = true;
      return;
    }
    if (tx_count_ == 0 || now_ns > phase_deadline_ns_) set_phase(end_phase_, now_ns);
  }

  // The reaction by SDO for a drive that is not operational (it ignores RPDO1, SDO still works
  // in pre-operational): 0x6040 = the reaction, then 0x6041 / 0x6064 read until it stands.
  void begin_sdo_reaction(int a) noexcept {
    AxisState& x = axes_[a];
    x.sdo_reaction = true;
    x.job_count = x.job_next = 0;
    x.job_issued = false;
    x.sdo.reset();
    if (x.heartbeat.state() == NmtState::stopped)  // only NMT in stopped: to pre-operational first
      enqueue(nmt_frame(NmtCommand::enter_pre_operational, x.node));
    add_job(a, object::controlword, 0, reaction_controlword(), 2, JobCheck::reaction);
    add_poll(a);
  }

  void add_poll(int a) noexcept {
    AxisState& x = axes_[a];
    x.polled_status = x.polled_position = false;
    add_job(a, object::statusword, 0, 0, 2, JobCheck::poll_statusword, true);
    add_job(a, object::position_actual, 0, 0, 4, JobCheck::poll_position, true);
  }

  // Standstill as observed after the reaction, from a statusword and a position (and the
  // previous position of the same source).
  static bool stands_still(std::uint16_t word, int unchanged, bool halt) noexcept {
    const DriveState state = decode_statusword(word);
    const bool enabled = state == DriveState::operation_enabled || state == DriveState::quick_stop_active;
    if (!enabled) return true;
    if (halt) return (word & statusword::target_reached) && unchanged >= 1;
    return unchanged >= 2;
  }

  void tick_sdo_reaction(int a, bool halt, std::int64_t now_ns) noexcept {
    AxisState& x = axes_[a];
    if (x.job_next >= x.job_count && !x.job_issued) {
      if (x.reacted && x.polled_status && x.polled_position) {
        x.polled_unchanged =
            x.have_polled && x.last_polled_position == x.polled_position_value ? x.polled_unchanged + 1 : 0;
        x.have_polled = true;
        x.last_polled_position = x.polled_position_value;
        x.still = stands_still(x.polled_statusword, x.polled_unchanged, halt);
        x.polled_status = x.polled_position = false;
        x.poll_due_ns = now_ns + config_.sync_period_ns;  // positions compared a SYNC period apart
      }
      if (x.still) return;
      if (now_ns < x.poll_due_ns) return;
      x.job_count = x.job_next = 0;
      if (!x.reacted) add_job(a, object::controlword, 0, reaction_controlword(), 2, JobCheck::reaction);
      add_poll(a);
    }
    service_sdo(a, now_ns);  // a failed transfer is retried (the fault is already raised)
  }

  // After an EMCY: the drive's error register and error code, in words (notes), read by SDO
  // while the arm stops (a drive busy with the SDO reaction is not asked).
  void diagnose_emcy(int a, std::int64_t now_ns) noexcept {
    AxisState& x = axes_[a];
    if (x.job_count == 0) {
      add_job(a, object::error_register, 0, 0, 1, JobCheck::error_register, true);
      add_job(a, object::error_code, 0, 0, 2, JobCheck::error_code, true);
    }
    service_sdo(a, now_ns);
    if (x.job_next >= x.job_count && !x.job_issued) {
      x.diagnose = false;
      x.job_count = x.job_next = 0;
    }
  }

  void tick_stopping(std::int64_t now_ns) noexcept {
    const bool halt = fault_.reaction == Reaction::halt;
    bool all = true;
    for (int a = 0; a < axes_count_; ++a) {
      AxisState& x = axes_[a];
      if (x.diagnose && !x.sdo_reaction) diagnose_emcy(a, now_ns);
      if (!x.still) {
        const NmtState nmt = x.heartbeat.state();
        if (!x.sdo_reaction && x.heartbeat.seen() && !x.heartbeat.missing() &&
            (nmt == NmtState::pre_operational || nmt == NmtState::stopped))
          begin_sdo_reaction(a);  // it ignores the RPDO1 reaction
        if (evidence(x)) {        // a TPDO1 answering a SYNC after the RPDO1 reaction
          x.unchanged = x.have_previous && x.previous_position == x.position ? x.unchanged + 1 : 0;
          x.still = stands_still(x.statusword, x.unchanged, halt);
        }
        if (x.sdo_reaction && !x.still) tick_sdo_reaction(a, halt, now_ns);
        if (x.still && x.sdo_reaction) {
          x.job_count = x.job_next = 0;
          x.job_issued = false;
          x.sdo.reset();
        }
      }
      all = all && x.still && !(x.diagnose && !x.sdo_reaction);
    }
    if (all) {
      standstill_confirmed_ = true;
      if (halt)
        begin_disarming(now_ns, ControllerPhase::stopped);
      else
        set_phase(ControllerPhase::stopped, now_ns);
      return;
    }
    if (now_ns > stop_deadline_ns_) set_phase(ControllerPhase::stopped, now_ns);
  }

  const Plan& plan_;
  ControllerConfig config_;
  ControllerObserver* observer_;
  int axes_count_ = 0;
  int last_step_ = 0;
  std::array<std::int16_t, 128> node_axis_{};
  std::vector<AxisState> axes_;

  // TX ring.
  std::vector<CanFrame> tx_;
  std::size_t tx_head_ = 0, tx_count_ = 0;
  std::int64_t tx_blocked_since_ns_ = -1;
  std::uint64_t syncs_enqueued_ = 0, syncs_sent_ = 0, start_sync_ = 0, syncs_in_queue_ = 0;

  ControllerPhase phase_ = ControllerPhase::idle;
  ControllerPhase end_phase_ = ControllerPhase::completed;
  Fault fault_;
  ControllerStats stats_;
  BusEvent last_bus_event_ = BusEvent::other;
  std::int64_t now_ns_ = 0, start_ns_ = 0, enabled_ns_ = -1;
  std::int64_t phase_deadline_ns_ = 0, stop_deadline_ns_ = 0;
  std::int64_t next_heartbeat_ns_ = 0, next_sync_ns_ = 0;
  bool sync_running_ = false, disarm_sent_ = false, standstill_confirmed_ = false;

  int step_ = -1, completed_step_ = -1, recorded_step_ = -1;
  std::int64_t step_started_ns_ = 0, step_budget_ns_ = 0, step_planned_ns_ = 0, completed_ns_ = 0;

  DriveLimits approach_limits_;
  Counts approach_from_, approach_to_, approach_velocity_, approach_acceleration_;
  double approach_duration_ = 0;
};

}  // namespace serpentine::canopen
