// The cost of the CANopen plan executor and the traffic it makes (issue 4, bench/README.md).
//
//   can_bench PLAN [--cycle-us 1000] [--sync-ms 10] [--heartbeat-ms 100] [--runs 11] [--json]
//   can_bench --sleep-latency SECONDS [--cycle-us 1000]
//
// Runs the whole plan PLAN (a serpentine-plan file) with `serpentine::canopen::Controller`
// against 19 simulated CiA 402 drives (`DriveNetwork`) in simulated time, the loop of
// `serpentine-can --dry-run` (cpp/src/can/runner.cpp) with the executable's defaults: receive
// everything the drives sent, tick, take every frame out of the controller's queue, one cycle
// after another. Measured per cycle, with std::chrono::steady_clock:
//
//   controller  `receive` of every frame of the cycle + `step_recorded` + `tick` + the
//               `tx_front` / `tx_pop` of every frame it queued: the host's whole work per cycle
//               without the bus I/O;
//   drives      the simulated drives' own work (`collect`, their `receive` of the host's frames
//               inside `send`, `tick`), timed apart and excluded from the controller's figure.
//
// The host's frames are taken out of the controller before the drives receive them (the
// executable pops each one as soon as the bus took it): same frames, same times, since the
// simulated bus takes every frame at once. A refusal would make this loop wrong, so it stops.
//
// Every frame on the bus (both directions) is also counted and its length on the wire computed
// (CAN 2.0A data frame, 11-bit id):
//   nominal     SOF 1 + id 11 + RTR 1 + IDE 1 + r0 1 + DLC 4 + 8*dlc + CRC 15 + CRC delimiter 1
//               + ACK 2 + EOF 7 + intermission 3 = 47 + 8*dlc bits (no stuff bits);
//   actual      plus the stuff bits this frame really needs (a complement bit after five equal
//               bits from SOF to the end of the CRC, the CRC-15 computed);
//   worst case  plus floor((34 + 8*dlc - 1) / 4) stuff bits, the bound for any content.
// Frames are placed at the cycle in which the other side takes them (the drives' answers at the
// cycle after the one that prompted them); the busiest 100 ms window slides one cycle at a time.
//
// The first run is a warm-up (caches, branch predictors, page faults of the arrays); then `runs`
// timed runs, each with a fresh controller and fresh drives. The traffic of every run must be
// the same (it is deterministic); the timings are pooled over the timed runs.
// --sleep-latency: the machine's own floor for the real-time loop of serpentine-can. An empty loop
// on absolute deadlines (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) every cycle) for SECONDS;
// its wake-up latency after each deadline (JSON), and the deadlines it missed.
//
// `python bench/run.py` builds this, runs it with --json and puts the numbers in its CAN table.

#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "serpentine/canopen/controller.hpp"
#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/plan_set_points.hpp"
#include "serpentine/plan_file.hpp"
#include "timing.hpp"  // cpp/src/can: serpentine-can's controller timing

namespace {

using serpentine::Plan;
using serpentine::canopen::CanFrame;
using serpentine::canopen::classify;
using serpentine::canopen::CobFunction;
using serpentine::canopen::Controller;
using serpentine::canopen::ControllerConfig;
using serpentine::canopen::ControllerObserver;
using serpentine::canopen::ControllerPhase;
using serpentine::canopen::ControllerStatus;
using serpentine::canopen::DriveConfig;
using serpentine::canopen::DriveNetwork;
using serpentine::canopen::TxStatus;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string plan;
  long cycle_us = 1000;     // serpentine-can --cycle-us default
  long sync_ms = 10;        // serpentine-can --sync-ms default
  long heartbeat_ms = 100;  // serpentine-can --heartbeat-ms default
  int runs = 11;
  bool json = false;
  double sleep_latency_s = 0;  // > 0: measure the bare sleep loop instead of a plan
};

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "can_bench: %s\n", what.c_str());
  std::exit(2);
}

