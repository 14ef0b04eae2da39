#pragma once
// Part of the Controller (controller.hpp): fault reactions: the first fault wins, the queue is flushed and
// every axis gets the reaction by RPDO (by SDO for a drive that is not operational); standstill is then
// confirmed from what the drives report, within the stop timeout. docs/design.md §9 (faults). Member
// definitions only; include serpentine/canopen/controller.hpp.

#include "serpentine/canopen/controller.hpp"

namespace serpentine::canopen {

inline void Controller::fail(Fault f, std::int64_t now_ns, bool quick_stop) noexcept {
  if (fault_ || phase_ == ControllerPhase::completed || phase_ == ControllerPhase::stopped) {
    ++stats_.suppressed_faults;
    // A fault while a halt brakes through the stream: no more set-points, quick stop now.
    if (braking_ && (quick_stop || reaction_of(f.kind) == Reaction::quick_stop))
      escalate_to_quick_stop(now_ns);
    return;
  }
  f.time_ns = now_ns;
  f.step = step_;
  f.phase = phase_;
  // Before NMT start no drive takes a PDO, and this session has commanded nothing.
  f.reaction = phase_ < ControllerPhase::starting ? Reaction::none
               : quick_stop                       ? Reaction::quick_stop
                                                  : reaction_of(f.kind);
  // Continuous: a halt brakes along the path through the stream (within the axes' limits), the
  // drives kept in CSP and watched as while streaming; standstill is confirmed after it.
  const bool brake = f.reaction == Reaction::halt && phase_ == ControllerPhase::streaming && active_;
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
    x.quiet = 0;
    x.enabled = x.enabled && brake;
  }
  if (observer_) observer_->fault_raised(fault_);
  stop_deadline_ns_ = now_ns + config_.stop_timeout_ns;
  if (f.reaction == Reaction::none) {
    set_phase(ControllerPhase::stopped, now_ns);
    return;
  }
  if (brake) {
    begin_braking();
    set_phase(ControllerPhase::stopping, now_ns);
    return;
  }
  const std::uint16_t word = reaction_controlword();
  for (int a = 0; a < axes_count_; ++a) command(a, word, axes_[a].target);
  set_phase(ControllerPhase::stopping, now_ns);
}

// A fault while a halt brakes through the stream: the reaction becomes the quick stop, every
// set-point not yet sent is dropped.
inline void Controller::escalate_to_quick_stop(std::int64_t now_ns) noexcept {
  braking_ = false;
  fault_.reaction = Reaction::quick_stop;
  tx_head_ = 0;
  tx_count_ = 0;
  syncs_in_queue_ = 0;
  tx_blocked_since_ns_ = -1;
  for (AxisState& x : axes_) {
    x.enabled = false;
    x.still = false;
    x.quiet = 0;
  }
  for (int a = 0; a < axes_count_; ++a) command(a, controlword::quick_stop, axes_[a].target);
  stop_deadline_ns_ = now_ns + config_.stop_timeout_ns;
}

inline std::uint16_t Controller::reaction_controlword() const noexcept {
  return fault_.reaction == Reaction::halt
             ? static_cast<std::uint16_t>(controlword::enable_operation | controlword::halt)
             : controlword::quick_stop;
}

// A boot-up during the fault reaction: the drive's power stage is off, nothing of this session
// runs on it.
inline void Controller::rebooted_while_stopping(int a) noexcept {
  AxisState& x = axes_[a];
  x.still = true;
  x.job_count = x.job_next = 0;
  x.job_issued = false;
  x.sdo.reset();
}

// The reaction by SDO for a drive that is not operational (it ignores RPDO1, SDO still works
// in pre-operational): 0x6040 = the reaction, then 0x6041 / 0x6064 read until it stands.
inline void Controller::begin_sdo_reaction(int a) noexcept {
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

inline void Controller::add_poll(int a) noexcept {
  AxisState& x = axes_[a];
  x.polled_status = x.polled_position = false;
  add_job(a, object::statusword, 0, 0, 2, JobCheck::poll_statusword, true);
  add_job(a, object::position_actual, 0, 0, 4, JobCheck::poll_position, true);
}

// Standstill as observed after the reaction: what the state says, from a statusword, and
// `quiet`, how many intervals in a row (two TPDOs, two SDO reads) the axis moved at most
// `standstill_velocity`. The state alone is not enough: a drive out of operation enabled has
// its power stage off and its axis may still coast.
inline bool Controller::stands_still(std::uint16_t word, int quiet, bool halt) noexcept {
  const DriveState state = decode_statusword(word);
  const bool enabled = state == DriveState::operation_enabled || state == DriveState::quick_stop_active;
  if (!enabled) return quiet >= 1;
  if (halt) return (word & statusword::target_reached) && quiet >= 1;
  return quiet >= 2;
}

// Whether a change of position over an interval is a velocity of at most standstill_velocity.
inline bool Controller::slow(std::int32_t from, std::int32_t to, std::int64_t interval_ns) const noexcept {
  const double change = std::abs(static_cast<double>(to) - static_cast<double>(from));
  if (interval_ns <= 0) return change == 0;
  return change <= config_.standstill_velocity * (static_cast<double>(interval_ns) * 1e-9);
}

inline void Controller::tick_sdo_reaction(int a, bool halt, std::int64_t now_ns) noexcept {
  AxisState& x = axes_[a];
  if (x.job_next >= x.job_count && !x.job_issued) {
    if (x.reacted && x.polled_status && x.polled_position) {
      x.polled_quiet = x.have_polled && slow(x.last_polled_position, x.polled_position_value,
                                             x.polled_ns - x.last_polled_ns)
                           ? x.polled_quiet + 1
                           : 0;
      x.have_polled = true;
      x.last_polled_position = x.polled_position_value;
      x.last_polled_ns = x.polled_ns;
      x.still = stands_still(x.polled_statusword, x.polled_quiet, halt);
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
inline void Controller::diagnose_emcy(int a, std::int64_t now_ns) noexcept {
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

inline void Controller::tick_stopping(std::int64_t now_ns) noexcept {
  if (braking_ && !tick_braking(now_ns)) return;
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
        x.quiet = x.have_previous && slow(x.previous_position, x.position, x.tpdo_ns - x.previous_tpdo_ns)
                      ? x.quiet + 1
                      : 0;
        x.still = stands_still(x.statusword, x.quiet, halt);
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

}  // namespace serpentine::canopen
