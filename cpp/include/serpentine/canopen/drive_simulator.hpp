#pragma once
// A CiA 402 servo drive on CANopen, simulated without I/O: frames and time in
// (`receive`, `tick`), frames out (`collect`). It stands in for the real drives in every test
// (docs/design.md §10.2), so it is strict where a real drive is strict (SDO aborts, the FSA, software
// limits) and it can misbehave on request (the fault injection API at the end of the class).
//
// Model:
// - NMT: boots into pre-operational with a boot-up message on the first `tick`; SDO in
//   pre-operational and operational, PDOs only in operational, only NMT in stopped.
// - Heartbeat producer 0x1017 (ms, 0 = off) and consumer entries 0x1016:1..N (node << 16 | ms,
//   N = `consumer_entries`): when a monitored heartbeat (usually the host's) stops, the drive
//   sends EMCY 0x8130 and faults if it was enabled, the reaction of 0x6007 option 1.
// - CiA 402 FSA as in cia402.hpp; quick stop ramps down with 0x6085 (option code 0x605A = 2,
//   or with 0x6084 for option 1) and then disables. Leaving operation enabled any other way stops the
//   motor at once (the simulator has no mechanics to coast).
// - Profile position mode (0x6060 = 1): a rising edge of controlword bit 4 takes 0x607A (absolute,
//   or relative to the last target with bit 6) if it lies within 0x607D, acknowledges with
//   statusword bit 12 until bit 4 falls, and runs a trapezoid with 0x6081 (capped by 0x607F),
//   0x6083 and 0x6084. Bit 5 = 1 replaces the running move at once; bit 5 = 0 buffers one
//   set-point that starts when the running move ends (a second one is not acknowledged).
//   A target outside 0x607D is refused: no acknowledge, statusword bit 11 (internal limit
//   active) until the next accepted set-point. Halt (bit 8) ramps down with 0x6084 and resumes
//   the move when released. Bit 10 = move finished and within `position_window` of the target
//   (or, while halted, standing still).
// - Object dictionary: the table `detail::drive_objects`. Unknown index -> 0x06020000, unknown
//   sub-index -> 0x06090011, write to a read-only object -> 0x06010002, wrong size ->
//   0x06070010, 0x6060 other than 0 / 1 -> 0x06090030, 0x607A outside 0x607D -> 0x06090031 /
//   0x06090032, zero velocity or acceleration -> 0x06090032; segmented / block -> 0x05040001.
// - Units: positions in counts, velocities in counts/s, accelerations in counts/s^2.
// - PDOs (drive_pdos.hpp): four RPDOs and four TPDOs, configured by SDO under the CiA 301 rules,
//   starting from a factory map unlike the controller's (`pdo_map`). An RPDO shorter than its
//   mapping is not processed (EMCY 0x8210); a TPDO goes out on every n-th SYNC (type 1..240) or
//   when its data change (254/255).
// - Cyclic synchronous position (0x6060 = 8, when 0x6502 has bit 7): in operation enabled every
//   new 0x607A (RPDO or SDO) is reached linearly over one interpolation period 0x60C2 from where
//   the demand is, no faster than 0x607F (a slower interpolation, and the lag it leaves, is
//   the following error: statusword bit 13 and EMCY 0x8611 when the part of the previous
//   set-point not reached when the next arrives exceeds 0x6065). A target outside 0x607D is
//   clamped to it (statusword bit 11). Statusword bit 12 = following the command. Quick stop
//   ramps down from the current CSP velocity with 0x6085 (or 0x6084); halt (bit 8) ramps down
//   with 0x6084 and ignores set-points while it is set.
// - Motion is closed-form in time, so results do not depend on how often `tick` is called.
//
// Nothing allocates after construction and nothing throws: the outbox is a fixed array.
//
// The configuration and counters: drive_simulator_config.hpp; the object table and the motion
// profile: detail/drive_objects.hpp, serpentine/trapezoid.hpp; the parts of the drive are
// defined in detail/drive_simulator_{nmt,objects,cia402}.hpp, included at the end.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "serpentine/canopen/cia402.hpp"
#include "serpentine/canopen/detail/drive_objects.hpp"
#include "serpentine/canopen/drive_pdos.hpp"
#include "serpentine/canopen/drive_simulator_config.hpp"
#include "serpentine/canopen/emcy.hpp"
#include "serpentine/canopen/frame.hpp"
#include "serpentine/canopen/nmt.hpp"
#include "serpentine/canopen/sdo.hpp"
#include "serpentine/trapezoid.hpp"

