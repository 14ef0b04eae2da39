#pragma once
// What a Controller is told and what it tells (controller.hpp, docs/design.md §9): its timeouts and
// windows, the observer it reports progress to, and its counters. Apart from the executor so
// that the command line and the bindings can build a configuration without it.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "serpentine/canopen/bring_up.hpp"
#include "serpentine/canopen/controller_fault.hpp"
#include "serpentine/canopen/controller_phase.hpp"
#include "serpentine/canopen/frame.hpp"
#include "serpentine/setpoint_stream.hpp"

namespace serpentine::canopen {

/// How the steps run on the drives (docs/design.md §9, §15).
enum class MotionMode : std::uint8_t {
  profile_position,  ///< stop-and-go: one profile position move per step (0x6060 = 1)
  continuous,        ///< cyclic synchronous position (0x6060 = 8): a streamed set-point every SYNC
};

inline const char* motion_mode_name(MotionMode mode) noexcept {
  return mode == MotionMode::continuous ? "continuous" : "profile";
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
  /// counts/s: after a fault an axis stands still only when it moves at most this (the change of
  /// 0x6064 between two TPDOs), whatever its state says. 200 = 2 counts per 10 ms SYNC period,
  /// an encoder's jitter at rest.
  double standstill_velocity = 200;
  std::int32_t target_window = 10;               ///< counts: |actual - target| for done
  std::int32_t start_window = 10;                ///< counts: the drives must be this near step 0
  bool approach_start = false;                   ///< move to step 0 instead of requiring it
  double approach_speed_fraction = 0.25;         ///< of the drive limits, for that move
  bool hold_after_step = false;                  ///< wait for step_recorded(k) before step k+1
  bool disarm_at_end = true;                     ///< 0x1016:n = 0 and NMT pre-op when done
  int last_step = -1;                            ///< run steps 0..last_step (-1: all)
  std::int64_t mode_timeout_ns = 1'000'000'000;  ///< 0x6061 polled until it shows mode 1
  std::uint16_t quick_stop_option = 2;           ///< 0x605A: quick stop ramp, then disabled
  double quick_stop_deceleration_factor = 2.0;   ///< 0x6085 = this x the max acceleration
  /// 0x6007, what a drive does when it loses us (our heartbeat, CiA 402): 0 nothing, 1 fault,
  /// 2 disable voltage, 3 quick stop. Quick stop: the arm ramps down with 0x6085 and holds,
  /// the same reaction the controller itself gives to a fault (DESIGN.md §5).
  std::int16_t abort_connection_option = 3;
  // 0x6067 (position window) is target_window: the drive's target reached then means ours.
  std::vector<DriveSetup> drives;  ///< per node; others: default PDOs, probed
  /// Continuous asks every drive for CSP (0x6502 bit 7); if any lacks it the whole run falls
  /// back to profile position, each such drive named in a DriveNote (Controller::continuous()).
  MotionMode motion = MotionMode::profile_position;
  /// counts, continuous only: written to 0x6065 (optional object) and checked by the controller
  /// itself: |0x6064 - the set-point sent the SYNC before| beyond it is a following error.
  std::int32_t following_error_window = 5000;
  /// The set-point stream of the continuous mode (its period is always sync_period_ns).
  StreamOptions stream;
  /// Continuous only: the waypoints come from push_waypoint(), not from the table's rows.
  bool online = false;
  /// Continuous with hold_after_step: the stream is never given step j > recorded + lookahead.
  int lookahead = 8;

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
    if (!(standstill_velocity >= 0 && standstill_velocity < 1e9))
      return bad("standstill_velocity", "expected a finite velocity >= 0 counts/s");
    if (target_window < 0 || start_window < 0) return bad("windows", "expected >= 0 counts");
    if (!(approach_speed_fraction > 0 && approach_speed_fraction <= 1))
      return bad("approach_speed_fraction", "expected 0 < f <= 1");
    if (abort_connection_option < 0 || abort_connection_option > 3)
      return bad("abort_connection_option",
                 "expected 0 (no action), 1 (fault), 2 (disable voltage) or 3 (quick stop), got " +
                     std::to_string(abort_connection_option));
    if (!(quick_stop_deceleration_factor >= 1 && quick_stop_deceleration_factor <= 100))
      return bad("quick_stop_deceleration_factor", "expected 1 .. 100");
    if (motion == MotionMode::continuous) {
      if (sync_period_ns % 1'000'000 != 0 || sync_period_ns > 255'000'000)
        return bad("sync_period_ns",
                   "continuous motion writes it to 0x60C2:1 in ms: expected whole ms, 1 .. 255 ms, got " +
                       std::to_string(sync_period_ns) + " ns");
      if (following_error_window <= 0)
        return bad("following_error_window",
                   "expected > 0 counts, got " + std::to_string(following_error_window));
      if (stream.capacity < 2 || stream.capacity > 4096)
        return bad("stream.capacity", "expected 2 .. 4096 waypoints, got " + std::to_string(stream.capacity));
      if (stream.grid < 1 || stream.grid > 4096)
        return bad("stream.grid",
                   "expected 1 .. 4096 points per segment, got " + std::to_string(stream.grid));
      if (!(stream.margin > 0 && stream.margin <= 1))
        return bad("stream.margin", "expected 0 < margin <= 1, got " + std::to_string(stream.margin));
      if (lookahead < 1)
        return bad("lookahead", "expected at least 1 step, got " + std::to_string(lookahead));
    } else if (online) {
      return bad("online", "waypoints pushed online need motion = continuous");
    }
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
  /// counts, continuous: the largest |0x6064 - set-point of the SYNC before| the controller saw
  std::int64_t max_following_error = 0;
};

}  // namespace serpentine::canopen
