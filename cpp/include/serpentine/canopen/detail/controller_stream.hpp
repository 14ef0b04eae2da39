#pragma once
// Part of the Controller (controller.hpp): continuous motion in cyclic synchronous position
// (docs/design.md §15). Every SYNC period the active SetpointStream (setpoint_stream.hpp) yields
// one set-point per axis, sent right after the SYNC by RPDO1 (controlword 0x0F, 0x607A); the
// drives reach it by the next SYNC.
//
// - Step 0 streams from where the axes are to the plan's start (a short move within
//   `start_window`, or the approach at `approach_speed_fraction` of the limits) and ends at rest.
// - Then the steps: plan rows pushed as the stream's window has room (the policy of
//   time_parametrise, so the plan's times are the controller's), gated by recorded step +
//   `lookahead` with `hold_after_step`; or online waypoints (push_waypoint).
// - A waypoint is passed when the stream has gone through it; its step is completed once a TPDO
//   answering a later SYNC comes from every axis (each TPDO is checked as it comes: operation
//   enabled, no following error, |actual - set-point| within `following_error_window`). Where the
//   axes come to rest on a waypoint, every axis must also be within `target_window` of it, by the
//   rest time + end tolerance + step margin, else the step overruns.
// - A halt (operator stop, history failure) brakes through the stream along the path within the
//   limits; a fault quick-stops (0x02) and no set-point follows it.
// Member definitions only; include serpentine/canopen/controller.hpp.

#include "serpentine/canopen/controller.hpp"

