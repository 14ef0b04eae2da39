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
// - Motion is closed-form in time, so results do not depend on how often `tick` is called.
//
// Nothing allocates after construction and nothing throws: the outbox is a fixed array.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "serpentine/canopen/cia402.hpp"
#include "serpentine/canopen/drive_pdos.hpp"
#include "serpentine/canopen/emcy.hpp"
#include "serpentine/canopen/frame.hpp"
#include "serpentine/canopen/nmt.hpp"
#include "serpentine/canopen/sdo.hpp"

namespace serpentine::canopen {

namespace detail {

struct MotionSample {
  double position = 0;
  double velocity = 0;
  bool done = true;
};

// Piecewise constant acceleration from a start state; at most four pieces (stop an opposing
// motion, then accelerate, cruise, decelerate). Evaluated in closed form at any time.
class TrapezoidProfile {
 public:
  void hold(double position) noexcept {
    begin(0, position, 0.0);
    end_position_ = position;
  }

  /// From (position, velocity) at `start_ns` to rest at `target`, within |v| <= v_max.
  void plan_move(std::int64_t start_ns, double position, double velocity, double target, double v_max,
                 double accel, double decel) noexcept {
    begin(start_ns, position, velocity);
    end_position_ = target;
    double distance = target - position;
    if (distance == 0 && velocity == 0) return;
    double direction = distance > 0 ? 1.0 : distance < 0 ? -1.0 : -sign(velocity);
    double toward = direction * velocity;  // speed toward the target; < 0 means moving away
    double remaining = std::abs(distance);
    if (toward < 0 || toward * toward / (2 * decel) > remaining) {
      // Moving away, or too fast to stop in time: stop first, then start over from rest.
      const double t = std::abs(velocity) / decel;
      push(t, -sign(velocity) * decel);
      position += velocity * t / 2;
      distance = target - position;
      if (distance == 0) return;
      direction = distance > 0 ? 1.0 : -1.0;
      toward = 0;
      remaining = std::abs(distance);
    }
    double peak, first_distance;
    if (toward > v_max) {  // v_max was lowered under a running move: slow down to it
      peak = v_max;
      push((toward - v_max) / decel, -direction * decel);
      first_distance = (toward * toward - v_max * v_max) / (2 * decel);
    } else {
      const double full = (v_max * v_max - toward * toward) / (2 * accel) + v_max * v_max / (2 * decel);
      peak =
          full <= remaining
              ? v_max
              : std::sqrt((remaining + toward * toward / (2 * accel)) / (1 / (2 * accel) + 1 / (2 * decel)));
      push((peak - toward) / accel, direction * accel);
      first_distance = (peak * peak - toward * toward) / (2 * accel);
    }
    const double cruise = std::max(0.0, remaining - first_distance - peak * peak / (2 * decel));
    if (peak > 0) push(cruise / peak, 0.0);
    push(peak / decel, -direction * decel);
  }

  /// From (position, velocity) at `start_ns` to rest as fast as `decel` allows.
  void plan_stop(std::int64_t start_ns, double position, double velocity, double decel) noexcept {
    begin(start_ns, position, velocity);
    const double t = std::abs(velocity) / decel;
    push(t, -sign(velocity) * decel);
    end_position_ = position + velocity * t / 2;
  }

  MotionSample at(std::int64_t now_ns) const noexcept {
    if (count_ == 0 || now_ns - start_ns_ >= duration_ns_) return {end_position_, 0.0, true};
    double t = static_cast<double>(std::max<std::int64_t>(0, now_ns - start_ns_)) * 1e-9;
    double p = p0_, v = v0_;
    for (std::size_t i = 0; i < count_; ++i) {
      const Segment& s = segments_[i];
      if (t <= s.duration || i + 1 == count_) {
        t = std::min(t, s.duration);
        return {p + v * t + 0.5 * s.acceleration * t * t, v + s.acceleration * t, false};
      }
      p += v * s.duration + 0.5 * s.acceleration * s.duration * s.duration;
      v += s.acceleration * s.duration;
      t -= s.duration;
    }
    return {end_position_, 0.0, true};
  }

  std::int64_t start_ns() const noexcept { return start_ns_; }
  std::int64_t end_ns() const noexcept { return start_ns_ + duration_ns_; }
  double end_position() const noexcept { return end_position_; }