// --- the frame on the wire -----------------------------------------------------------------

struct WireBits {
  int nominal = 0, actual = 0, worst = 0;
};

// Bits from SOF to the end of the CRC sequence, MSB first, as the transmitter sends them.
int frame_bits_to_crc(const CanFrame& f, std::array<std::uint8_t, 128>& bits) {
  int n = 0;
  const auto put = [&](std::uint32_t value, int width) {
    for (int i = width - 1; i >= 0; --i) bits[n++] = static_cast<std::uint8_t>((value >> i) & 1u);
  };
  put(0, 1);      // SOF (dominant)
  put(f.id, 11);  // identifier
  put(0, 3);      // RTR, IDE, r0: a data frame with an 11-bit id
  put(f.dlc, 4);  // DLC
  for (int b = 0; b < f.dlc; ++b) put(f.data[b], 8);
  std::uint32_t crc = 0;  // CRC-15, x^15 + x^14 + x^10 + x^8 + x^7 + x^4 + x^3 + 1
  for (int i = 0; i < n; ++i) {
    const std::uint32_t next = bits[i] ^ ((crc >> 14) & 1u);
    crc = (crc << 1) & 0x7FFFu;
    if (next) crc ^= 0x4599u;
  }
  put(crc, 15);
  return n;
}

WireBits wire_bits(const CanFrame& f) {
  const int dlc = std::min<int>(f.dlc, 8);
  WireBits w;
  w.nominal = 47 + 8 * dlc;
  w.worst = w.nominal + (34 + 8 * dlc - 1) / 4;
  std::array<std::uint8_t, 128> bits{};
  const int n = frame_bits_to_crc(f, bits);
  int stuffed = 0, run = 0;
  std::uint8_t last = 2;
  for (int i = 0; i < n; ++i) {
    if (bits[i] == last) {
      ++run;
    } else {
      last = bits[i];
      run = 1;
    }
    if (run == 5) {  // the stuff bit is the complement and starts the next run
      ++stuffed;
      last = static_cast<std::uint8_t>(1 - last);
      run = 1;
    }
  }
  w.actual = w.nominal + stuffed;
  return w;
}

// --- frame kinds -------------------------------------------------------------------------------

enum Kind {
  k_nmt,
  k_sync,
  k_rpdo1,
  k_sdo_request,
  k_host_heartbeat,
  k_tpdo1,
  k_sdo_response,
  k_drive_heartbeat,
  k_emcy,
  k_other,
  kinds
};
const char* const kind_names[kinds] = {
    "nmt",   "sync",         "rpdo1",           "sdo_request", "host_heartbeat",
    "tpdo1", "sdo_response", "drive_heartbeat", "emcy",        "other"};

Kind kind_of(const CanFrame& f, bool from_host) {
  switch (classify(f.id).function) {
    case CobFunction::nmt:
      return k_nmt;
    case CobFunction::sync:
      return k_sync;
    case CobFunction::rpdo1:
      return k_rpdo1;
    case CobFunction::sdo_rx:
      return k_sdo_request;
    case CobFunction::heartbeat:
      return from_host ? k_host_heartbeat : k_drive_heartbeat;
    case CobFunction::tpdo1:
      return k_tpdo1;
    case CobFunction::sdo_tx:
      return k_sdo_response;
    case CobFunction::emcy:
      return k_emcy;
    default:
      return k_other;
  }
}

// --- one run of the plan -------------------------------------------------------------------

enum PhaseClass : std::uint8_t { p_bring_up, p_profiles, p_moving, p_end, phase_classes };
const char* const phase_names[phase_classes] = {"bring_up", "profiles", "moving", "end"};