namespace serpentine::canopen {

class DriveSimulator {
 public:
  static constexpr std::size_t outbox_capacity = 64;

  explicit DriveSimulator(const DriveConfig& config = DriveConfig{}) noexcept : config_(config) {
    position_ = config.initial_position;
    reset_application();
  }

  // -------------------------------------------------------------------------------------------
  // Frames and time. Calls must come with non-decreasing `now_ns`; an earlier time is taken
  // as the latest one seen.

  /// One frame from the bus. Advances the drive to `now_ns` first, as a `tick` would.
  ReceiveStatus receive(const CanFrame& frame, std::int64_t now_ns) noexcept {
    tick(now_ns);
    now_ns = now_ns_;
    if (!relevant(frame)) return ReceiveStatus::ignored;
    if (push_back_count_ > 0 && addressed_to_me(frame)) {
      --push_back_count_;
      ++counters_.frames_pushed_back;
      return ReceiveStatus::tx_queue_full;
    }
    if (drop_count_ > 0) {
      --drop_count_;
      ++counters_.frames_dropped;
      return ReceiveStatus::dropped;
    }
    ++counters_.frames_accepted;
    const CobId cob_id = classify(frame.id);
    switch (cob_id.function) {
      case CobFunction::nmt:
        handle_nmt(frame, now_ns);
        break;
      case CobFunction::sync:
        handle_sync(now_ns);
        break;
      case CobFunction::sdo_rx:
        if (nmt_ != NmtState::stopped) handle_sdo(frame, now_ns);
        break;
      case CobFunction::rpdo1:
      case CobFunction::rpdo2:
      case CobFunction::rpdo3:
      case CobFunction::rpdo4:
        if (nmt_ == NmtState::operational) handle_rpdo(frame, now_ns);
        break;
      case CobFunction::heartbeat:
        for (std::size_t k = 0; k < consumer_count(); ++k)
          if (consumer_configured(k) && consumer_node(k) == cob_id.node) {
            consumers_[k].seen = true;
            consumers_[k].timed_out = false;
            consumers_[k].last_ns = now_ns;
          }
        break;
      default:
        break;
    }
    return ReceiveStatus::accepted;
  }

  /// Lets time pass: boot-up on the first call, motion, fault reaction, following error,
  /// heartbeat production and consumption.
  void tick(std::int64_t now_ns) noexcept {
    if (now_ns < now_ns_) now_ns = now_ns_;
    now_ns_ = now_ns;
    if (!booted_) boot(now_ns);
    update_motion(now_ns);
    if (state_ == DriveState::fault_reaction_active && now_ns >= fault_reaction_end_ns_)
      state_ = DriveState::fault;
    update_following_error(now_ns);
    produce_heartbeat(now_ns);
    consume_heartbeat(now_ns);
    send_changed_tpdos(now_ns);
  }

  /// Moves the frames due by `now_ns` into `out` (at most `capacity`), oldest first; the rest
  /// wait for the next call. Returns how many were written.
  std::size_t collect(std::int64_t now_ns, CanFrame* out, std::size_t capacity) noexcept {
    std::size_t written = 0, kept = 0;
    for (std::size_t i = 0; i < outbox_size_; ++i) {
      if (outbox_[i].release_ns <= now_ns && written < capacity)
        out[written++] = outbox_[i].frame;
      else
        outbox_[kept++] = outbox_[i];
    }
    outbox_size_ = kept;
    return written;
  }
  template <std::size_t N>
  std::size_t collect(std::int64_t now_ns, std::array<CanFrame, N>& out) noexcept {
    return collect(now_ns, out.data(), N);
  }
  /// Frames waiting in the outbox, due or not.
  std::size_t pending_frames() const noexcept { return outbox_size_; }

  // -------------------------------------------------------------------------------------------
  // Observation (what a test checks against what the host believes).