 private:
  struct Segment {
    double duration;  // s
    double acceleration;
  };
  static double sign(double x) noexcept { return x > 0 ? 1.0 : x < 0 ? -1.0 : 0.0; }
  void begin(std::int64_t start_ns, double position, double velocity) noexcept {
    start_ns_ = start_ns;
    p0_ = position;
    v0_ = velocity;
    count_ = 0;
    duration_s_ = 0;
    duration_ns_ = 0;
  }
  void push(double duration, double acceleration) noexcept {
    if (!(duration > 0) || count_ == segments_.size()) return;
    segments_[count_++] = {duration, acceleration};
    duration_s_ += duration;
    duration_ns_ = static_cast<std::int64_t>(std::ceil(duration_s_ * 1e9));
  }

  std::int64_t start_ns_ = 0;
  double p0_ = 0, v0_ = 0;
  std::array<Segment, 4> segments_{};
  std::size_t count_ = 0;
  double duration_s_ = 0;
  std::int64_t duration_ns_ = 0;
  double end_position_ = 0;
};

enum class Access : std::uint8_t { read_only, read_write };

struct ObjectEntry {
  std::uint16_t index;
  std::uint8_t sub;
  std::uint8_t size;  // bytes
  Access access;
};

// The object dictionary subset the simulator serves.
inline constexpr ObjectEntry drive_objects[] = {
    {0x1000, 0, 4, Access::read_only},   // device type
    {0x1001, 0, 1, Access::read_only},   // error register
    {0x1016, 0, 1, Access::read_only},   // consumer heartbeat time: number of entries
    {0x1016, 1, 4, Access::read_write},  // consumer heartbeat time 1..4: node << 16 | ms
    {0x1016, 2, 4, Access::read_write}, {0x1016, 3, 4, Access::read_write},
    {0x1016, 4, 4, Access::read_write}, {0x1017, 0, 2, Access::read_write},  // producer heartbeat time, ms
    {0x603F, 0, 2, Access::read_only},                                       // error code (the last fault's)
    {0x6040, 0, 2, Access::read_write},                                      // controlword
    {0x6041, 0, 2, Access::read_only},                                       // statusword
    {0x605A, 0, 2, Access::read_write},                                      // quick stop option code
    {0x6060, 0, 1, Access::read_write},                                      // modes of operation
    {0x6061, 0, 1, Access::read_only},                                       // modes of operation display
    {0x6064, 0, 4, Access::read_only},                                       // position actual value
    {0x6065, 0, 4, Access::read_write},                                      // following error window
    {0x607A, 0, 4, Access::read_write},                                      // target position
    {0x607D, 0, 1, Access::read_only},   // software position limit: number of entries
    {0x607D, 1, 4, Access::read_write},  // min position limit
    {0x607D, 2, 4, Access::read_write},  // max position limit
    {0x607F, 0, 4, Access::read_write},  // max profile velocity
    {0x6081, 0, 4, Access::read_write},  // profile velocity
    {0x6083, 0, 4, Access::read_write},  // profile acceleration
    {0x6084, 0, 4, Access::read_write},  // profile deceleration
    {0x6085, 0, 4, Access::read_write},  // quick stop deceleration
    {0x6502, 0, 4, Access::read_only},   // supported drive modes
};

// The entry, or null with the abort code that says why there is none.
inline const ObjectEntry* find_drive_object(std::uint16_t index, std::uint8_t sub,
                                            std::uint32_t& abort) noexcept {
  if (DrivePdoSet::owns(index)) {  // one shared entry per shape: the PDO set knows the rest
    bool writable = false;
    const std::uint8_t size = DrivePdoSet::size_of(index, sub, writable, abort);
    static constexpr ObjectEntry shapes[] = {{0x1400, 0, 1, Access::read_only},
                                             {0x1400, 1, 4, Access::read_write},
                                             {0x1400, 2, 1, Access::read_write},
                                             {0x1600, 0, 1, Access::read_write}};
    if (size == 0) return nullptr;
    if (!writable) return &shapes[0];
    return size == 4 ? &shapes[1] : (index & 0x0200) ? &shapes[3] : &shapes[2];
  }
  bool index_exists = false;
  for (const ObjectEntry& entry : drive_objects) {
    if (entry.index != index) continue;
    index_exists = true;
    if (entry.sub == sub) return &entry;
  }
  abort = index_exists ? sdo_abort::no_sub_index : sdo_abort::no_object;
  return nullptr;
}

}  // namespace detail

/// Everything a drive starts with (and returns to on an NMT reset node or a reboot).
struct DriveConfig {
  std::uint8_t node_id = 1;
  std::uint32_t device_type = 0x00020192;  ///< CiA 402 (0x0192), servo drive (0x02)
  std::uint16_t heartbeat_producer_ms = 0;
  std::uint32_t consumer_heartbeat = 0;  ///< 0x1016:1, node << 16 | ms; 0 = not monitored
  std::int8_t mode_of_operation = operation_mode::none;
  std::int32_t initial_position = 0;               ///< counts; kept over reboots (an absolute encoder)
  std::uint32_t profile_velocity = 100'000;        ///< counts/s
  std::uint32_t profile_acceleration = 1'000'000;  ///< counts/s^2
  std::uint32_t profile_deceleration = 1'000'000;  ///< counts/s^2
  std::uint32_t max_profile_velocity = 10'000'000;
  std::uint32_t quick_stop_deceleration = 10'000'000;
  std::uint32_t following_error_window = 10'000;  ///< counts; 0xFFFFFFFF switches monitoring off
  std::uint32_t position_window = 0;              ///< |actual - target| for target reached
  std::int32_t min_position_limit = std::numeric_limits<std::int32_t>::min();
  std::int32_t max_position_limit = std::numeric_limits<std::int32_t>::max();
  std::int64_t fault_reaction_ns = 1'000'000;  ///< time spent in fault reaction active
  std::uint8_t consumer_entries = 2;           ///< 0x1016:0 (1..4)
  std::uint32_t other_consumer = 0;            ///< 0x1016:2 as shipped (another node watched)
  PdoMap pdo_map = PdoMap::factory;            ///< the PDOs it starts with
  std::uint32_t supported_modes = 0x1;         ///< 0x6502: profile position only
  std::int64_t mode_switch_ns = 0;             ///< 0x6061 follows 0x6060 this much later
  /// Objects this drive lacks (abort 0x06020000), e.g. 0x607F and 0x605A; 0 = unused slot.
  std::array<std::uint16_t, 8> absent_objects{};
};

/// What became of a frame offered to `receive`.
enum class ReceiveStatus : std::uint8_t {
  accepted,       ///< for this drive, and taken
  ignored,        ///< not for this drive (another node's SDO, a TPDO, ...), or the drive is off
  dropped,        ///< for this drive but lost: injected with drop_next_frames()
  tx_queue_full,  ///< refused before it left the host: injected with push_back_next_frames(); retry
};

inline const char* receive_status_name(ReceiveStatus status) noexcept {
  switch (status) {
    case ReceiveStatus::accepted:
      return "accepted";
    case ReceiveStatus::ignored:
      return "ignored";
    case ReceiveStatus::dropped:
      return "dropped";
    case ReceiveStatus::tx_queue_full:
      return "TX queue full";
  }
  return "?";
}

struct DriveCounters {
  std::uint32_t frames_accepted = 0;
  std::uint32_t frames_dropped = 0;
  std::uint32_t frames_pushed_back = 0;
  std::uint32_t malformed_frames = 0;  ///< NMT or SDO frames of the wrong length
  std::uint32_t sdo_requests = 0;
  std::uint32_t sdo_aborts = 0;  ///< aborts this drive sent
  std::uint32_t syncs = 0;
  std::uint32_t rpdos = 0;
  std::uint32_t emcys = 0;
  std::uint32_t heartbeats = 0;
  std::uint32_t boot_ups = 0;
  std::uint32_t outbox_overflows = 0;  ///< frames lost because nobody collected
};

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
        std::abs(static_cast<std::int64_t>(position_actual()) - active_target_) <= config_.position_window;
    if (halted_ ? still : still && at_target) word |= statusword::target_reached;
    if (internal_limit_) word |= statusword::internal_limit_active;
    if (set_point_acknowledged_) word |= statusword::set_point_acknowledge;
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

