#include "teleop_loop.hpp"

namespace serpentine::can {

using canopen::Controller;
using teleop::Event;

TeleopPeriods::TeleopPeriods(teleop::Executor& executor, TeleopInput& input, TeleopWaypoints& waypoints,
                             TeleopHistoryWriter& writer, TeleopRecord* record, std::int64_t period_ns,
                             bool virtual_time)
    : executor_(executor),
      input_(input),
      waypoints_(waypoints),
      writer_(writer),
      record_(record),
      period_ns_(period_ns),
      virtual_time_(virtual_time),
      scratch_(Eigen::VectorXd::Zero(executor.targets().size())) {}

void TeleopPeriods::cycle(Controller& controller, std::int64_t now_ns) noexcept {
  // A dry run has no real time to keep: every passed waypoint is made durable before time goes on
  // (as the plan loop waits in `holding`), so simulated time never outruns the history.
  if (virtual_time_) writer_.wait_for(controller.completed_step());
  if (end_ != End::none || !controller.streaming()) return;
  if (pending_) push(controller);       // the stream was full: the waypoint goes when there is room
  if (next_ns_ < 0) next_ns_ = now_ns;  // the first period starts when the drives stream
  if (now_ns < next_ns_) return;
  period(controller, now_ns);
  next_ns_ += period_ns_;
  if (next_ns_ <= now_ns) {  // a late loop: keep the period grid, count what was skipped
    while (next_ns_ <= now_ns) next_ns_ += period_ns_, ++late_;
  }
}

void TeleopPeriods::period(Controller& controller, std::int64_t now_ns) noexcept {
  if (pending_) return;  // the executor waits for the stream (it is a period ahead at most)
  double now = 0;
  teleop::Command c;
  const TeleopInput::State state = input_.sample(k_, now_ns, now, c);
  ++k_;
  const int entry = executor_.planner().history_size() - 1;
  switch (state) {
    case TeleopInput::State::none_yet:
      return;
    case TeleopInput::State::ended:
      close(controller, now_ns, End::log_ended);
      return;
    case TeleopInput::State::gone: {
      const teleop::PeriodResult r = executor_.lost(now);
      writer_.event(r, entry);
      controller.halt_motion();
      close(controller, now_ns, End::input_lost);
      return;
    }
    case TeleopInput::State::fresh:
      break;
  }
  if (record_) record_->write(c);
  const teleop::PeriodResult r = executor_.period(c, now);
  if (r.event != Event::none) writer_.event(r, entry);
  if (r.event == Event::refused) ++refused_;
  if (r.event == Event::quick_stop) {
    controller.request_quick_stop(now_ns, "the operator's quick-stop button");
    end_ = End::quick_stop;
    return;
  }
  if (r.waypoint) {
    if (controller.waypoints() >= waypoints_.capacity()) {
      close(controller, now_ns, End::step_limit);
      return;
    }
    if (halted_) controller.resume_motion(), halted_ = false;
    waypoints_.set(controller.waypoints(), executor_.planner(), executor_.targets());
    ++moves_;
    push(controller);
    return;
  }
  if (r.halt && !halted_ && r.event != Event::none) {  // released, stale, invalid: brake now
    controller.halt_motion();
    halted_ = true;
    return;
  }
  if (!halted_) controller.end_waypoints();  // nothing asked, or refused: rest at the last waypoint
}

void TeleopPeriods::push(Controller& controller) noexcept {
  scratch_ = executor_.targets().cast<double>();
  const StreamStatus status = controller.push_waypoint(scratch_);
  pending_ = status == StreamStatus::full;
}

void TeleopPeriods::close(Controller& controller, std::int64_t now_ns, End why) noexcept {
  if (why != End::input_lost) controller.end_waypoints();
  controller.finish(now_ns);
  end_ = why;
}

}  // namespace serpentine::can