PhaseClass phase_class(ControllerPhase p) {
  switch (p) {
    case ControllerPhase::idle:
    case ControllerPhase::pre_operational:
    case ControllerPhase::configuring:
    case ControllerPhase::starting:
    case ControllerPhase::enabling:
      return p_bring_up;
    case ControllerPhase::profiles:
      return p_profiles;
    case ControllerPhase::moving:
    case ControllerPhase::holding:
      return p_moving;
    default:
      return p_end;
  }
}

// Completed steps count as recorded at once (serpentine-can without --history, whose
// ImmediateRecorder does this), and the frame counts of every step are kept.
class StepCounter final : public ControllerObserver {
 public:
  explicit StepCounter(int steps) {
    sent.reserve(static_cast<std::size_t>(steps));
    received.reserve(static_cast<std::size_t>(steps));
  }
  void step_completed(int step, std::int64_t) noexcept override {
    recorded = step;
    if (controller && sent.size() < sent.capacity()) {
      sent.push_back(controller->stats().frames_sent);
      received.push_back(controller->stats().frames_received);
    }
  }
  const Controller* controller = nullptr;
  int recorded = -1;
  std::vector<std::uint64_t> sent, received;  // cumulative, at each step's completion
};

struct Cycle {
  std::int32_t controller_ns = 0, drives_ns = 0;
  std::uint16_t sent = 0, received = 0;
  std::int32_t bits_nominal = 0, bits_actual = 0, bits_worst = 0;
  PhaseClass phase = p_bring_up;
  std::int16_t step = -1;  // the plan step being run, -1 in the bring-up
  bool tpdo = false;       // a TPDO1 was among the frames received
};

struct Run {
  std::vector<Cycle> cycles;
  ControllerStatus status = ControllerStatus::running;
  std::string fault;
  int steps_completed = 0;
  std::int64_t bring_up_ns = 0, elapsed_ns = 0;
  std::vector<std::uint64_t> step_sent, step_received;  // per step (step 0 includes the bring-up)
  std::array<std::uint64_t, kinds> frames{}, bits_nominal{}, bits_actual{}, bits_worst{};
  serpentine::canopen::ControllerStats stats;
};

ControllerConfig executable_config(const Options& o) {
  serpentine::can::Timing timing;  // serpentine-can's defaults
  timing.sync_ms = o.sync_ms;
  timing.heartbeat_ms = o.heartbeat_ms;
  return serpentine::can::controller_timing(timing);
}

std::vector<DriveConfig> drives_at_start(const Plan& plan) {
  std::vector<DriveConfig> configs;
  for (int a = 0; a < plan.manipulator.axes(); ++a) {
    DriveConfig c;
    c.node_id = static_cast<std::uint8_t>(plan.manipulator.node_id[a]);
    c.initial_position = static_cast<std::int32_t>(plan.target(0, a));
    configs.push_back(c);
  }
  return configs;
}

std::int32_t ns_between(Clock::time_point a, Clock::time_point b) {
  return static_cast<std::int32_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count());
}