  // --- NMT and heartbeat -------------------------------------------------------------------------

  void boot(std::int64_t now_ns) noexcept {
    booted_ = true;
    nmt_ = NmtState::pre_operational;
    ++counters_.boot_ups;
    emit(heartbeat_frame(config_.node_id, NmtState::boot_up), now_ns);
    next_heartbeat_ns_ = now_ns + heartbeat_ms_ * 1'000'000ll;
    for (Consumer& c : consumers_) c.seen = c.timed_out = false;
  }

  void reset_communication() noexcept {
    heartbeat_ms_ = config_.heartbeat_producer_ms;
    for (Consumer& c : consumers_) c = Consumer{};
    consumers_[0].entry = config_.consumer_heartbeat;
    consumers_[1].entry = config_.other_consumer;
    pdos_.reset(config_.node_id, config_.pdo_map);
  }

  void reset_application() noexcept {
    reset_communication();
    following_lag_ = 0;
    controlword_ = 0;
    mode_ = previous_mode_ = config_.mode_of_operation;
    target_position_ = position_actual();
    active_target_ = target_position_;
    profile_velocity_ = config_.profile_velocity;
    profile_acceleration_ = config_.profile_acceleration;
    profile_deceleration_ = config_.profile_deceleration;
    max_profile_velocity_ = config_.max_profile_velocity;
    following_error_window_ = config_.following_error_window;
    min_position_limit_ = config_.min_position_limit;
    max_position_limit_ = config_.max_position_limit;
    error_register_ = 0;
    error_code_ = 0;
    quick_stop_option_ = 2;
    quick_stop_deceleration_ = config_.quick_stop_deceleration;
    // CiA 402 transitions 0 and 1 are immediate: the simulator has nothing to initialise.
    state_ = DriveState::switch_on_disabled;
    profile_.hold(std::round(position_));
    position_ = profile_.end_position();
    velocity_ = 0;
    moving_ = false;
    halted_ = false;
    quick_stopping_ = false;
    set_point_acknowledged_ = false;
    internal_limit_ = false;
    set_point_buffered_ = false;
    following_error_reported_ = false;
    heartbeat_stopped_ = false;
    abort_next_sdo_ = false;
  }