  std::uint8_t node_id() const noexcept { return config_.node_id; }
  const DriveConfig& config() const noexcept { return config_; }
  bool booted() const noexcept { return booted_; }
  NmtState nmt_state() const noexcept { return nmt_; }
  DriveState drive_state() const noexcept { return state_; }
  std::uint16_t statusword() const noexcept {
    std::uint16_t word = statusword_state_bits(state_) | statusword::remote;
    if (state_ == DriveState::ready_to_switch_on || state_ == DriveState::switched_on ||
        state_ == DriveState::operation_enabled || state_ == DriveState::quick_stop_active)
      word |= statusword::voltage_enabled;
    const bool still = !moving_;
    const bool at_target =
        std::abs(static_cast<std::int64_t>(position_actual()) - active_target_) <= position_window_;
    if (halted_ ? still : still && at_target) word |= statusword::target_reached;
    if (internal_limit_) word |= statusword::internal_limit_active;
    // In CSP bit 12 says the drive follows the command value.
    if (set_point_acknowledged_ || in_csp()) word |= statusword::set_point_acknowledge;
    if (following_error_active()) word |= statusword::following_error;
    return word;
  }
  std::uint16_t controlword() const noexcept { return controlword_; }
  /// 0x6061: the mode of 0x6060 once `mode_switch_ns` has passed since it was written.
  std::int8_t mode_of_operation_display() const noexcept {
    return now_ns_ - mode_set_ns_ >= config_.mode_switch_ns ? mode_ : previous_mode_;
  }
  std::int32_t position_actual() const noexcept {
    const double actual = std::round(position_) - following_lag_;
    return static_cast<std::int32_t>(std::clamp(actual, -2147483648.0, 2147483647.0));
  }
  /// The trajectory's position, before any injected lag, counts.
  double demand_position() const noexcept { return position_; }
  double demand_velocity() const noexcept { return velocity_; }
  bool moving() const noexcept { return moving_; }
  /// The target of the move being run (or last run).
  std::int32_t active_target() const noexcept { return active_target_; }
  /// When the running move will end (meaningful while moving).
  std::int64_t move_end_ns() const noexcept { return profile_.end_ns(); }
  std::int32_t target_position_object() const noexcept { return target_position_; }
  std::uint8_t error_register() const noexcept { return error_register_; }
  std::uint16_t heartbeat_producer_ms() const noexcept { return heartbeat_ms_; }
  const DriveCounters& counters() const noexcept { return counters_; }

  // -------------------------------------------------------------------------------------------
  // Fault injection. Each models a failure the host must detect and react to (docs/design.md §10.2).

  /// The next `count` frames meant for this drive are lost on the way (the host learns only
  /// from a timeout).
  void drop_next_frames(std::uint32_t count) noexcept { drop_count_ = count; }
  /// Answers (SDO responses, TPDOs, PDO-length EMCYs) leave `delay_ns` after their request; 0 ends it.
  void delay_responses(std::int64_t delay_ns) noexcept {
    response_delay_ns_ = std::max<std::int64_t>(0, delay_ns);
  }
  /// The heartbeat producer falls silent (true) or resumes (false).
  void stop_heartbeat(bool stopped = true) noexcept { heartbeat_stopped_ = stopped; }
  /// A drive fault: EMCY `error_code` now, fault reaction active, then fault.
  void raise_fault(std::int64_t now_ns, std::uint16_t error_code = emcy_code::generic) noexcept {
    tick(now_ns);
    enter_fault(now_ns_, error_code);
  }
  /// The actual position trails the demand by `lag_counts`; beyond 0x6065 while enabled this
  /// sets statusword bit 13 and sends EMCY 0x8611. 0 removes the lag.
  void raise_following_error(std::int32_t lag_counts) noexcept { following_lag_ = lag_counts; }
  /// The next SDO request (upload or download) is answered with this abort and not executed.
  void abort_next_sdo(std::uint32_t abort_code) noexcept {
    abort_next_sdo_ = true;
    injected_abort_code_ = abort_code;
  }
  /// Power cycle: boot-up message, pre-operational, FSA back to switch on disabled, the object
  /// dictionary back to the configuration. The position is kept (absolute encoder); bus-level
  /// injections (drop, delay, push back) stay, device-level ones are cleared.
  void reboot(std::int64_t now_ns) noexcept {
    tick(now_ns);
    reset_application();
    boot(now_ns_);
  }
  /// The next `count` frames the host addresses to this drive alone (SDO, RPDO1, NMT to this
  /// node) are refused with `tx_queue_full`, as a full SocketCAN queue answers ENOBUFS.
  void push_back_next_frames(std::uint32_t count) noexcept { push_back_count_ = count; }

 private:
  struct Outgoing {
    std::int64_t release_ns;
    CanFrame frame;
  };

  // --- dispatch --------------------------------------------------------------------------------

