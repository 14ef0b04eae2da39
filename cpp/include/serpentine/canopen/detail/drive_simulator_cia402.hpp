#pragma once
// Part of the DriveSimulator (drive_simulator.hpp): the CiA 402 drive: the FSA driven by the controlword,
// profile position set-points (new set-point handshake, buffered or immediate, software limits), halt and
// quick stop, the motion profile and the following error. docs/design.md §10.2. Member definitions only;
// include serpentine/canopen/drive_simulator.hpp.

#include "serpentine/canopen/drive_simulator.hpp"

namespace serpentine::canopen {

inline void DriveSimulator::apply_controlword(std::uint16_t word, std::int64_t now_ns) noexcept {
  const std::uint16_t previous = controlword_;
  controlword_ = word;
  const DriveState before = state_;
  // Where the axis is before the state changes (in CSP that is the interpolation, which the
  // new state may no longer run): quick stop and stop start from it.
  const bool was_csp = in_csp();
  const MotionSample was = current_motion(now_ns);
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
    const MotionSample now = was;
    profile_.plan_stop(now_ns, now.position, now.velocity,
                       quick_stop_option_ == 1 ? profile_deceleration_ : quick_stop_deceleration_);
    quick_stopping_ = true;
    set_point_buffered_ = false;
  } else if (before != state_ &&
             (before == DriveState::operation_enabled || before == DriveState::quick_stop_active)) {
    if (was_csp) profile_.hold(was.position);
    stop_at_once(now_ns);
  }
  if (state_ == DriveState::operation_enabled) {
    if (before != DriveState::operation_enabled) {
      halted_ = false;
      set_point_buffered_ = false;
      csp_hold(now_ns, profile_.at(now_ns).position);  // CSP starts from rest where it is
    }
    apply_profile_position_bits(previous, word, now_ns);
  } else {
    set_point_acknowledged_ = false;
  }
  update_motion(now_ns);
}

inline void DriveSimulator::apply_profile_position_bits(std::uint16_t previous, std::uint16_t word,
                                                        std::int64_t now_ns) noexcept {
  if (mode_ == operation_mode::cyclic_synchronous_position) {
    apply_csp_halt(word, now_ns);
    return;
  }
  if (mode_ != operation_mode::profile_position) {
    set_point_acknowledged_ = false;
    return;
  }
  update_motion(now_ns);
  const bool halt = word & controlword::halt;
  if (halt && !halted_) {
    halted_ = true;
    const MotionSample now = profile_.at(now_ns);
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

inline void DriveSimulator::accept_set_point(std::uint16_t word, std::int64_t now_ns) noexcept {
  const std::int64_t base = set_point_buffered_ ? buffered_target_ : active_target_;
  const std::int64_t target =
      (word & controlword::relative) ? base + static_cast<std::int64_t>(target_position_) : target_position_;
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

inline void DriveSimulator::start_move(std::int64_t start_ns, std::int32_t target) noexcept {
  const MotionSample from = profile_.at(start_ns);
  const double v_max = std::min(profile_velocity_, max_profile_velocity_);
  profile_.plan_move(start_ns, from.position, from.velocity, target, v_max, profile_acceleration_,
                     profile_deceleration_);
  active_target_ = target;
}

inline void DriveSimulator::stop_at_once(std::int64_t now_ns) noexcept {
  const double here = current_motion(now_ns).position;
  profile_.hold(here);
  csp_hold(now_ns, here);
  quick_stopping_ = false;
  halted_ = false;
  set_point_buffered_ = false;
}

inline void DriveSimulator::update_motion(std::int64_t now_ns) noexcept {
  if (in_csp()) {
    const MotionSample sample = current_motion(now_ns);
    position_ = sample.position;
    velocity_ = sample.velocity;
    moving_ = !sample.done;
    return;
  }
  MotionSample sample = profile_.at(now_ns);
  if (sample.done) {
    if (quick_stopping_) {
      quick_stopping_ = false;
      if (state_ == DriveState::quick_stop_active) state_ = DriveState::switch_on_disabled;  // option code 2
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

inline void DriveSimulator::enter_fault(std::int64_t now_ns, std::uint16_t code) noexcept {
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

inline bool DriveSimulator::following_error_active() const noexcept {
  if (state_ != DriveState::operation_enabled || following_error_window_ == 0xFFFFFFFFu) return false;
  const double lag = std::abs(static_cast<double>(following_lag_)) + (in_csp() ? csp_lag_ : 0.0);
  return lag > static_cast<double>(following_error_window_);
}

inline void DriveSimulator::update_following_error(std::int64_t now_ns) noexcept {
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

}  // namespace serpentine::canopen