  void handle_nmt(const CanFrame& frame, std::int64_t now_ns) noexcept {
    NmtMessage message;
    if (!decode_nmt(frame, message)) {
      ++counters_.malformed_frames;
      return;
    }
    switch (message.command) {
      case NmtCommand::start:
        nmt_ = NmtState::operational;
        break;
      case NmtCommand::stop:
        nmt_ = NmtState::stopped;
        break;
      case NmtCommand::enter_pre_operational:
        nmt_ = NmtState::pre_operational;
        break;
      case NmtCommand::reset_node:
        reset_application();
        boot(now_ns);
        break;
      case NmtCommand::reset_communication:
        reset_communication();
        boot(now_ns);
        break;
    }
  }

  void produce_heartbeat(std::int64_t now_ns) noexcept {
    if (heartbeat_ms_ == 0 || now_ns < next_heartbeat_ns_) return;
    const std::int64_t period = heartbeat_ms_ * 1'000'000ll;
    // One heartbeat however long the gap was; the schedule keeps its phase.
    next_heartbeat_ns_ += period * ((now_ns - next_heartbeat_ns_) / period + 1);
    if (heartbeat_stopped_) return;
    ++counters_.heartbeats;
    emit(heartbeat_frame(config_.node_id, nmt_), now_ns);
  }

  void consume_heartbeat(std::int64_t now_ns) noexcept {
    bool lost = false;
    for (std::size_t k = 0; k < consumer_count(); ++k) {
      Consumer& c = consumers_[k];
      if (!consumer_configured(k) || !c.seen || c.timed_out) continue;
      if (now_ns - c.last_ns <= (c.entry & 0xFFFF) * 1'000'000ll) continue;
      c.timed_out = true;
      lost = true;
    }
    if (!lost) return;
    if (state_ == DriveState::operation_enabled || state_ == DriveState::quick_stop_active) {
      enter_fault(now_ns, emcy_code::heartbeat_error);
    } else {
      send_emcy(emcy_code::heartbeat_error, error_register_ | error_register_bits(emcy_code::heartbeat_error),
                now_ns);
    }
  }

  // --- PDOs --------------------------------------------------------------------------------------

  void handle_sync(std::int64_t now_ns) noexcept {
    ++counters_.syncs;
    if (nmt_ != NmtState::operational) return;
    for (PdoChannel& c : pdos_.tpdos()) {
      if (!c.valid() || c.transmission < 1 || c.transmission > 240) continue;
      if (++c.syncs < c.transmission) continue;
      c.syncs = 0;
      respond(tpdo_frame(c), now_ns);
    }
  }