  std::size_t consumer_count() const noexcept {
    return std::clamp<std::size_t>(config_.consumer_entries, 1, consumers_.size());
  }
  bool consumer_configured(std::size_t k) const noexcept {
    const std::uint32_t entry = consumers_[k].entry;
    return ((entry >> 16) & 0xFF) != 0 && (entry & 0xFFFF) != 0;
  }
  std::uint8_t consumer_node(std::size_t k) const noexcept {
    return static_cast<std::uint8_t>((consumers_[k].entry >> 16) & 0x7F);
  }
  bool watches(std::uint8_t node) const noexcept {
    for (std::size_t k = 0; k < consumer_count(); ++k)
      if (consumer_configured(k) && consumer_node(k) == node) return true;
    return false;
  }
  bool my_rpdo(const CanFrame& frame) const noexcept { return pdos_.rpdo_for(frame.id) != nullptr; }

  bool relevant(const CanFrame& frame) const noexcept {
    if (!booted_) return false;
    const CobId cob_id = classify(frame.id);
    switch (cob_id.function) {
      case CobFunction::nmt:
        return frame.dlc < 2 || frame.data[1] == 0 || frame.data[1] == config_.node_id;
      case CobFunction::sync:
        return true;
      case CobFunction::sdo_rx:
        return cob_id.node == config_.node_id;
      case CobFunction::rpdo1:
      case CobFunction::rpdo2:
      case CobFunction::rpdo3:
      case CobFunction::rpdo4:
        return my_rpdo(frame);
      case CobFunction::heartbeat:
        return watches(cob_id.node);
      default:
        return false;
    }
  }

  bool addressed_to_me(const CanFrame& frame) const noexcept {
    const CobId cob_id = classify(frame.id);
    if (cob_id.function == CobFunction::nmt) return frame.dlc >= 2 && frame.data[1] == config_.node_id;
    return (cob_id.function == CobFunction::sdo_rx && cob_id.node == config_.node_id) || my_rpdo(frame);
  }

  void emit(const CanFrame& frame, std::int64_t release_ns) noexcept {
    if (outbox_size_ == outbox_.size()) {
      ++counters_.outbox_overflows;
      return;
    }
    outbox_[outbox_size_++] = {release_ns, frame};
  }
  void respond(const CanFrame& frame, std::int64_t now_ns) noexcept {
    emit(frame, now_ns + response_delay_ns_);
  }

  void send_emcy(std::uint16_t code, std::uint8_t reg, std::int64_t release_ns) noexcept {
    if (nmt_ == NmtState::stopped) return;  // CiA 301: no EMCY in stopped
    ++counters_.emcys;
    emit(emcy_frame(config_.node_id, code, reg), release_ns);
  }

  // --- NMT and heartbeat (detail/drive_simulator_nmt.hpp) -------------------------------------

  void boot(std::int64_t now_ns) noexcept;
  void reset_communication() noexcept;
  void reset_application() noexcept;
  void handle_nmt(const CanFrame& frame, std::int64_t now_ns) noexcept;
  void produce_heartbeat(std::int64_t now_ns) noexcept;
  void consume_heartbeat(std::int64_t now_ns) noexcept;

  // --- PDOs and SDO server (detail/drive_simulator_objects.hpp) -------------------------------

  void handle_sync(std::int64_t now_ns) noexcept;
  void send_changed_tpdos(std::int64_t now_ns) noexcept;
  CanFrame tpdo_frame(const PdoChannel& c) const noexcept;
  void handle_rpdo(const CanFrame& frame, std::int64_t now_ns) noexcept;

  void handle_sdo(const CanFrame& frame, std::int64_t now_ns) noexcept;
  const detail::ObjectEntry* lookup(std::uint16_t index, std::uint8_t sub,
                                    std::uint32_t& code) const noexcept;
  std::uint32_t read_object(std::uint16_t index, std::uint8_t sub) const noexcept;
  std::uint32_t write_object(std::uint16_t index, std::uint8_t sub, std::uint32_t raw, std::uint8_t size,
                             std::int64_t now_ns) noexcept;

  // --- CiA 402 and motion (detail/drive_simulator_cia402.hpp) ---------------------------------

