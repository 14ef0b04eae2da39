// Per-period cost of the teleop executor (issue 12 item 6, bench/README.md), against the control
// period: each period one command, one planner step, the step's axis targets, the drives' limit
// checks, and the waypoint into the set-point stream (teleop/stream.hpp) with that period's
// stream set-points (period / SYNC of them).
//
//   teleop_bench [--sections 6,10] [--periods 1000] [--sync-ms 10] [--json 1]
//
// Prints, per N, p50 and p99 of the executor's period (command -> waypoint: the input-to-first-
// set-point latency of the compute, the stream's next() not included) and of the whole period
// (executor + push + the period's set-points), in microseconds, at a constant stick (full feed,
// yaw 0.3, pitch -0.2) and the default rates (50 ms, 20 mm/s, 3 deg/s). Timed with
// std::chrono::steady_clock; the first 100 periods (start-up) are left out.
//
// Velocity continuity at that constant input: the feed axis' velocity at every stream set-point
// after the start-up, slowest and fastest, as a fraction of nominal (tip_speed in counts/s): a
// stop and restart between the executor's periods would show as a slowest near 0. With --json 1
// each N is one JSON object on a line (bench/teleop_bench.py reads them).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "serpentine/teleop/stream.hpp"

namespace {

using namespace serpentine;
using namespace serpentine::teleop;
using Clock = std::chrono::steady_clock;

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

void bench(int sections, int periods, double sync, bool json) {
  const Manipulator m = Manipulator::uniform(sections, 1110.0 / sections);
  const DriveLimits limits = drive_limits(m, 20.0, 100.0, 50.0, 200.0);
  const Rates rates;
  Executor ex(Planner(m), limits, rates, periods + 16);
  StreamOptions options;
  options.period = sync;
  SetpointStream stream(limits.max_velocity, limits.max_acceleration, ex.targets().cast<double>(), options);
  Eigen::VectorXd scratch(m.axes()), position(m.axes()), velocity(m.axes());
  const int per_period = static_cast<int>(rates.period / sync + 0.5);
  std::vector<double> step_us, period_us;
  Command c;
  c.enable = true, c.feed = 1.0, c.yaw = 0.3, c.pitch = -0.2;
  int refused = 0;
  const int feed = m.feed_axis();
  const double nominal = rates.tip_speed * std::abs(counts_per_mm(m, feed));  // counts/s at full feed
  double slowest = 1e300, fastest = 0.0;
  for (int k = 0; k < periods; ++k) {
    c.t = k * rates.period;
    const auto t0 = Clock::now();
    const PeriodResult r = ex.period(c, c.t);
    const auto t1 = Clock::now();
    to_stream(r, ex, stream, scratch);
    double feed_lo = 1e300, feed_hi = 0.0;  // kept outside the timed span below
    for (int i = 0; i < per_period; ++i) {
      stream.next(position, velocity);
      feed_lo = std::min(feed_lo, std::abs(velocity[feed]));
      feed_hi = std::max(feed_hi, std::abs(velocity[feed]));
    }
    const auto t2 = Clock::now();
    refused += r.event == Event::refused;
    if (k >= 100) {
      step_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      period_us.push_back(std::chrono::duration<double, std::micro>(t2 - t0).count());
      slowest = std::min(slowest, feed_lo), fastest = std::max(fastest, feed_hi);
    }
  }
  const auto slow = std::count_if(period_us.begin(), period_us.end(), [](double us) { return us > 1000.0; });
  if (json) {
    std::printf(
        "{\"sections\": %d, \"periods\": %zu, \"period_ms\": %g, \"setpoints_per_period\": %d, "
        "\"executor_p50_us\": %.3f, \"executor_p99_us\": %.3f, \"period_p50_us\": %.3f, "
        "\"period_p99_us\": %.3f, \"period_max_us\": %.3f, \"refused\": %d, \"feed_nominal\": %.1f, "
        "\"feed_slowest\": %.1f, \"feed_fastest\": %.1f}\n",
        sections, period_us.size(), rates.period * 1e3, per_period, percentile(step_us, 0.5),
        percentile(step_us, 0.99), percentile(period_us, 0.5), percentile(period_us, 0.99),
        percentile(period_us, 1.0), refused, nominal, slowest, fastest);
    return;
  }
  std::printf(
      "N = %2d  executor p50 %7.1f us  p99 %7.1f us   executor + stream p50 %7.1f us  p99 %7.1f us  max "
      "%7.1f us "
      "(%ld periods over 1 ms; period %.0f ms, %d set-points each; %d refused); feed %.2f .. %.2f of "
      "nominal\n",
      sections, percentile(step_us, 0.5), percentile(step_us, 0.99), percentile(period_us, 0.5),
      percentile(period_us, 0.99), percentile(period_us, 1.0), static_cast<long>(slow), rates.period * 1e3,
      per_period, refused, slowest / nominal, fastest / nominal);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sections = {6, 10};
  int periods = 1000;  // 1000 mm of tip travel: within the arm length past the rail exit
  double sync = 0.01;
  bool json = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--sections") {
      sections.clear();
      std::stringstream in(value);
      for (std::string s; std::getline(in, s, ',');) sections.push_back(std::atoi(s.c_str()));
    } else if (key == "--periods") {
      periods = std::atoi(value.c_str());
    } else if (key == "--sync-ms") {
      sync = std::atof(value.c_str()) / 1e3;
    } else if (key == "--json") {
      json = value != "0";
    } else {
      std::fprintf(stderr, "teleop_bench: unknown option %s\n", key.c_str());
      return 2;
    }
  }
  for (int n : sections) bench(n, periods, sync, json);
  return 0;
}