  // TPDOs of type 254 / 255: sent when their data change (no event timer, no inhibit time).
  void send_changed_tpdos(std::int64_t now_ns) noexcept {
    if (nmt_ != NmtState::operational) return;
    for (PdoChannel& c : pdos_.tpdos()) {
      if (!c.valid() || c.transmission < 254) continue;
      const CanFrame frame = tpdo_frame(c);
      if (c.sent && frame == c.last) continue;
      c.sent = true;
      c.last = frame;
      respond(frame, now_ns);
    }
  }

  CanFrame tpdo_frame(const PdoChannel& c) const noexcept {
    CanFrame frame{c.can_id(), 0, {}};
    std::size_t at = 0;
    for (std::size_t k = 0; k < c.count; ++k) {
      const std::uint32_t e = c.entries[k];
      const std::size_t bytes = (e & 0xFF) / 8;
      put_le(&frame.data[at],
             read_object(static_cast<std::uint16_t>(e >> 16), static_cast<std::uint8_t>(e >> 8)), bytes);
      at += bytes;
    }
    frame.dlc = static_cast<std::uint8_t>(at);
    return frame;
  }

  void handle_rpdo(const CanFrame& frame, std::int64_t now_ns) noexcept {
    ++counters_.rpdos;
    const PdoChannel* c = pdos_.rpdo_for(frame.id);
    if (!c) return;
    if (frame.dlc < c->bytes()) {
      // Shorter than its mapping: not processed (CiA 301), a momentary event, not latched.
      if (nmt_ != NmtState::stopped) {
        ++counters_.emcys;
        respond(emcy_frame(config_.node_id, emcy_code::pdo_length_error,
                           error_register_ | error_register_bits(emcy_code::pdo_length_error)),
                now_ns);
      }
      return;
    }
    // Everything but the controlword first, so that a new set-point sees its target (cia402.hpp).
    std::size_t at = 0;
    bool have_controlword = false;
    std::uint16_t word = 0;
    for (std::size_t k = 0; k < c->count; ++k) {
      const std::uint32_t e = c->entries[k];
      const std::size_t bytes = (e & 0xFF) / 8;
      const std::uint32_t value = get_le(&frame.data[at], bytes);
      at += bytes;
      const auto index = static_cast<std::uint16_t>(e >> 16);
      if (index == object::controlword) {
        have_controlword = true;
        word = static_cast<std::uint16_t>(value);
      } else if (index == object::target_position) {
        target_position_ = static_cast<std::int32_t>(value);
      } else {
        write_object(index, 0, value, 0, now_ns);  // refused values are dropped, as by a drive
      }
    }
    if (have_controlword) apply_controlword(word, now_ns);
  }

  // --- SDO server ----------------------------------------------------------------------------

  void handle_sdo(const CanFrame& frame, std::int64_t now_ns) noexcept {
    if (frame.dlc != 8) {
      ++counters_.malformed_frames;
      return;
    }
    ++counters_.sdo_requests;
    const SdoRequest request = decode_sdo_request(frame);
    const auto abort = [&](std::uint32_t code) {
      ++counters_.sdo_aborts;
      respond(sdo_abort_frame(cob::sdo_tx(config_.node_id), request.index, request.sub, code), now_ns);
    };
    switch (request.kind) {
      case SdoRequest::Kind::abort:
        return;  // expedited transfers hold no state to drop
      case SdoRequest::Kind::unsupported:
        abort(sdo_abort::command_specifier);
        return;
      case SdoRequest::Kind::download:
      case SdoRequest::Kind::upload:
        break;
    }
    if (abort_next_sdo_) {
      abort_next_sdo_ = false;
      abort(injected_abort_code_);
      return;
    }
    if (request.kind == SdoRequest::Kind::download) {
      const std::uint32_t code =
          write_object(request.index, request.sub, request.value, request.size, now_ns);
      if (code != 0)
        abort(code);
      else
        respond(sdo_download_response(config_.node_id, request.index, request.sub), now_ns);
    } else {
      std::uint32_t code = 0;
      const detail::ObjectEntry* entry = lookup(request.index, request.sub, code);
      if (!entry)
        abort(code);
      else
        respond(sdo_upload_response(config_.node_id, request.index, request.sub,
                                    read_object(request.index, request.sub), entry->size),
                now_ns);
    }
  }