  void apply_controlword(std::uint16_t word, std::int64_t now_ns) noexcept;
  void apply_profile_position_bits(std::uint16_t previous, std::uint16_t word, std::int64_t now_ns) noexcept;
  void accept_set_point(std::uint16_t word, std::int64_t now_ns) noexcept;
  void start_move(std::int64_t start_ns, std::int32_t target) noexcept;
  void stop_at_once(std::int64_t now_ns) noexcept;
  void update_motion(std::int64_t now_ns) noexcept;
  void enter_fault(std::int64_t now_ns, std::uint16_t code) noexcept;
  // Cyclic synchronous position (detail/drive_simulator_csp.hpp).
  bool in_csp() const noexcept {
    return mode_ == operation_mode::cyclic_synchronous_position && state_ == DriveState::operation_enabled;
  }
  MotionSample current_motion(std::int64_t now_ns) const noexcept;
  void csp_hold(std::int64_t now_ns, double position) noexcept;
  void csp_command(std::int64_t now_ns) noexcept;
  void apply_csp_halt(std::uint16_t word, std::int64_t now_ns) noexcept;
  bool following_error_active() const noexcept;
  void update_following_error(std::int64_t now_ns) noexcept;
  DriveConfig config_;

  // Object dictionary values.
  std::uint16_t heartbeat_ms_ = 0;
  struct Consumer {
    std::uint32_t entry = 0;  // node << 16 | ms
    bool seen = false, timed_out = false;
    std::int64_t last_ns = 0;
  };
  std::array<Consumer, 4> consumers_{};
  DrivePdoSet pdos_;
  std::int16_t quick_stop_option_ = 2;
  std::int16_t abort_connection_option_ = 1;  // 0x6007: a fault when the host's heartbeat is lost
  std::uint32_t position_window_ = 0;         // 0x6067
  std::uint32_t quick_stop_deceleration_ = 0;
  std::uint16_t error_code_ = 0;
  std::uint16_t controlword_ = 0;
  std::int8_t mode_ = 0, previous_mode_ = 0;
  std::int64_t mode_set_ns_ = std::numeric_limits<std::int64_t>::min() / 2;
  std::int32_t target_position_ = 0;
  std::uint32_t profile_velocity_ = 0, profile_acceleration_ = 0, profile_deceleration_ = 0;
  std::uint32_t max_profile_velocity_ = 0, following_error_window_ = 0;
  std::int32_t min_position_limit_ = 0, max_position_limit_ = 0;
  std::uint8_t error_register_ = 0;

  // NMT and time.
  bool booted_ = false;
  NmtState nmt_ = NmtState::boot_up;
  std::int64_t now_ns_ = std::numeric_limits<std::int64_t>::min();
  std::int64_t next_heartbeat_ns_ = 0;

  // CiA 402 and motion.
  DriveState state_ = DriveState::switch_on_disabled;
  TrapezoidProfile profile_;
  double position_ = 0, velocity_ = 0;
  bool moving_ = false, halted_ = false, quick_stopping_ = false;
  bool set_point_acknowledged_ = false, internal_limit_ = false;
  bool set_point_buffered_ = false;
  std::int32_t buffered_target_ = 0;
  std::int32_t active_target_ = 0;
  std::int64_t fault_reaction_end_ns_ = 0;
  std::int32_t following_lag_ = 0;
  bool following_error_reported_ = false;
  // CSP: the demand runs linearly from csp_from_ to csp_to_ between the two instants.
  std::uint8_t interpolation_value_ = 1;
  std::int8_t interpolation_index_ = -3;
  double csp_from_ = 0, csp_to_ = 0;
  std::int64_t csp_start_ns_ = 0, csp_end_ns_ = 0;
  double csp_lag_ = 0;  // counts of the previous set-point not reached when the next came

  // Fault injection.
  std::uint32_t drop_count_ = 0, push_back_count_ = 0;
  std::int64_t response_delay_ns_ = 0;
  bool heartbeat_stopped_ = false;
  bool abort_next_sdo_ = false;
  std::uint32_t injected_abort_code_ = 0;

  std::array<Outgoing, outbox_capacity> outbox_{};
  std::size_t outbox_size_ = 0;
  DriveCounters counters_;
};

}  // namespace serpentine::canopen

// The definitions of the drive's parts, one concept each.
#include "serpentine/canopen/detail/drive_simulator_cia402.hpp"
#include "serpentine/canopen/detail/drive_simulator_csp.hpp"
#include "serpentine/canopen/detail/drive_simulator_nmt.hpp"
#include "serpentine/canopen/detail/drive_simulator_objects.hpp"
