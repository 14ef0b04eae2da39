#pragma once
// The operator's periods inside serpentine-can's deterministic loop (docs/design.md §14): a
// CycleHook that, once the controller streams, takes one command per period (every
// `period_ns` on absolute deadlines), runs the online executor, and extends the Controller's
// motion through its online API (CSP_API.md):
//
//   a waypoint         push_waypoint(targets) (resume_motion() first after a halt); the writer
//                      is told what row the waypoint makes when the controller passes it;
//   nothing to do,     end_waypoints(): the arm comes to rest at the last waypoint pushed;
//   a refusal
//   released, stale,   halt_motion(): braking along the path starts in this period;
//   invalid
//   quick stop         request_quick_stop(): the fault-style quick stop, the session ends;
//   input gone         halt_motion() then finish(): the session ends at rest (exit 5);
//   log ended          end_waypoints() then finish(): the session is done (exit 0).
//
// Every operator event goes to the history writer's queue (told and logged off the loop). The
// hook allocates nothing: the executor, the input, the waypoint table and the record are sized
// before the loop.

#include <cstdint>

#include "runner.hpp"
#include "teleop_history.hpp"
#include "teleop_input.hpp"

namespace serpentine::can {

class TeleopPeriods final : public CycleHook {
 public:
  enum class End { none, log_ended, input_lost, quick_stop, step_limit };

  TeleopPeriods(teleop::Executor& executor, TeleopInput& input, TeleopWaypoints& waypoints,
                TeleopHistoryWriter& writer, TeleopRecord* record, std::int64_t period_ns, bool virtual_time);
  void cycle(canopen::Controller& controller, std::int64_t now_ns) noexcept override;

  End end() const noexcept { return end_; }
  long periods() const noexcept { return k_; }
  long moves() const noexcept { return moves_; }
  long refused() const noexcept { return refused_; }
  long late_periods() const noexcept { return late_; }

 private:
  void period(canopen::Controller& controller, std::int64_t now_ns) noexcept;
  void push(canopen::Controller& controller) noexcept;
  void close(canopen::Controller& controller, std::int64_t now_ns, End why) noexcept;

  teleop::Executor& executor_;
  TeleopInput& input_;
  TeleopWaypoints& waypoints_;
  TeleopHistoryWriter& writer_;
  TeleopRecord* record_;
  std::int64_t period_ns_, next_ns_ = -1;
  long k_ = 0, moves_ = 0, refused_ = 0, late_ = 0;
  bool virtual_time_, halted_ = false, pending_ = false;
  End end_ = End::none;
  Eigen::VectorXd scratch_;
};

}  // namespace serpentine::can