  // The table entry, or null with the abort code; 0x1016 has `consumer_entries` sub-indices.
  const detail::ObjectEntry* lookup(std::uint16_t index, std::uint8_t sub,
                                    std::uint32_t& code) const noexcept {
    for (const std::uint16_t absent : config_.absent_objects)
      if (absent != 0 && absent == index) {
        code = sdo_abort::no_object;
        return nullptr;
      }
    if (index == object::consumer_heartbeat_time && sub > consumer_count()) {
      code = sdo_abort::no_sub_index;
      return nullptr;
    }
    return detail::find_drive_object(index, sub, code);
  }

  std::uint32_t read_object(std::uint16_t index, std::uint8_t sub) const noexcept {
    if (DrivePdoSet::owns(index)) return pdos_.read(index, sub);
    switch (index) {
      case 0x1000:
        return config_.device_type;
      case 0x1001:
        return error_register_;
      case 0x1016:
        return sub == 0 ? static_cast<std::uint32_t>(consumer_count()) : consumers_[sub - 1].entry;
      case 0x1017:
        return heartbeat_ms_;
      case 0x603F:
        return error_code_;
      case 0x6040:
        return controlword_;
      case 0x605A:
        return static_cast<std::uint16_t>(quick_stop_option_);
      case 0x6085:
        return quick_stop_deceleration_;
      case 0x6502:
        return config_.supported_modes;
      case 0x6041:
        return statusword();
      case 0x6060:
        return static_cast<std::uint8_t>(mode_);
      case 0x6061:
        return static_cast<std::uint8_t>(mode_of_operation_display());
      case 0x6064:
        return static_cast<std::uint32_t>(position_actual());
      case 0x6065:
        return following_error_window_;
      case 0x607A:
        return static_cast<std::uint32_t>(target_position_);
      case 0x607D:
        return sub == 0   ? 2u
               : sub == 1 ? static_cast<std::uint32_t>(min_position_limit_)
                          : static_cast<std::uint32_t>(max_position_limit_);
      case 0x607F:
        return max_profile_velocity_;
      case 0x6081:
        return profile_velocity_;
      case 0x6083:
        return profile_acceleration_;
      case 0x6084:
        return profile_deceleration_;
      default:
        return 0;
    }
  }

  // 0 on success, else the abort code. `size` 0 means the client did not indicate it.
  std::uint32_t write_object(std::uint16_t index, std::uint8_t sub, std::uint32_t raw, std::uint8_t size,
                             std::int64_t now_ns) noexcept {
    std::uint32_t code = 0;
    const detail::ObjectEntry* entry = lookup(index, sub, code);
    if (!entry) return code;
    if (entry->access == detail::Access::read_only) return sdo_abort::read_only;
    if (size != 0 && size != entry->size) return sdo_abort::length_mismatch;
    if (entry->size < 4) raw &= (1u << (8 * entry->size)) - 1;
    const std::int32_t value = sign_extend(raw, entry->size);
    if (DrivePdoSet::owns(index)) return pdos_.write(index, sub, raw);
    switch (index) {
      case 0x1016: {
        if (raw >> 24) return sdo_abort::value_range;  // bits 31..24 are reserved
        // CiA 301: two entries must not watch the same node.
        const std::uint32_t node = (raw >> 16) & 0xFF;
        for (std::size_t k = 0; k < consumer_count(); ++k)
          if (k != sub - 1u && node != 0 && (raw & 0xFFFF) != 0 && consumer_configured(k) &&
              consumer_node(k) == node)
            return sdo_abort::parameter_incompatibility;
        Consumer& c = consumers_[sub - 1];
        c.entry = raw;
        c.seen = false;  // monitoring restarts with the next heartbeat
        c.timed_out = false;
        return 0;
      }
      case 0x605A:
        // Only these two are simulated: ramp down (0x6084 or 0x6085), then switch on disabled.
        if (value != 1 && value != 2) return sdo_abort::value_range;
        quick_stop_option_ = static_cast<std::int16_t>(value);
        return 0;
      case 0x6085:
        if (raw == 0) return sdo_abort::value_too_low;
        quick_stop_deceleration_ = raw;
        return 0;
      case 0x1017:
        heartbeat_ms_ = static_cast<std::uint16_t>(raw);
        next_heartbeat_ns_ = now_ns + heartbeat_ms_ * 1'000'000ll;
        return 0;
      case 0x6040:
        apply_controlword(static_cast<std::uint16_t>(raw), now_ns);
        return 0;
      case 0x6060:
        if (value != operation_mode::none && value != operation_mode::profile_position)
          return sdo_abort::value_range;
        if (value != mode_) {
          previous_mode_ = mode_of_operation_display();
          mode_set_ns_ = now_ns;
        }
        mode_ = static_cast<std::int8_t>(value);
        return 0;
      case 0x6065:
        following_error_window_ = raw;
        return 0;
      case 0x607A:
        if (value < min_position_limit_) return sdo_abort::value_too_low;
        if (value > max_position_limit_) return sdo_abort::value_too_high;
        target_position_ = value;
        return 0;
      case 0x607D:
        // Min > max is not refused: the two are written one at a time and may cross on the way.
        (sub == 1 ? min_position_limit_ : max_position_limit_) = value;
        return 0;
      case 0x607F:
      case 0x6081:
      case 0x6083:
      case 0x6084:
        // Zero would stall every move forever; a drive refuses it rather than hang the host.
        if (raw == 0) return sdo_abort::value_too_low;
        (index == 0x607F   ? max_profile_velocity_
         : index == 0x6081 ? profile_velocity_
         : index == 0x6083 ? profile_acceleration_
                           : profile_deceleration_) = raw;
        return 0;
      default:
        return sdo_abort::unsupported_access;
    }
  }

