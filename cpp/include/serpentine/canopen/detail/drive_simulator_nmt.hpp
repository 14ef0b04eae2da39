#pragma once
// Part of the DriveSimulator (drive_simulator.hpp): NMT and heartbeat: boot-up, the NMT commands and resets
// (what a reset restores), the heartbeat producer 0x1017 and the consumer entries 0x1016 with the drive's
// reaction to a lost heartbeat. docs/design.md §10.2. Member definitions only; include
// serpentine/canopen/drive_simulator.hpp.

#include "serpentine/canopen/drive_simulator.hpp"

namespace serpentine::canopen {

inline void DriveSimulator::boot(std::int64_t now_ns) noexcept {
  booted_ = true;
  nmt_ = NmtState::pre_operational;
  ++counters_.boot_ups;
  emit(heartbeat_frame(config_.node_id, NmtState::boot_up), now_ns);
  next_heartbeat_ns_ = now_ns + heartbeat_ms_ * 1'000'000ll;
  for (Consumer& c : consumers_) c.seen = c.timed_out = false;
}

inline void DriveSimulator::reset_communication() noexcept {
  heartbeat_ms_ = config_.heartbeat_producer_ms;
  for (Consumer& c : consumers_) c = Consumer{};
  consumers_[0].entry = config_.consumer_heartbeat;
  consumers_[1].entry = config_.other_consumer;
  pdos_.reset(config_.node_id, config_.pdo_map);
}

inline void DriveSimulator::reset_application() noexcept {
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
  interpolation_value_ = config_.interpolation_period_value;
  interpolation_index_ = config_.interpolation_period_index;
  csp_from_ = csp_to_ = position_;
  csp_start_ns_ = csp_end_ns_ = 0;
  csp_lag_ = 0;
  min_position_limit_ = config_.min_position_limit;
  max_position_limit_ = config_.max_position_limit;
  error_register_ = 0;
  error_code_ = 0;
  quick_stop_option_ = 2;
  abort_connection_option_ = 1;
  position_window_ = config_.position_window;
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

inline void DriveSimulator::handle_nmt(const CanFrame& frame, std::int64_t now_ns) noexcept {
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

inline void DriveSimulator::produce_heartbeat(std::int64_t now_ns) noexcept {
  if (heartbeat_ms_ == 0 || now_ns < next_heartbeat_ns_) return;
  const std::int64_t period = heartbeat_ms_ * 1'000'000ll;
  // One heartbeat however long the gap was; the schedule keeps its phase.
  next_heartbeat_ns_ += period * ((now_ns - next_heartbeat_ns_) / period + 1);
  if (heartbeat_stopped_) return;
  ++counters_.heartbeats;
  emit(heartbeat_frame(config_.node_id, nmt_), now_ns);
}

inline void DriveSimulator::consume_heartbeat(std::int64_t now_ns) noexcept {
  bool lost = false;
  for (std::size_t k = 0; k < consumer_count(); ++k) {
    Consumer& c = consumers_[k];
    if (!consumer_configured(k) || !c.seen || c.timed_out) continue;
    if (now_ns - c.last_ns <= (c.entry & 0xFFFF) * 1'000'000ll) continue;
    c.timed_out = true;
    lost = true;
  }
  if (!lost) return;
  const bool enabled = state_ == DriveState::operation_enabled || state_ == DriveState::quick_stop_active;
  if (enabled && abort_connection_option_ == 1) {
    enter_fault(now_ns, emcy_code::heartbeat_error);
  } else {
    // 0x6007 = 2 / 3: the device control command, as if from the lost host (CiA 402); the
    // error is still told.
    if (enabled && abort_connection_option_ == 2) apply_controlword(controlword::disable_voltage, now_ns);
    if (enabled && abort_connection_option_ == 3) apply_controlword(controlword::quick_stop, now_ns);
    send_emcy(emcy_code::heartbeat_error, error_register_ | error_register_bits(emcy_code::heartbeat_error),
              now_ns);
  }
}

}  // namespace serpentine::canopen
