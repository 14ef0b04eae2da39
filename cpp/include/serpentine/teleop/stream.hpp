#pragma once
// The executor's periods into the set-point stream (setpoint_stream.hpp): the arm moves
// continuously while the operator holds the stick, and holds where the history says it is when
// a period brings no waypoint.
//
//   a waypoint        pushed: the axis targets of the arrangement the period reached (the stream
//                     moves along the path up to the waypoint before the newest, so the arm runs
//                     about a period behind the planner, never on path that could still change);
//   no waypoint       (released, stale, refused, nothing asked) end(): the newest waypoint becomes
//                     a stop, so the arm comes to rest on the last committed arrangement, within
//                     the limits, and a later push starts a new run from it;
//   quick stop, lost  halt(): brake along the path as hard as the limits allow.

#include <Eigen/Core>

#include "serpentine/setpoint_stream.hpp"
#include "serpentine/teleop/executor.hpp"

namespace serpentine::teleop {

/// Hands one period to `stream`; `scratch` (one double per axis, sized by the caller) carries the
/// targets. Returns the push's status (ok when nothing was pushed). Never allocates.
inline StreamStatus to_stream(const PeriodResult& r, const Executor& executor, SetpointStream& stream,
                              Eigen::Ref<Eigen::VectorXd> scratch) noexcept {
  if (r.event == Event::quick_stop || r.event == Event::input_lost) {
    stream.halt();
    return StreamStatus::ok;
  }
  if (!r.waypoint) {
    stream.end();
    return StreamStatus::ok;
  }
  scratch = executor.targets().cast<double>();
  return stream.push(scratch);
}

}  // namespace serpentine::teleop