Run run_plan(const Plan& plan, const Options& o, std::size_t expected_cycles) {
  const ControllerConfig config = executable_config(o);
  StepCounter counter(plan.steps());
  DriveNetwork net(drives_at_start(plan));
  Controller controller(serpentine::canopen::set_point_table(plan), config, &counter);
  counter.controller = &controller;
  Run run;
  run.cycles.reserve(expected_cycles);
  std::array<CanFrame, 256> inbox{}, outbox{};
  const std::int64_t cycle = o.cycle_us * 1000;
  // Generous: the plan's time, 10 % margin, 1 s per step for SDOs and set-point handshakes.
  const std::int64_t limit_ns =
      static_cast<std::int64_t>((plan.duration.sum() * 1.1 + plan.steps() + 10) * 1e9);
  std::int64_t t = 0;
  controller.start(t);
  while (true) {
    Cycle c;
    c.phase = phase_class(controller.phase());
    c.step = static_cast<std::int16_t>(controller.step());
    const Clock::time_point t0 = Clock::now();
    const std::size_t n_in = net.collect(t, inbox);
    const Clock::time_point t1 = Clock::now();
    for (std::size_t i = 0; i < n_in; ++i) controller.receive(inbox[i], t);
    controller.step_recorded(counter.recorded);
    const ControllerStatus status = controller.tick(t);
    std::size_t n_out = 0;
    while (controller.tx_pending() && n_out < outbox.size()) {
      outbox[n_out++] = controller.tx_front();
      controller.tx_pop(t);
    }
    const Clock::time_point t2 = Clock::now();
    std::size_t refused = 0;
    for (std::size_t i = 0; i < n_out; ++i) refused += net.send(outbox[i], t) == TxStatus::sent ? 0 : 1;
    net.tick(t);
    const Clock::time_point t3 = Clock::now();
    if (refused) fail("the simulated bus refused a frame: this loop cannot time such a run");

    c.controller_ns = ns_between(t1, t2);
    c.drives_ns = ns_between(t0, t1) + ns_between(t2, t3);
    c.sent = static_cast<std::uint16_t>(n_out);
    c.received = static_cast<std::uint16_t>(n_in);
    const auto count = [&](const CanFrame& f, bool from_host) {
      const WireBits w = wire_bits(f);
      const Kind k = kind_of(f, from_host);
      ++run.frames[k];
      run.bits_nominal[k] += w.nominal;
      run.bits_actual[k] += w.actual;
      run.bits_worst[k] += w.worst;
      c.bits_nominal += w.nominal;
      c.bits_actual += w.actual;
      c.bits_worst += w.worst;
      if (k == k_tpdo1) c.tpdo = true;
    };
    for (std::size_t i = 0; i < n_in; ++i) count(inbox[i], false);
    for (std::size_t i = 0; i < n_out; ++i) count(outbox[i], true);
    run.cycles.push_back(c);

    if (status != ControllerStatus::running) {
      run.status = status;
      run.elapsed_ns = t;
      break;
    }
    if (t > limit_ns) {
      run.status = ControllerStatus::stopped;
      run.fault = "did not finish in simulated time";
      run.elapsed_ns = t;
      break;
    }
    t += cycle;
  }
  if (run.status != ControllerStatus::completed && run.fault.empty()) {
    char text[512];
    serpentine::canopen::describe_fault(controller.fault(), text, sizeof text);
    run.fault = text;
  }
  run.steps_completed = controller.completed_step() + 1;
  run.bring_up_ns = controller.enabled_ns() - controller.start_ns();
  run.stats = controller.stats();
  std::uint64_t last_sent = 0, last_received = 0;
  for (std::size_t k = 0; k < counter.sent.size(); ++k) {
    run.step_sent.push_back(counter.sent[k] - last_sent);
    run.step_received.push_back(counter.received[k] - last_received);
    last_sent = counter.sent[k];
    last_received = counter.received[k];
  }
  return run;
}

// --- statistics ------------------------------------------------------------------------------

struct Summary {
  std::size_t count = 0;
  double mean = 0, median = 0, p99 = 0, p999 = 0, max = 0, min = 0;
};

template <typename T>
Summary summarize(std::vector<T> v) {
  Summary s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const auto rank = [&](double q) {  // nearest rank
    const std::size_t i = static_cast<std::size_t>(q * static_cast<double>(v.size()));
    return static_cast<double>(v[std::min(i, v.size() - 1)]);
  };
  double sum = 0;
  for (const T& x : v) sum += static_cast<double>(x);
  s.mean = sum / static_cast<double>(v.size());
  s.median = rank(0.5);
  s.p99 = rank(0.99);
  s.p999 = rank(0.999);
  s.max = static_cast<double>(v.back());
  s.min = static_cast<double>(v.front());
  return s;
}

