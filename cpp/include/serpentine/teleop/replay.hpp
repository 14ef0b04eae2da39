#pragma once
// An input log flown on the control clock, as a session samples it: periods start at
// t0 + k * period (t0 the first sample's t, k = 0, 1, ...); each takes the newest sample at or
// before its start, so a gap in the log goes stale as a silent device does and samples faster
// than the period are thinned as a device's would be. The log ends as a device that stops
// sending: its last sample acts for as long as it is fresh (until two periods after its t), and
// the session ends there. The same log always
// gives the same periods and the same steps (a session records the samples it used, with t on
// this clock, so its log replays to the same steps).

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "serpentine/teleop/executor.hpp"

namespace serpentine::teleop {

/// The most periods one replay runs (at 50 ms, 139 hours): a bound on a log whose t jumps.
constexpr double max_replay_periods = 1e7;

/// Start of period k of a log whose first sample is at t0.
inline double period_start(double t0, long k, double period) noexcept {
  return t0 + static_cast<double>(k) * period;
}

/// How many periods a log of `log` flies: up to two periods past its last sample (until that
/// goes stale) and one more. Throws std::invalid_argument past max_replay_periods.
inline long replay_periods(const std::vector<Command>& log, double period) {
  if (log.empty()) return 0;
  const double t0 = log.front().t;
  const double periods = std::floor((log.back().t - t0) / period * (1.0 + 1e-12) + 1e-9) + 3.0;
  if (!(periods <= max_replay_periods))
    throw std::invalid_argument("input log spans " + std::to_string(log.back().t - t0) + " s, more than " +
                                std::to_string(max_replay_periods) + " periods of " + std::to_string(period) +
                                " s");
  return static_cast<long>(periods);
}

/// A sample at a period's start belongs to that period (within this share of the period).
constexpr double replay_slack = 1e-9;

/// Flies `log` through `executor`, calling `on_period(const Command&, const PeriodResult&)` after
/// every period. Throws std::invalid_argument for a log longer than max_replay_periods.
template <class OnPeriod>
void replay(Executor& executor, const std::vector<Command>& log, OnPeriod&& on_period) {
  if (log.empty()) return;
  const double period = executor.rates().period, t0 = log.front().t;
  const long periods = replay_periods(log, period);
  const double slack = replay_slack * period;
  std::size_t i = 0;
  for (long k = 0; k < periods; ++k) {
    const double now = period_start(t0, k, period);
    while (i + 1 < log.size() && log[i + 1].t <= now + slack) ++i;
    on_period(log[i], executor.period(log[i], now));
  }
}

}  // namespace serpentine::teleop