namespace serpentine::canopen {

// Setup: the streams and their buffers (all the allocation continuous motion needs).
inline void Controller::make_streams() {
  StreamOptions options = config_.stream;
  options.period = static_cast<double>(config_.sync_period_ns) * 1e-9;
  start_targets_ = table_.target.row(0).transpose().cast<double>();
  stream_.emplace(table_.limits.max_velocity, table_.limits.max_acceleration, start_targets_, options);
  StreamOptions approach = options;
  approach.capacity = 2;  // one move: from where the axes are to the start
  approach_.emplace(approach_limits_.max_velocity, approach_limits_.max_acceleration, start_targets_,
                    approach);
  stream_position_ = Eigen::VectorXd::Zero(axes_count_);
  stream_velocity_ = Eigen::VectorXd::Zero(axes_count_);
  row_ = Eigen::VectorXd::Zero(axes_count_);
  waypoint_step_.assign(static_cast<std::size_t>(options.capacity) + 2, 0);
  passes_.resize(static_cast<std::size_t>(2 * options.capacity) + 8);
}

// Step 0, after the start check: stream from the actual positions to the start.
inline void Controller::begin_streaming(std::int64_t now_ns) noexcept {
  for (int a = 0; a < axes_count_; ++a) row_[a] = static_cast<double>(axes_[a].position);
  begin_stream(*approach_, row_);
  push_step(start_targets_, 0);
  approach_->end();
  next_row_ = 1;
  waypoints_ = 1;
  set_phase(ControllerPhase::streaming, now_ns);
}

inline void Controller::begin_stream(SetpointStream& stream,
                                     const Eigen::Ref<const Eigen::VectorXd>& start) noexcept {
  active_ = &stream;
  stream.reset(start);
  stream_pushed_ = stream_passed_ = 0;
  waypoint_step_[0] = completed_step_;
}

// A waypoint standing for `step`; a duplicate adds no waypoint: a plan row's step is the last
// waypoint's too (passed already if the stream is through it), an online duplicate is no step.
inline StreamStatus Controller::push_step(const Eigen::Ref<const Eigen::VectorXd>& targets,
                                          int step) noexcept {
  const StreamStatus status = active_->push(targets);
  const std::size_t ring = waypoint_step_.size();
  if (status == StreamStatus::ok) {
    ++stream_pushed_;
    waypoint_step_[static_cast<std::size_t>(stream_pushed_) % ring] = step;
  } else if (status == StreamStatus::duplicate && !(config_.online && active_ == &*stream_)) {
    if (stream_passed_ == stream_pushed_)
      add_pass(step, !active_->moving(), now_ns_);
    else
      waypoint_step_[static_cast<std::size_t>(stream_pushed_) % ring] = step;
  }
  return status;
}

inline void Controller::add_pass(int step, bool rest, std::int64_t now_ns) noexcept {
  Pass p;
  p.step = step;
  p.sync = syncs_enqueued_;
  p.rest = rest;
  p.time_ns = now_ns;
  if (pass_count_ == passes_.size()) {  // TPDOs lag far behind: the newest pass stands for both
    Pass& last = passes_[(pass_head_ + pass_count_ - 1) % passes_.size()];
    last = p;
    return;
  }
  passes_[(pass_head_ + pass_count_) % passes_.size()] = p;
  ++pass_count_;
}

// Plan mode: the table's rows, as the window has room (and, with hold_after_step, no step past
// the last recorded one + lookahead); the last one ends the path.
inline void Controller::feed_rows() noexcept {
  if (config_.online || active_ != &*stream_) return;
  while (next_row_ <= last_step_) {
    if (config_.hold_after_step && next_row_ > recorded_step_ + config_.lookahead) return;
    row_ = table_.target.row(next_row_).transpose().cast<double>();
    if (push_step(row_, next_row_) == StreamStatus::full) return;
    if (next_row_ == last_step_) stream_->end();
    ++next_row_;
  }
}

// One SYNC period: the next set-point of every axis, and the waypoints it passed.
inline void Controller::stream_period(std::int64_t now_ns) noexcept {
  if (!active_) return;
  if (!braking_ && phase_ == ControllerPhase::streaming) feed_rows();
  active_->next(stream_position_, stream_velocity_);
  for (int a = 0; a < axes_count_; ++a) {
    AxisState& x = axes_[a];
    const std::int64_t target = std::llround(stream_position_[a]);
    command(a, controlword::enable_operation, target);
    const std::size_t slot = syncs_enqueued_ % x.sent.size();
    x.sent[slot] = static_cast<std::int32_t>(target);
    x.sent_sync[slot] = syncs_enqueued_ + 1;
  }
  if (braking_ || phase_ != ControllerPhase::streaming) return;
  const std::int64_t passed = stream_pushed_ - active_->pending();
  while (stream_passed_ < passed) {
    ++stream_passed_;
    const bool rest = stream_passed_ == passed && !active_->moving();
    add_pass(waypoint_step_[static_cast<std::size_t>(stream_passed_) % waypoint_step_.size()], rest, now_ns);
  }
}

// The controller's own following-error check: a TPDO answering SYNC n shows where the axis was
// at that SYNC, which is where the set-point sent after SYNC n-1 told it to be.
inline void Controller::check_following(int a, std::int64_t now_ns) noexcept {
  AxisState& x = axes_[a];
  if (x.tpdo_sync < 1) return;
  const std::uint64_t sync = x.tpdo_sync - 1;
  const std::size_t slot = sync % x.sent.size();
  if (x.sent_sync[slot] != sync + 1) return;  // no set-point went out after that SYNC
  const std::int64_t error = std::abs(static_cast<std::int64_t>(x.position) - x.sent[slot]);
  stats_.max_following_error = std::max(stats_.max_following_error, error);
  if (error <= config_.following_error_window) return;
  Fault f = axis_fault(FaultClass::following_error, a);
  f.value = x.position;
  f.expected = x.sent[slot];
  f.index = object::position_actual;  // the controller's own check (controller_fault.hpp)
  f.extra = static_cast<std::uint32_t>(config_.following_error_window);
  fail(f, now_ns);
}

inline bool Controller::within_target_window() const noexcept {
  for (const AxisState& x : axes_) {
    const std::int64_t off = static_cast<std::int64_t>(x.position) - x.target;
    if (off > config_.target_window || -off > config_.target_window) return false;
  }
  return true;
}

inline void Controller::tick_streaming(std::int64_t now_ns) noexcept {
  confirm_passes(now_ns);
  if (fault_ || phase_ != ControllerPhase::streaming) return;
  if (config_.hold_after_step && completed_step_ > recorded_step_) {
    if (unrecorded_since_ns_ < 0) unrecorded_since_ns_ = now_ns;
    if (now_ns - unrecorded_since_ns_ > config_.record_timeout_ns) {
      history_failed(now_ns, "the step was not recorded in time");
      return;
    }
  }
  // Online, finishing: once at rest on the last waypoint (or halted) with every pass confirmed.
  if (finishing_ && active_ == &*stream_ && !active_->moving() && pass_count_ == 0) {
    if (finish_sync_ == 0) finish_sync_ = syncs_enqueued_;  // the set-points stand from here on
    std::uint64_t answered = std::numeric_limits<std::uint64_t>::max();
    for (const AxisState& x : axes_) answered = std::min(answered, x.tpdo_sync);
    if (answered > finish_sync_ && within_target_window())
      begin_disarming(now_ns, ControllerPhase::completed);
  }
}

// Passes confirmed by a TPDO of every axis answering a later SYNC complete their steps; a rest
// pass also needs every axis within target_window, by its deadline.
inline void Controller::confirm_passes(std::int64_t now_ns) noexcept {
  std::uint64_t answered = std::numeric_limits<std::uint64_t>::max();
  for (const AxisState& x : axes_) answered = std::min(answered, x.tpdo_sync);
  while (pass_count_ > 0 && !fault_ && phase_ == ControllerPhase::streaming) {
    const Pass p = passes_[pass_head_];
    if (answered <= p.sync) return;
    if (p.rest && !within_target_window()) {
      const std::int64_t budget =
          saturating_add(to_ns(table_.limits.end_tolerance), config_.step_margin_ns + config_.sync_period_ns);
      if (now_ns - p.time_ns <= budget) return;
      for (int a = 0; a < axes_count_; ++a) {
        const AxisState& x = axes_[a];
        const std::int64_t off = static_cast<std::int64_t>(x.position) - x.target;
        if (off <= config_.target_window && -off <= config_.target_window) continue;
        Fault f = axis_fault(FaultClass::step_overrun, a);
        f.value = x.position;
        f.expected = x.target;
        f.elapsed_ns = now_ns - p.time_ns;
        f.detail = "not within target_window of the waypoint";
        fail(f, now_ns);
        return;
      }
    }
    pass_head_ = (pass_head_ + 1) % passes_.size();
    --pass_count_;
    complete_through(p.step, now_ns);
  }
}

inline void Controller::complete_through(int step, std::int64_t now_ns) noexcept {
  while (completed_step_ < step && !fault_) {
    step_ = completed_step_ + 1;
    completed_step_ = step_;
    completed_ns_ = now_ns;
    if (observer_) observer_->step_completed(step_, now_ns);
  }
  if (fault_) return;
  step_ = config_.online ? completed_step_ + 1 : std::min(completed_step_ + 1, last_step_);
  if (!config_.online && completed_step_ >= last_step_) {
    begin_disarming(now_ns, ControllerPhase::completed);
    return;
  }
  if (completed_step_ == 0 && active_ == &*approach_) {  // at the start: the steps begin
    begin_stream(*stream_, start_targets_);
    pass_head_ = pass_count_ = 0;
  }
}

// --- halt through the stream ------------------------------------------------------------------

inline void Controller::begin_braking() noexcept {
  braking_ = true;
  active_->halt();
}

// While braking: true once the stream is at rest (standstill is confirmed from then on, on TPDOs
// after the last set-point, as for any halt).
inline bool Controller::tick_braking(std::int64_t now_ns) noexcept {
  if (active_->moving()) {
    stop_deadline_ns_ = now_ns + config_.stop_timeout_ns;
    return false;
  }
  braking_ = false;
  for (AxisState& x : axes_) x.enabled = false;
  stop_deadline_ns_ = now_ns + config_.stop_timeout_ns;
  return true;
}

// --- online waypoints -------------------------------------------------------------------------

inline StreamStatus Controller::push_waypoint(const Eigen::Ref<const Eigen::VectorXd>& targets) noexcept {
  if (!streaming() || active_ != &*stream_) return StreamStatus::not_streaming;
  if (targets.size() != axes_count_) return StreamStatus::wrong_size;
  if (!targets.allFinite()) return StreamStatus::non_finite;
  for (int a = 0; a < axes_count_; ++a)
    if (targets[a] < static_cast<double>(table_.limits.min_position[a]) ||
        targets[a] > static_cast<double>(table_.limits.max_position[a]))
      return StreamStatus::out_of_limits;
  if (config_.hold_after_step && waypoints_ > recorded_step_ + config_.lookahead) return StreamStatus::full;
  const StreamStatus status = push_step(targets, waypoints_);
  if (status == StreamStatus::ok) ++waypoints_;
  return status;
}

inline void Controller::end_waypoints() noexcept {
  if (streaming() && active_ == &*stream_) stream_->end();
}

inline void Controller::halt_motion() noexcept {
  if (streaming() && active_ == &*stream_) stream_->halt();
}

inline void Controller::resume_motion() noexcept {
  if (streaming() && active_ == &*stream_) stream_->resume();
}

inline void Controller::finish(std::int64_t now_ns) noexcept {
  (void)now_ns;
  if (!streaming()) return;
  stream_->end();
  finishing_ = true;
}

}  // namespace serpentine::canopen