void print_summary(const char* name, const Summary& s, bool last = false) {
  std::printf(
      "    \"%s\": {\"count\": %zu, \"mean\": %.6g, \"median\": %.6g, \"p99\": %.6g, \"p999\": %.6g, "
      "\"max\": %.6g, \"min\": %.6g}%s\n",
      name, s.count, s.mean, s.median, s.p99, s.p999, s.max, s.min, last ? "" : ",");
}

// Sums over every window of `width` consecutive cycles.
template <typename Get>
std::vector<std::int64_t> window_sums(const std::vector<Cycle>& cycles, std::size_t width, Get get) {
  std::vector<std::int64_t> sums;
  if (cycles.size() < width || width == 0) return sums;
  std::int64_t sum = 0;
  for (std::size_t i = 0; i < cycles.size(); ++i) {
    sum += get(cycles[i]);
    if (i >= width) sum -= get(cycles[i - width]);
    if (i + 1 >= width) sums.push_back(sum);
  }
  return sums;
}

// The first window of `width` cycles with the largest sum, as the index of its first cycle.
template <typename Get>
std::size_t busiest_window(const std::vector<Cycle>& cycles, std::size_t width, Get get) {
  const std::vector<std::int64_t> sums = window_sums(cycles, width, get);
  return sums.empty() ? 0
                      : static_cast<std::size_t>(std::max_element(sums.begin(), sums.end()) - sums.begin());
}

void print_place(const char* name, const std::vector<Cycle>& cycles, std::size_t first, std::size_t width,
                 long cycle_us, bool last = false) {
  const Cycle& c = cycles[first];
  const Cycle& e = cycles[std::min(first + width, cycles.size()) - 1];
  std::printf(
      "    \"%s\": {\"start_s\": %.6g, \"cycles\": %zu, \"phase\": \"%s\", \"step\": %d, \"end_phase\": "
      "\"%s\", \"end_step\": %d}%s\n",
      name, static_cast<double>(first) * cycle_us * 1e-6, width, phase_names[c.phase], c.step,
      phase_names[e.phase], e.step, last ? "" : ",");
}

std::int64_t clock_overhead_ns() {
  std::vector<std::int64_t> d(20000);
  for (auto& x : d) {
    const Clock::time_point a = Clock::now();
    const Clock::time_point b = Clock::now();
    x = ns_between(a, b);
  }
  std::sort(d.begin(), d.end());
  return d[d.size() / 2];
}