  // --- CiA 402 ---------------------------------------------------------------------------------

  void apply_controlword(std::uint16_t word, std::int64_t now_ns) noexcept {
    const std::uint16_t previous = controlword_;
    controlword_ = word;
    const DriveState before = state_;
    if (state_ == DriveState::fault) {
      if (!fault_reset_edge(previous, word)) return;  // a fault only listens to the reset edge
      state_ = DriveState::switch_on_disabled;        // transition 15
      error_register_ = 0;
      error_code_ = 0;
      send_emcy(emcy_code::error_reset, 0, now_ns);
    }
    if (state_ == DriveState::fault_reaction_active || state_ == DriveState::not_ready_to_switch_on) return;
    const DriveCommand command = decode_controlword(word);
    // Twice, so that 0x0F in ready to switch on goes through 3 and then 4.
    state_ = next_state(next_state(state_, command), command);
    if (before == DriveState::operation_enabled && state_ == DriveState::quick_stop_active) {
      const detail::MotionSample now = profile_.at(now_ns);
      profile_.plan_stop(now_ns, now.position, now.velocity,
                         quick_stop_option_ == 1 ? profile_deceleration_ : quick_stop_deceleration_);
      quick_stopping_ = true;
      set_point_buffered_ = false;
    } else if (before != state_ &&
               (before == DriveState::operation_enabled || before == DriveState::quick_stop_active)) {
      stop_at_once(now_ns);
    }
    if (state_ == DriveState::operation_enabled) {
      if (before != DriveState::operation_enabled) {
        halted_ = false;
        set_point_buffered_ = false;
      }
      apply_profile_position_bits(previous, word, now_ns);
    } else {
      set_point_acknowledged_ = false;
    }
    update_motion(now_ns);
  }

  void apply_profile_position_bits(std::uint16_t previous, std::uint16_t word, std::int64_t now_ns) noexcept {
    if (mode_ != operation_mode::profile_position) {
      set_point_acknowledged_ = false;
      return;
    }
    update_motion(now_ns);
    const bool halt = word & controlword::halt;
    if (halt && !halted_) {
      halted_ = true;
      const detail::MotionSample now = profile_.at(now_ns);
      profile_.plan_stop(now_ns, now.position, now.velocity, profile_deceleration_);
    } else if (!halt && halted_) {
      halted_ = false;
      start_move(now_ns, active_target_);
    }
    const bool was_set = previous & controlword::new_set_point;
    const bool is_set = word & controlword::new_set_point;
    if (was_set && !is_set) set_point_acknowledged_ = false;
    if (!was_set && is_set) accept_set_point(word, now_ns);
  }

