#pragma once
// Part of the Controller (controller.hpp): step execution: profiles by SDO, set-points by RPDO with the new
// set-point handshake, done judged on TPDOs after the command, the step deadline, and the disarming after the
// last step. docs/design.md §9 (sequence steps 4 to 7). Member definitions only; include
// serpentine/canopen/controller.hpp.

#include "serpentine/canopen/controller.hpp"

namespace serpentine::canopen {

// Seconds to ns, saturated (no double -> int64 overflow for an absurd duration or tolerance).
inline std::int64_t Controller::to_ns(double s) noexcept {
  constexpr double most = 4e18;  // ns: 126 years, well inside int64
  const double ns = s * 1e9;
  if (!(ns > 0)) return 0;
  return ns < most ? static_cast<std::int64_t>(ns) : static_cast<std::int64_t>(most);
}

inline std::int64_t Controller::saturating_add(std::int64_t a, std::int64_t b) noexcept {
  constexpr std::int64_t most = std::numeric_limits<std::int64_t>::max();
  return b > 0 && a > most - b ? most : a + b;
}

inline void Controller::begin_step(int k, std::int64_t now_ns) noexcept {
  step_ = k;
  if (k == 0) {
    for (int a = 0; a < axes_count_; ++a) {
      approach_from_[a] = axes_[a].position;
      approach_to_[a] = table_.target(0, a);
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
    if (continuous_) {  // streamed from where the axes are (detail/controller_stream.hpp)
      begin_streaming(now_ns);
      return;
    }
  }
  for (int a = 0; a < axes_count_; ++a) {
    AxisState& x = axes_[a];
    const std::int64_t to = table_.target(k, a);
    x.moves = k == 0 || to != table_.target(k - 1, a);
    const std::int64_t v = k == 0 ? approach_velocity_[a] : table_.velocity(k, a);
    const std::int64_t acc = k == 0 ? approach_acceleration_[a] : table_.acceleration(k, a);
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

inline void Controller::send_set_points(std::int64_t now_ns) noexcept {
  for (AxisState& x : axes_) x.job_count = x.job_next = 0;
  const int k = step_;
  const double duration = k == 0 ? approach_duration_ : table_.duration[k];
  const double margin_s = duration * (1.0 + config_.step_margin_fraction) + table_.limits.end_tolerance;
  step_budget_ns_ = saturating_add(to_ns(margin_s), config_.step_margin_ns);
  step_planned_ns_ = to_ns(duration);
  step_started_ns_ = now_ns;
  for (int a = 0; a < axes_count_; ++a) {
    AxisState& x = axes_[a];
    const std::int64_t to = table_.target(k, a);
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

inline void Controller::tick_moving(std::int64_t now_ns) noexcept {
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

inline void Controller::complete_step(std::int64_t now_ns) noexcept {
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

inline void Controller::advance(std::int64_t now_ns) noexcept {
  if (step_ < last_step_) {
    begin_step(step_ + 1, now_ns);
    return;
  }
  begin_disarming(now_ns, ControllerPhase::completed);
}

inline void Controller::begin_disarming(std::int64_t now_ns, ControllerPhase end) noexcept {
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
inline bool Controller::heartbeats_after_last_step() const noexcept {
  for (const AxisState& x : axes_)
    if (x.armed && !(x.heartbeat.seen() && x.heartbeat.last_heartbeat_ns() > completed_ns_)) return false;
  return true;
}

inline void Controller::tick_disarming(std::int64_t now_ns) noexcept {
  if (!all_jobs_done()) {
    if (end_phase_ == ControllerPhase::stopped && now_ns > phase_deadline_ns_) set_phase(end_phase_, now_ns);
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

}  // namespace serpentine::canopen
