#pragma once
// Part of the Controller (controller.hpp): frames and time in, frames out: the dispatch of received frames
// (heartbeat, EMCY, the TPDO), the TX ring with its ENOBUFS deadline, SYNC and our heartbeat, and the watches
// that run on time (heartbeat and TPDO silence). docs/design.md §9 (sequence steps 2 and 3), §5 (CAN
// objects). Member definitions only; include serpentine/canopen/controller.hpp.

#include "serpentine/canopen/controller.hpp"

namespace serpentine::canopen {

inline void Controller::receive(const CanFrame& frame, std::int64_t now_ns) noexcept {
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

inline void Controller::bus_event(BusEvent event, std::int64_t now_ns) noexcept {
  ++stats_.bus_events;
  last_bus_event_ = event;
  if (!bus_event_is_fatal(event) || phase_ == ControllerPhase::idle) return;
  Fault f;
  f.kind = FaultClass::bus_error;
  f.code = static_cast<std::uint32_t>(event);
  fail(f, now_ns);
}

inline ControllerStatus Controller::tick(std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  if (phase_ == ControllerPhase::idle) return ControllerStatus::running;
  produce_cyclic(now_ns);
  if (cycle_due_) {      // continuous: one set-point per axis every SYNC period, the standing one
    cycle_due_ = false;  // too while disarming (a CSP drive expects one per SYNC until NMT stops it)
    if (phase_ == ControllerPhase::streaming || braking_ ||
        (phase_ == ControllerPhase::disarming && sync_running_))
      stream_period(now_ns);
  }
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
      if (all_jobs_done()) {
        if (mode_decided_)
          begin_starting(now_ns);
        else
          decide_motion(now_ns);
      }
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
    case ControllerPhase::streaming:
      tick_streaming(now_ns);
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

inline void Controller::tx_pop(std::int64_t now_ns) noexcept {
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

inline void Controller::tx_blocked(std::int64_t now_ns) noexcept {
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

inline void Controller::enqueue(const CanFrame& frame) noexcept {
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

inline void Controller::command(int a, std::uint16_t controlword, std::int64_t target) noexcept {
  AxisState& x = axes_[a];
  x.controlword = controlword;
  x.target = target;
  x.command_sync = syncs_enqueued_;
  CanFrame frame = rpdo1_frame(x.node, controlword, static_cast<std::int32_t>(target));
  frame.id = x.layout.rpdo_cob_id(x.node);
  enqueue(frame);
}

inline void Controller::produce_cyclic(std::int64_t now_ns) noexcept {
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
    cycle_due_ = continuous_;
  }
}

inline void Controller::on_heartbeat(int a, const CanFrame& frame, std::int64_t now_ns) noexcept {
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

inline void Controller::on_emcy(int a, const CanFrame& frame, std::int64_t now_ns) noexcept {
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

inline void Controller::on_tpdo1(int a, const CanFrame& frame, std::int64_t now_ns) noexcept {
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
  x.previous_tpdo_ns = x.tpdo_ns;
  x.statusword = feedback.statusword;
  x.position = feedback.position_actual;
  x.have_tpdo = true;
  x.fresh = true;
  x.tpdo_ns = now_ns;
  x.tpdo_sync = syncs_sent_;
  x.sync_answered = true;
  if (!x.enabled) return;
  if (phase_ == ControllerPhase::streaming) check_following(a, now_ns);
  if (fault_) return;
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

inline void Controller::watch_heartbeats(std::int64_t now_ns) noexcept {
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

inline void Controller::watch_pdos(std::int64_t now_ns) noexcept {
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

}  // namespace serpentine::canopen