  void accept_set_point(std::uint16_t word, std::int64_t now_ns) noexcept {
    const std::int64_t base = set_point_buffered_ ? buffered_target_ : active_target_;
    const std::int64_t target = (word & controlword::relative)
                                    ? base + static_cast<std::int64_t>(target_position_)
                                    : target_position_;
    if (target < min_position_limit_ || target > max_position_limit_) {
      internal_limit_ = true;  // refused: the host sees no acknowledge, and bit 11
      return;
    }
    internal_limit_ = false;
    const bool immediately = word & controlword::change_set_immediately;
    if (moving_ && !immediately && !halted_) {
      if (set_point_buffered_) return;  // buffer full: not acknowledged
      set_point_buffered_ = true;
      buffered_target_ = static_cast<std::int32_t>(target);
      set_point_acknowledged_ = true;
      return;
    }
    set_point_buffered_ = false;
    set_point_acknowledged_ = true;
    if (halted_) {
      active_target_ = static_cast<std::int32_t>(target);  // runs when the halt is released
      return;
    }
    start_move(now_ns, static_cast<std::int32_t>(target));
  }

  void start_move(std::int64_t start_ns, std::int32_t target) noexcept {
    const detail::MotionSample from = profile_.at(start_ns);
    const double v_max = std::min(profile_velocity_, max_profile_velocity_);
    profile_.plan_move(start_ns, from.position, from.velocity, target, v_max, profile_acceleration_,
                       profile_deceleration_);
    active_target_ = target;
  }

  void stop_at_once(std::int64_t now_ns) noexcept {
    profile_.hold(profile_.at(now_ns).position);
    quick_stopping_ = false;
    halted_ = false;
    set_point_buffered_ = false;
  }

  void update_motion(std::int64_t now_ns) noexcept {
    detail::MotionSample sample = profile_.at(now_ns);
    if (sample.done) {
      if (quick_stopping_) {
        quick_stopping_ = false;
        if (state_ == DriveState::quick_stop_active)
          state_ = DriveState::switch_on_disabled;  // option code 2
      } else if (set_point_buffered_ && state_ == DriveState::operation_enabled && !halted_) {
        // The buffered set-point starts when the running move ended, not when we noticed.
        set_point_buffered_ = false;
        start_move(profile_.end_ns(), buffered_target_);
        sample = profile_.at(now_ns);
      }
    }
    position_ = sample.position;
    velocity_ = sample.velocity;
    moving_ = !sample.done;
  }

  void enter_fault(std::int64_t now_ns, std::uint16_t code) noexcept {
    error_register_ |= error_register_bits(code);
    error_code_ = code;
    send_emcy(code, error_register_, now_ns);
    if (state_ == DriveState::fault || state_ == DriveState::fault_reaction_active) return;
    stop_at_once(now_ns);
    update_motion(now_ns);
    set_point_acknowledged_ = false;
    state_ = DriveState::fault_reaction_active;  // transition 13; 14 follows in tick
    fault_reaction_end_ns_ = now_ns + config_.fault_reaction_ns;
  }

  bool following_error_active() const noexcept {
    return state_ == DriveState::operation_enabled && following_error_window_ != 0xFFFFFFFFu &&
           std::abs(static_cast<std::int64_t>(following_lag_)) > following_error_window_;
  }

  void update_following_error(std::int64_t now_ns) noexcept {
    const bool active = following_error_active();
    if (active && !following_error_reported_) {
      following_error_reported_ = true;
      error_register_ |= error_register_bits(emcy_code::following_error);
      send_emcy(emcy_code::following_error, error_register_, now_ns);
    } else if (!active && following_error_reported_) {
      following_error_reported_ = false;
      if (state_ != DriveState::fault && state_ != DriveState::fault_reaction_active) {
        error_register_ = 0;
        send_emcy(emcy_code::error_reset, 0, now_ns);
      }
    }
  }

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
  detail::TrapezoidProfile profile_;
  double position_ = 0, velocity_ = 0;
  bool moving_ = false, halted_ = false, quick_stopping_ = false;
  bool set_point_acknowledged_ = false, internal_limit_ = false;
  bool set_point_buffered_ = false;
  std::int32_t buffered_target_ = 0;
  std::int32_t active_target_ = 0;
  std::int64_t fault_reaction_end_ns_ = 0;
  std::int32_t following_lag_ = 0;
  bool following_error_reported_ = false;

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