Options parse(int argc, char** argv) {
  Options o;
  const auto value = [&](int& i) -> const char* {
    if (i + 1 >= argc) fail(std::string(argv[i]) + ": expected a value");
    return argv[++i];
  };
  const auto number = [&](int& i, long lo, long hi) {
    const std::string name = argv[i];
    const char* text = value(i);
    char* end = nullptr;
    const long v = std::strtol(text, &end, 10);
    if (end == text || *end || v < lo || v > hi)
      fail(name + " " + text + ": expected " + std::to_string(lo) + " .. " + std::to_string(hi));
    return v;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--cycle-us") {
      o.cycle_us = number(i, 100, 100'000);
    } else if (a == "--sync-ms") {
      o.sync_ms = number(i, 1, 1000);
    } else if (a == "--heartbeat-ms") {
      o.heartbeat_ms = number(i, 10, 10'000);
    } else if (a == "--runs") {
      o.runs = static_cast<int>(number(i, 1, 1000));
    } else if (a == "--sleep-latency") {
      o.sleep_latency_s = static_cast<double>(number(i, 1, 600));
    } else if (a == "--json") {
      o.json = true;
    } else if (a == "-h" || a == "--help") {
      std::puts(
          "can_bench PLAN [--cycle-us 1000] [--sync-ms 10] [--heartbeat-ms 100] [--runs 11] [--json]\n"
          "can_bench --sleep-latency SECONDS [--cycle-us 1000]");
      std::exit(0);
    } else if (!a.empty() && a[0] == '-') {
      fail("unknown option '" + a + "' (see --help)");
    } else if (o.plan.empty()) {
      o.plan = a;
    } else {
      fail("one plan file only (see --help)");
    }
  }
  if (o.plan.empty() && o.sleep_latency_s <= 0) fail("expected a plan file (see --help)");
  if (o.sync_ms * 1000 < o.cycle_us) fail("--sync-ms: expected at least one cycle");
  return o;
}

std::int64_t monotonic_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

// The loop of serpentine-can without the work: sleep to each absolute deadline, note how late.
int sleep_latency(const Options& o) {
  const std::int64_t cycle = o.cycle_us * 1000;
  const std::size_t cycles = static_cast<std::size_t>(o.sleep_latency_s * 1e9 / static_cast<double>(cycle));
  std::vector<std::int64_t> late;
  late.reserve(cycles);
  std::size_t missed = 0;
  std::int64_t deadline = monotonic_ns();
  for (std::size_t i = 0; i < cycles; ++i) {
    deadline += cycle;
    const timespec wake{static_cast<time_t>(deadline / 1'000'000'000),
                        static_cast<long>(deadline % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr) != 0) {
    }
    const std::int64_t now = monotonic_ns();
    late.push_back(now - deadline);
    if (now >= deadline + cycle) {  // as serpentine-can: keep the phase, count the overrun
      ++missed;
      while (deadline + cycle <= now) deadline += cycle;
    }
  }
  std::printf("{\n  \"cycle_us\": %ld, \"seconds\": %.6g, \"missed\": %zu,\n  \"latency_ns\": {\n",
              o.cycle_us, o.sleep_latency_s, missed);
  print_summary("all", summarize(late), true);
  std::printf("  }\n}\n");
  return 0;
}

const char* compiler() {
#if defined(__clang__) || !defined(__GNUC__)
  return __VERSION__;
#else
  return "GCC " __VERSION__;
#endif
}

bool release_build() {
#if defined(__OPTIMIZE__) && defined(NDEBUG)
  return true;
#else
  return false;
#endif
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  if (o.sleep_latency_s > 0) return sleep_latency(o);
  if (!release_build()) std::fprintf(stderr, "can_bench: warning: not an optimised release build\n");
  Plan plan;
  const serpentine::PlanError error = serpentine::read_plan_file(o.plan, plan);
  if (!error.ok()) fail(o.plan + ": " + error.what());

  const Run warmup = run_plan(plan, o, 1 << 16);
  if (warmup.status != ControllerStatus::completed) fail("the plan did not run to the end: " + warmup.fault);
  std::vector<Run> runs;
  for (int r = 0; r < o.runs; ++r) {
    runs.push_back(run_plan(plan, o, warmup.cycles.size()));
    const Run& run = runs.back();
    if (run.status != ControllerStatus::completed) fail("a timed run did not complete: " + run.fault);
    bool same = run.cycles.size() == warmup.cycles.size() && run.frames == warmup.frames;
    for (std::size_t i = 0; same && i < run.cycles.size(); ++i)
      same =
          run.cycles[i].sent == warmup.cycles[i].sent && run.cycles[i].received == warmup.cycles[i].received;
    if (!same) fail("the traffic differs between runs: the simulation is not deterministic");
  }
  const Run& first = runs.front();

  // Cycle times, pooled over the timed runs.
  std::vector<std::int32_t> all, drives, tpdo_cycles, quiet_cycles, per_run_max;
  std::array<std::vector<std::int32_t>, phase_classes> by_phase;
  for (const Run& run : runs) {
    std::int32_t worst = 0;
    for (const Cycle& c : run.cycles) {
      all.push_back(c.controller_ns);
      drives.push_back(c.drives_ns);
      by_phase[c.phase].push_back(c.controller_ns);
      (c.tpdo ? tpdo_cycles : quiet_cycles).push_back(c.controller_ns);
      worst = std::max(worst, c.controller_ns);
    }
    per_run_max.push_back(worst);
  }
  std::vector<std::uint16_t> sent_per_cycle, received_per_cycle;
  for (const Cycle& c : first.cycles) {
    sent_per_cycle.push_back(c.sent);
    received_per_cycle.push_back(c.received);
  }
  // Plan steps after the start (step 0 carries the bring-up).
  const std::vector<std::uint64_t> step_sent(first.step_sent.begin() + 1, first.step_sent.end());
  const std::vector<std::uint64_t> step_received(first.step_received.begin() + 1, first.step_received.end());
  const std::size_t window = static_cast<std::size_t>(std::max<long>(1, 100'000 / o.cycle_us));
  const auto frames = [](const Cycle& c) { return static_cast<std::int64_t>(c.sent) + c.received; };
  const auto nominal = [](const Cycle& c) { return static_cast<std::int64_t>(c.bits_nominal); };
  const auto actual = [](const Cycle& c) { return static_cast<std::int64_t>(c.bits_actual); };
  const auto worst = [](const Cycle& c) { return static_cast<std::int64_t>(c.bits_worst); };
  const auto step1 =
      std::find_if(first.cycles.begin(), first.cycles.end(), [](const Cycle& c) { return c.step >= 1; });
  const std::vector<Cycle> steps(step1, first.cycles.end());
  std::vector<std::int32_t> cycle_bits_worst, cycle_bits_nominal;
  for (const Cycle& c : first.cycles) {
    cycle_bits_worst.push_back(c.bits_worst);
    cycle_bits_nominal.push_back(c.bits_nominal);
  }
  std::uint64_t total_frames = 0, total_nominal = 0, total_actual = 0, total_worst = 0;
  for (int k = 0; k < kinds; ++k) {
    total_frames += first.frames[k];
    total_nominal += first.bits_nominal[k];
    total_actual += first.bits_actual[k];
    total_worst += first.bits_worst[k];
  }
  const double seconds = static_cast<double>(first.cycles.size()) * o.cycle_us * 1e-6;

  if (!o.json) {
    const Summary s = summarize(all);
    std::printf("%s: %d steps, %zu cycles of %ld us (%.3f s simulated, bring-up %.0f ms), SYNC %ld ms\n",
                o.plan.c_str(), first.steps_completed, first.cycles.size(), o.cycle_us, seconds,
                first.bring_up_ns * 1e-6, o.sync_ms);
    std::printf("controller per cycle, %d runs: median %.0f ns, p99 %.0f ns, max %.0f ns\n", o.runs, s.median,
                s.p99, s.max);
    std::printf("frames: %llu (%.0f/s); bus load at 1 Mbit/s %.2f %% nominal, %.2f %% worst case\n",
                static_cast<unsigned long long>(total_frames), total_frames / seconds,
                100.0 * total_nominal / (seconds * 1e6), 100.0 * total_worst / (seconds * 1e6));
    return 0;
  }
  std::printf("{\n  \"build\": {\"compiler\": \"%s\", \"release\": %s},\n", compiler(),
              release_build() ? "true" : "false");
  std::printf(
      "  \"settings\": {\"cycle_us\": %ld, \"sync_ms\": %ld, \"heartbeat_ms\": %ld, \"runs\": %d, "
      "\"window_cycles\": %zu, \"clock_overhead_ns\": %lld},\n",
      o.cycle_us, o.sync_ms, o.heartbeat_ms, o.runs, window, static_cast<long long>(clock_overhead_ns()));
  std::printf(
      "  \"run\": {\"steps\": %d, \"axes\": %d, \"cycles\": %zu, \"seconds\": %.9g, \"bring_up_s\": %.9g, "
      "\"plan_duration_s\": %.9g, \"deterministic\": true},\n",
      first.steps_completed, plan.manipulator.axes(), first.cycles.size(), seconds, first.bring_up_ns * 1e-9,
      plan.duration.sum());
  std::printf("  \"controller_ns\": {\n");
  print_summary("all", summarize(all));
  for (int p = 0; p < phase_classes; ++p) print_summary(phase_names[p], summarize(by_phase[p]));
  print_summary("tpdo_cycles", summarize(tpdo_cycles));
  print_summary("quiet_cycles", summarize(quiet_cycles));
  print_summary("per_run_max", summarize(per_run_max), true);
  std::printf("  },\n  \"drives_ns\": {\n");
  print_summary("all", summarize(drives), true);
  std::printf("  },\n  \"frames\": {\n");
  print_summary("sent_per_step", summarize(step_sent));
  print_summary("received_per_step", summarize(step_received));
  print_summary("sent_per_cycle", summarize(sent_per_cycle));
  print_summary("received_per_cycle", summarize(received_per_cycle));
  print_summary("per_window", summarize(window_sums(first.cycles, window, frames)));
  std::printf("    \"step0_sent\": %llu, \"step0_received\": %llu, \"total\": %llu,\n",
              static_cast<unsigned long long>(first.step_sent.front()),
              static_cast<unsigned long long>(first.step_received.front()),
              static_cast<unsigned long long>(total_frames));
  std::printf(
      "    \"host_sent\": %llu, \"host_received\": %llu, \"syncs_skipped\": %llu, \"max_tx_queue\": %zu\n",
      static_cast<unsigned long long>(first.stats.frames_sent),
      static_cast<unsigned long long>(first.stats.frames_received),
      static_cast<unsigned long long>(first.stats.syncs_skipped), first.stats.max_tx_queue);
  std::printf("  },\n  \"kinds\": {\n");
  for (int k = 0; k < kinds; ++k)
    std::printf(
        "    \"%s\": {\"frames\": %llu, \"bits_nominal\": %llu, \"bits_actual\": %llu, \"bits_worst\": "
        "%llu}%s\n",
        kind_names[k], static_cast<unsigned long long>(first.frames[k]),
        static_cast<unsigned long long>(first.bits_nominal[k]),
        static_cast<unsigned long long>(first.bits_actual[k]),
        static_cast<unsigned long long>(first.bits_worst[k]), k + 1 < kinds ? "," : "");
  std::printf("  },\n  \"bits\": {\n");
  std::printf("    \"total_nominal\": %llu, \"total_actual\": %llu, \"total_worst\": %llu,\n",
              static_cast<unsigned long long>(total_nominal), static_cast<unsigned long long>(total_actual),
              static_cast<unsigned long long>(total_worst));
  print_summary("window_nominal", summarize(window_sums(first.cycles, window, nominal)));
  print_summary("window_actual", summarize(window_sums(first.cycles, window, actual)));
  print_summary("window_worst", summarize(window_sums(first.cycles, window, worst)));
  // The same once the steps run (from the first cycle of step 1): the bring-up's SDO burst aside.
  print_summary("steps_window_nominal", summarize(window_sums(steps, window, nominal)));
  print_summary("steps_window_actual", summarize(window_sums(steps, window, actual)));
  print_summary("steps_window_worst", summarize(window_sums(steps, window, worst)));
  print_summary("steps_window_frames", summarize(window_sums(steps, window, frames)));
  print_summary("cycle_nominal", summarize(cycle_bits_nominal));
  print_summary("cycle_worst", summarize(cycle_bits_worst), true);
  std::printf("  },\n  \"busiest\": {\n");
  print_place("window", first.cycles, busiest_window(first.cycles, window, worst), window, o.cycle_us);
  const std::size_t offset = first.cycles.size() - steps.size();
  print_place("steps_window", first.cycles, offset + busiest_window(steps, window, worst), window,
              o.cycle_us);
  print_place("cycle", first.cycles, busiest_window(first.cycles, 1, worst), 1, o.cycle_us);
  print_place("steps_cycle", first.cycles, offset + busiest_window(steps, 1, worst), 1, o.cycle_us, true);
  std::printf("  }\n}\n");
  return 0;
}
