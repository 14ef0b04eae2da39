#include "cli.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/object_dictionary.hpp"
#include "serpentine/canopen/plan_set_points.hpp"
#include "sha256.hpp"
#include "timing.hpp"

namespace serpentine::can {

using canopen::Controller;
using canopen::ControllerConfig;
using canopen::ControllerStatus;
using canopen::Fault;
using canopen::FaultClass;

namespace {

constexpr const char* version_text = "serpentine-can 0.1.0";

constexpr const char* usage_text = R"(usage:
  serpentine-can run PLAN (--bus BUS | --dry-run OUT.log) [--history FILE] [--rt] [--approach]
                 [--steps N] [--cycle-us US] [--sync-ms MS] [--eds NODE=FILE ...]
  serpentine-can retract --history FILE (--bus BUS | --dry-run OUT.log) [--rt] [--cycle-us US] [--sync-ms MS]
  serpentine-can check PLAN

Runs a serpentine motion plan (serpentine-plan 1) on the CiA 402 drives of the arm, in profile
position mode, recording every completed step in an SQLite history that `retract` replays
backwards to the start.

  BUS               socketcan:IFACE (e.g. socketcan:can0), or fd:N, an open socketpair(AF_UNIX,
                    SOCK_SEQPACKET) end carrying 16-byte struct can_frame records
  --dry-run OUT     no bus: simulated drives in this process, simulated time; every frame sent
                    is written to OUT in candump log format
  --history FILE    the SQLite history (`run` creates it if missing, `retract` requires it; `run`
                    refuses one that holds steps beyond the start: retract it first; both refuse
                    a damaged one, checked before moving). One process at a time per file. With
                    --dry-run it is marked dry_run=1 and holds simulated steps: a dry run refuses
                    a history of the arm's steps, and a run or retract on a bus refuses a dry
                    run's history
  --rt              mlockall and SCHED_FIFO (refusals are reported, the run goes on)
  --approach        move to the plan's start first instead of requiring the drives to be there
  --steps N         run steps 0..N-1 only
  --eds NODE=FILE   the EDS / DCF of the drive at NODE (repeatable): only objects it lists are
                    written, optional ones it lacks are skipped, a missing required one refuses;
                    drives without one are probed by SDO
  --cycle-us US     loop period, default 1000 (at most a quarter of --heartbeat-ms)
  --sync-ms MS      SYNC (and TPDO1) period, default 10 (at most --heartbeat-ms)
  --heartbeat-ms MS heartbeat period of the host and of every drive, default 100 (a drive is
                    missing after 2.5 periods; the drives stop after 2.5 periods without ours)
  --sdo-timeout-ms MS, --pdo-timeout-ms MS, --step-margin-ms MS, --tx-deadline-ms MS
                    SDO answer (100), TPDO1 silence and set-point acknowledge (100 or 10 SYNC
                    periods), step deadline beyond duration + tolerance + 10 % (100), ENOBUFS
                    retries (50)

exit codes:
  0 done    1 invalid plan, history or setup    2 usage    3 bus unavailable
  10 heartbeat missing   11 EMCY   12 drive fault   13 following error   14 SDO abort
  15 SDO timeout   16 bus error (bus-off, error passive, closed)   17 TX queue full
  18 unexpected boot-up / NMT state   19 step overrun   20 bring-up failed   21 set-point refused
  22 not at the start (retract: the arm is not on the segment where the history stopped)
  23 TPDO timeout   24 history failure   129 SIGHUP   130 SIGINT   143 SIGTERM
)";

struct Options {
  std::string command, plan, bus, history, dry_run;
  bool rt = false, approach = false;
  long steps = -1, cycle_us = 1000, sync_ms = 10;
  long heartbeat_ms = 100, sdo_timeout_ms = 100, pdo_timeout_ms = -1, step_margin_ms = 100,
       tx_deadline_ms = 50;
  std::vector<std::pair<long, std::string>> eds;  ///< --eds NODE=FILE
};

bool parse_long(const char* text, long lo, long hi, long& out) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0' || v < lo || v > hi) return false;
  out = v;
  return true;
}

int usage_error(const std::string& message) {
  say("%s", message.c_str());
  std::fputs("run 'serpentine-can --help' for usage\n", stderr);
  return exit_code::usage;
}

// Parses argv into `o`; returns -1 when the command should run, else the exit code.
int parse(int argc, char** argv, Options& o) {
  if (argc < 2) return usage_error("expected a command: run, retract or check");
  const std::string first = argv[1];
  if (first == "--help" || first == "-h" || first == "help") {
    std::fputs(usage_text, stdout);
    return exit_code::ok;
  }
  if (first == "--version") {
    std::puts(version_text);
    return exit_code::ok;
  }
  if (first != "run" && first != "retract" && first != "check")
    return usage_error("unknown command '" + first + "' (expected run, retract or check)");
  o.command = first;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) return nullptr;
      (void)name;
      return argv[++i];
    };
    if (arg == "--help" || arg == "-h") {
      std::fputs(usage_text, stdout);
      return exit_code::ok;
    } else if (arg == "--rt") {
      o.rt = true;
    } else if (arg == "--approach") {
      o.approach = true;
    } else if (arg == "--bus" || arg == "--history" || arg == "--dry-run" || arg == "--steps" ||
               arg == "--cycle-us" || arg == "--sync-ms" || arg == "--heartbeat-ms" ||
               arg == "--sdo-timeout-ms" || arg == "--pdo-timeout-ms" || arg == "--step-margin-ms" ||
               arg == "--tx-deadline-ms" || arg == "--eds") {
      const char* v = value(arg.c_str());
      if (!v) return usage_error(arg + ": expected a value");
      if (arg == "--eds") {
        const std::string text = v;
        const std::size_t eq = text.find('=');
        long node = 0;
        if (eq == std::string::npos || eq + 1 == text.size())
          return usage_error("--eds " + text + ": expected NODE=FILE (e.g. 5=drive.eds)");
        if (!parse_long(text.substr(0, eq).c_str(), 1, 127, node))
          return usage_error("--eds " + text + ": NODE: expected a node id 1..127");
        o.eds.emplace_back(node, text.substr(eq + 1));
        continue;
      }
      if (arg == "--bus") o.bus = v;
      if (arg == "--history") o.history = v;
      if (arg == "--dry-run") o.dry_run = v;
      if (arg == "--steps" && !parse_long(v, 1, 100'000'000, o.steps))
        return usage_error("--steps " + std::string(v) + ": expected a whole number >= 1");
      if (arg == "--cycle-us" && !parse_long(v, 100, 100'000, o.cycle_us))
        return usage_error("--cycle-us " + std::string(v) + ": expected 100 .. 100000");
      if (arg == "--sync-ms" && !parse_long(v, 1, 1000, o.sync_ms))
        return usage_error("--sync-ms " + std::string(v) + ": expected 1 .. 1000");
      const struct {
        const char* name;
        long* value;
        long lo, hi;
      } timings[] = {{"--heartbeat-ms", &o.heartbeat_ms, 10, 10'000},
                     {"--sdo-timeout-ms", &o.sdo_timeout_ms, 1, 60'000},
                     {"--pdo-timeout-ms", &o.pdo_timeout_ms, 2, 60'000},
                     {"--step-margin-ms", &o.step_margin_ms, 0, 600'000},
                     {"--tx-deadline-ms", &o.tx_deadline_ms, 1, 60'000}};
      for (const auto& t : timings)
        if (arg == t.name && !parse_long(v, t.lo, t.hi, *t.value))
          return usage_error(arg + " " + v + ": expected " + std::to_string(t.lo) + " .. " +
                             std::to_string(t.hi));
    } else if (!arg.empty() && arg[0] == '-') {
      return usage_error("unknown option '" + arg + "'");
    } else if (o.plan.empty() && o.command != "retract") {
      o.plan = arg;
    } else {
      return usage_error("unexpected argument '" + arg + "'");
    }
  }
  if (o.command != "retract" && o.plan.empty()) return usage_error(o.command + ": expected a PLAN file");
  if (o.command == "retract" && o.history.empty()) return usage_error("retract: expected --history FILE");
  if (o.command != "check") {
    if (o.bus.empty() == o.dry_run.empty())
      return usage_error(o.command + ": expected exactly one of --bus BUS and --dry-run OUT.log");
    if (o.sync_ms * 1000 < o.cycle_us) return usage_error("--sync-ms: expected at least one loop cycle");
    if (o.cycle_us * 4 > o.heartbeat_ms * 1000)
      return usage_error("--cycle-us " + std::to_string(o.cycle_us) +
                         " is more than a quarter of --heartbeat-ms " + std::to_string(o.heartbeat_ms) +
                         " (" + std::to_string(o.heartbeat_ms * 250) +
                         " us): the loop would be too slow to keep the heartbeat");
    if (o.sync_ms > o.heartbeat_ms)
      return usage_error("--sync-ms " + std::to_string(o.sync_ms) + " is more than --heartbeat-ms " +
                         std::to_string(o.heartbeat_ms) +
                         ": position feedback would be slower than the heartbeat");
  } else if (!o.bus.empty() || !o.history.empty() || !o.dry_run.empty() || o.rt || o.approach) {
    return usage_error("check: takes only a PLAN file");
  }
  if (o.command == "retract" && (o.approach || o.steps > 0))
    return usage_error("retract: --approach and --steps belong to run");
  return -1;
}

bool read_file(const std::string& path, std::string& text, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot open '" + path + "': " + std::strerror(errno);
    return false;
  }
  std::ostringstream out;
  out << in.rdbuf();
  text = out.str();
  return true;
}

// The plan's text and its validated contents; prints why not.
bool load_plan(const std::string& path, std::string& text, Plan& plan) {
  std::string error;
  if (!read_file(path, text, error)) {
    say("%s", error.c_str());
    return false;
  }
  std::istringstream in(text);
  const PlanError e = read_plan(in, plan);
  if (!e.ok()) {
    say("%s: %s", path.c_str(), e.what().c_str());
    return false;
  }
  return true;
}

// The drive setups of the --eds options into `c`; prints why not.
bool load_drives(const Options& o, ControllerConfig& c) {
  for (const auto& [node, path] : o.eds) {
    std::string text, error;
    if (!read_file(path, text, error)) {
      say("--eds %ld=%s: %s", node, path.c_str(), error.c_str());
      return false;
    }
    canopen::DriveSetup setup;
    setup.node = static_cast<std::uint8_t>(node);
    try {
      setup.objects = canopen::parse_eds(text, path);
    } catch (const std::invalid_argument& e) {
      say("--eds: %s", e.what());
      return false;
    }
    c.drives.push_back(std::move(setup));
  }
  return true;
}

ControllerConfig controller_config(const Options& o) {
  ControllerConfig c = controller_timing(
      {o.sync_ms, o.heartbeat_ms, o.sdo_timeout_ms, o.pdo_timeout_ms, o.step_margin_ms, o.tx_deadline_ms});
  c.approach_start = o.approach;
  c.last_step = o.steps > 0 ? static_cast<int>(o.steps - 1) : -1;
  return c;
}

std::string fault_words(const Fault& f) {
  char text[512];
  canopen::describe_fault(f, text, sizeof text);
  return text;
}

// What the run came to, on stderr; returns the exit code.
int report_end(const Controller& controller, const LoopReport& report, const LoopObserver& observer,
               bool virtual_time, History* history, const RetractEnvelope* envelope, const char* what) {
  const double elapsed = report.elapsed_ns * 1e-9;
  const canopen::ControllerStats& st = controller.stats();
  const std::size_t steps = observer.sent().size();
  std::uint64_t step_sent = 0, step_received = 0, max_sent = 0;
  for (std::size_t i = 1; i < steps; ++i) {  // step 0 includes the bring-up
    step_sent += observer.sent()[i];
    step_received += observer.received()[i];
    max_sent = std::max(max_sent, observer.sent()[i]);
  }
  const double per_step_sent = steps > 1 ? static_cast<double>(step_sent) / (steps - 1) : 0.0;
  const double per_step_received = steps > 1 ? static_cast<double>(step_received) / (steps - 1) : 0.0;
  const double bring_up =
      controller.enabled_ns() >= 0 ? (controller.enabled_ns() - controller.start_ns()) * 1e-6 : -1.0;
  if (virtual_time)
    say("%s: %.3f s simulated, %llu cycles; bring-up %.0f ms", what, elapsed,
        static_cast<unsigned long long>(report.cycles), bring_up);
  else
    say("%s: %.3f s, %llu cycles, %llu overruns, cycle work max %.0f us mean %.1f us, wake-up latency max "
        "%.0f us "
        "mean %.1f us; bring-up %.0f ms",
        what, elapsed, static_cast<unsigned long long>(report.cycles),
        static_cast<unsigned long long>(report.overruns), report.max_work_ns * 1e-3,
        report.cycles ? report.total_work_ns * 1e-3 / report.cycles : 0.0, report.max_latency_ns * 1e-3,
        report.cycles > 1 ? report.total_latency_ns * 1e-3 / (report.cycles - 1) : 0.0, bring_up);
  say("frames: sent %llu (SYNC %llu, RPDO %llu, SDO %llu, NMT %llu, heartbeat %llu), received %llu; per step "
      "after the start: %.1f sent (max %llu), %.1f received; ENOBUFS retries %llu",
      static_cast<unsigned long long>(st.frames_sent), static_cast<unsigned long long>(st.syncs_sent),
      static_cast<unsigned long long>(st.rpdos_sent), static_cast<unsigned long long>(st.sdo_requests_sent),
      static_cast<unsigned long long>(st.nmt_sent), static_cast<unsigned long long>(st.heartbeats_sent),
      static_cast<unsigned long long>(st.frames_received), per_step_sent,
      static_cast<unsigned long long>(max_sent), per_step_received,
      static_cast<unsigned long long>(st.tx_blocked));
  int code = exit_code::ok;
  if (report.status == ControllerStatus::completed) {
    say("%s completed: steps 0..%d done", what, controller.completed_step());
    if (history) history->log_event("end", controller.completed_step(), "completed");
  } else {
    Fault f = controller.fault();
    std::string words = fault_words(f);
    code = fault_exit_code(f, report.stop_signal);
    if (report.start_refused && envelope) {  // our check, not the controller's: no axis was moved
      f.kind = FaultClass::start_mismatch;
      words = std::string(what) + " refused before moving: " + envelope->refusal();
      code = fault_exit_code(f, 0);
    }
    say("FAULT (%s): %s", canopen::fault_class_name(f.kind), words.c_str());
    say("reaction: %s; %d of %d axes confirmed standing still%s; during %s of step %d",
        canopen::reaction_name(f.reaction), controller.axes_standing_still(), controller.axes(),
        f.reaction == canopen::Reaction::none || controller.standstill_confirmed()
            ? ""
            : " (the drives' heartbeat "
              "consumers stop the rest)",
        canopen::phase_name(f.phase), f.step);
    say("last step completed: %d; exit %d", controller.completed_step(), code);
    if (history)
      history->log_event("fault", f.step, std::string(canopen::fault_class_name(f.kind)) + ": " + words);
  }
  return code;
}

struct Session {
  std::unique_ptr<canopen::DriveNetwork> network;
  std::unique_ptr<Bus> bus;
  FrameLog log;
};

// The bus of a command: the real one, or the in-process drives at `positions`.
int open_session(const Options& o, const Plan& plan, const std::vector<std::int64_t>& positions, Session& s) {
  std::string error;
  if (!o.dry_run.empty()) {
    s.network = std::make_unique<canopen::DriveNetwork>(simulated_drives(plan, positions));
    s.bus = std::make_unique<SimulatedBus>(*s.network);
    if (!s.log.open(o.dry_run, error)) {
      say("%s", error.c_str());
      return exit_code::error;
    }
    return -1;
  }
  bool unavailable = false;
  s.bus = open_bus(o.bus, error, unavailable);
  if (!s.bus) {
    say("%s", error.c_str());
    return unavailable ? exit_code::bus_unavailable : exit_code::usage;
  }
  return -1;
}

int execute(const Options& o, const Plan& plan, const ControllerConfig& config, Session& session,
            StepRecorder& recorder, HistoryWriter* writer, History* history, const char* what,
            RetractEnvelope* envelope = nullptr) {
  LoopObserver observer(recorder, plan.steps() + 1);
  std::unique_ptr<Controller> controller;
  try {
    controller = std::make_unique<Controller>(canopen::set_point_table(plan), config, &observer);
  } catch (const std::exception& e) {
    say("%s", e.what());
    return exit_code::error;
  }
  observer.attach(*controller);
  LoopOptions options;
  options.cycle_ns = o.cycle_us * 1000;
  options.virtual_time = !o.dry_run.empty();
  options.log = o.dry_run.empty() ? nullptr : &session.log;
  options.start_check = envelope;
  if (writer) writer->start();  // before --rt: the writer keeps the normal scheduler
  MessageDrain drain;           // the loop's lines to stderr, never blocking the loop
  drain.start();
  install_stop_handlers();
  if (o.rt) say("real time: %s", enable_realtime(80).c_str());
  say("%s on %s: steps 0..%d (step 0: the start), %d axes (nodes %d..%d), cycle %ld us, SYNC every %ld ms%s",
      what, session.bus->description(), controller->last_step(), plan.manipulator.axes(),
      plan.manipulator.node_id.minCoeff(), plan.manipulator.node_id.maxCoeff(), o.cycle_us, o.sync_ms,
      options.virtual_time ? ", simulated time" : "");
  Loop loop(*controller, *session.bus, recorder, options);
  const LoopReport report = loop.run();
  drain.finish();
  if (writer) writer->finish();
  std::string error;
  if (!session.log.close(error)) say("%s", error.c_str());
  if (options.log)
    say("dry run: %llu frames written to %s", static_cast<unsigned long long>(session.log.frames()),
        o.dry_run.c_str());
  return report_end(*controller, report, observer, options.virtual_time, history, envelope, what);
}

// A dry run writes simulated steps (meta dry_run = 1): it must not write into, or delete from, a
// history of the arm's real steps, and a run on a bus must not take simulated steps for the
// arm's. -1 when the history fits the command, else the exit code (said why).
int check_dry_run(const Options& o, History& history, const std::vector<int>& recorded) {
  if (recorded.empty()) return -1;  // nothing recorded: begin_run rewrites the meta
  const bool simulated = history.dry_run();
  if (!o.dry_run.empty() && !simulated) {
    say("history '%s' records the arm's real steps %d..%d: a dry run does not write into it (its steps "
        "would be simulated); dry-run without --history or with another history file",
        o.history.c_str(), recorded.front(), recorded.back());
    return exit_code::error;
  }
  if (o.dry_run.empty() && simulated) {
    say("history '%s' was written by a dry run (dry_run=1): its steps %d..%d are simulated, not where the "
        "arm is; refusing to %s on a bus with it (use another history file)",
        o.history.c_str(), recorded.front(), recorded.back(), o.command.c_str());
    return exit_code::error;
  }
  return -1;
}

int command_check(const Options& o) {
  std::string text;
  Plan plan;
  if (!load_plan(o.plan, text, plan)) return exit_code::error;
  const Manipulator& m = plan.manipulator;
  double total = 0, longest = 0;
  int longest_step = 0;
  for (int s = 0; s < plan.steps(); ++s) {
    total += plan.duration[s];
    if (plan.duration[s] > longest) longest = plan.duration[s], longest_step = s;
  }
  std::printf("plan          %s\n", o.plan.c_str());
  std::printf("sha256        %s\n", sha256_hex(text).c_str());
  std::printf("format        %s %d: valid\n", plan_format_name, plan_format_version);
  std::printf("manipulator   %d sections, %d axes, node ids", m.sections(), m.axes());
  for (int a = 0; a < m.axes(); ++a) std::printf(" %d", m.node_id[a]);
  std::printf("\nsteps         %d (step 0 = the start), motion %.3f s, longest step %d (%.6f s)\n",
              plan.steps(), total, longest_step, longest);
  std::printf("end tolerance %.6f s\n", plan.limits.end_tolerance);
  std::printf("%4s %5s %12s %12s %12s %12s %9s %9s\n", "axis", "node", "min target", "max target",
              "min limit", "max limit", "v used %", "a used %");
  for (int a = 0; a < m.axes(); ++a) {
    const auto column = plan.target.col(a);
    const double v = 100.0 * plan.velocity.col(a).maxCoeff() / plan.limits.max_velocity[a];
    const double acc = 100.0 * plan.acceleration.col(a).maxCoeff() / plan.limits.max_acceleration[a];
    std::printf("%4d %5d %12lld %12lld %12lld %12lld %9.1f %9.1f\n", a, m.node_id[a],
                static_cast<long long>(column.minCoeff()), static_cast<long long>(column.maxCoeff()),
                static_cast<long long>(plan.limits.min_position[a]),
                static_cast<long long>(plan.limits.max_position[a]), v, acc);
  }
  return exit_code::ok;
}

int command_run(const Options& o) {
  std::string text;
  Plan plan;
  if (!load_plan(o.plan, text, plan)) return exit_code::error;
  ControllerConfig config = controller_config(o);
  if (!load_drives(o, config)) return exit_code::error;
  std::unique_ptr<History> history;
  std::string error;
  if (!o.history.empty()) {
    history = History::open(o.history, error);
    if (!history) {
      say("%s", error.c_str());
      return exit_code::error;
    }
    std::vector<int> recorded;
    if (!history->steps(recorded, error)) {
      say("history '%s': %s", o.history.c_str(), error.c_str());
      return exit_code::error;
    }
    if (const int code = check_dry_run(o, *history, recorded); code >= 0) return code;
    if (!recorded.empty() && recorded.back() > 0) {
      say("history '%s' holds steps %d..%d of plan %s (sha256 %.12s): the arm is not at a start; "
          "retract it first (serpentine-can retract --history %s --bus ...) or use another history file",
          o.history.c_str(), recorded.front(), recorded.back(),
          excerpt(history->meta("plan_path"), 60).c_str(), excerpt(history->meta("plan_sha256"), 60).c_str(),
          o.history.c_str());
      return exit_code::error;
    }
    const std::string sha = sha256_hex(text);
    const bool at_start = !recorded.empty();  // step 0 only
    if (at_start && history->meta("plan_sha256") != sha) {
      say("history '%s' holds the start of another plan (%s, sha256 %.12s): use another history file for %s",
          o.history.c_str(), excerpt(history->meta("plan_path"), 60).c_str(),
          excerpt(history->meta("plan_sha256"), 60).c_str(), o.plan.c_str());
      return exit_code::error;
    }
    if (!history->begin_run(plan, o.plan, text, sha, at_start, !o.dry_run.empty(), error)) {
      say("%s", error.c_str());
      return exit_code::error;
    }
    history->log_event("run", -1, "plan " + o.plan + " on " + (o.dry_run.empty() ? o.bus : "dry run"));
  }
  std::vector<std::int64_t> start(static_cast<std::size_t>(plan.manipulator.axes()));
  for (int a = 0; a < plan.manipulator.axes(); ++a) start[static_cast<std::size_t>(a)] = plan.target(0, a);
  Session session;
  if (const int code = open_session(o, plan, start, session); code >= 0) return code;
  if (!history) {
    ImmediateRecorder recorder;
    return execute(o, plan, config, session, recorder, nullptr, nullptr, "run");
  }
  std::vector<HistoryWriter::Action> actions(static_cast<std::size_t>(plan.steps()));
  for (int s = 0; s < plan.steps(); ++s) actions[static_cast<std::size_t>(s)] = {s, -1, s};
  HistoryWriter writer(*history, plan, actions, monotonic_ns());
  return execute(o, plan, config, session, writer, &writer, history.get(), "run");
}

int command_retract(const Options& o) {
  std::string error;
  std::unique_ptr<History> history = History::open(o.history, error, /*create=*/false);
  if (!history) {
    say("%s", error.c_str());
    return exit_code::error;
  }
  const std::string text = history->meta("plan_text");
  if (text.empty()) {
    say("history '%s' holds no plan (was it written by serpentine-can run?)", o.history.c_str());
    return exit_code::error;
  }
  if (sha256_hex(text) != history->meta("plan_sha256")) {
    say("history '%s': the stored plan does not match its sha256: refusing to move", o.history.c_str());
    return exit_code::error;
  }
  Plan plan;
  std::istringstream in(text);
  if (const PlanError e = read_plan(in, plan); !e.ok()) {
    say("history '%s': its plan is invalid: %s", o.history.c_str(), e.what().c_str());
    return exit_code::error;
  }
  std::vector<HistoryRow> rows;
  if (!history->rows(rows, error)) {
    say("history '%s': %s", o.history.c_str(), error.c_str());
    return exit_code::error;
  }
  if (rows.empty()) {
    say("history '%s' is empty: no step was completed, nothing to retract", o.history.c_str());
    return exit_code::ok;
  }
  std::vector<int> recorded;
  for (const HistoryRow& row : rows) recorded.push_back(row.step);
  if (const int code = check_dry_run(o, *history, recorded); code >= 0) return code;
  Plan legs;
  std::vector<HistoryWriter::Action> actions;
  if (!build_retract_plan(plan, rows, legs, actions, error)) {
    say("history '%s': %s", o.history.c_str(), error.c_str());
    return exit_code::error;
  }
  say("retract: the history holds steps %d..%d (%zu rows) of %s", rows.front().step, rows.back().step,
      rows.size(), excerpt(history->meta("plan_path"), 60).c_str());
  ControllerConfig config = controller_config(o);
  if (!load_drives(o, config)) return exit_code::error;
  config.approach_start = true;  // to the last recorded step, from the segment it stopped on:
  RetractEnvelope envelope(plan, rows.back().step, std::max(config.start_window, config.target_window));
  history->log_event("retract", rows.back().step, "from step " + std::to_string(rows.back().step));
  Session session;
  if (const int code = open_session(o, legs, rows.back().targets, session); code >= 0) return code;
  HistoryWriter writer(*history, legs, actions, monotonic_ns());
  return execute(o, legs, config, session, writer, &writer, history.get(), "retract", &envelope);
}

}  // namespace

int fault_exit_code(const Fault& fault, int signal) noexcept {
  if (fault.kind == FaultClass::none) return exit_code::ok;
  if (fault.kind == FaultClass::operator_stop) return 128 + (signal > 0 ? signal : SIGTERM);
  return 9 + static_cast<int>(fault.kind);  // heartbeat_missing (1) -> 10, ..., history (15) -> 24
}

std::vector<canopen::DriveConfig> simulated_drives(const Plan& plan,
                                                   const std::vector<std::int64_t>& positions) {
  std::vector<canopen::DriveConfig> configs;
  for (int a = 0; a < plan.manipulator.axes(); ++a) {
    canopen::DriveConfig c;
    c.node_id = static_cast<std::uint8_t>(plan.manipulator.node_id[a]);
    c.initial_position = static_cast<std::int32_t>(positions[static_cast<std::size_t>(a)]);
    configs.push_back(c);
  }
  return configs;
}

bool build_retract_plan(const Plan& plan, const std::vector<HistoryRow>& rows, Plan& out,
                        std::vector<HistoryWriter::Action>& actions, std::string& error) {
  const int axes = plan.manipulator.axes();
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (rows[i].step != static_cast<int>(i)) {
      error = "step " + std::to_string(i) + " is missing from the history (its rows go " +
              (i ? "0.." + std::to_string(i - 1) + ", then " : "") + std::to_string(rows[i].step) +
              "): the way back is not known; refusing to move";
      return false;
    }
  for (const HistoryRow& row : rows) {
    if (row.step < 0 || row.step >= plan.steps()) {
      error = "row for step " + std::to_string(row.step) + " lies outside the plan's steps 0.." +
              std::to_string(plan.steps() - 1);
      return false;
    }
    if (static_cast<int>(row.targets.size()) != axes) {
      error = "row for step " + std::to_string(row.step) + " has " + std::to_string(row.targets.size()) +
              " axes, the plan " + std::to_string(axes);
      return false;
    }
    for (int a = 0; a < axes; ++a)
      if (row.targets[static_cast<std::size_t>(a)] != plan.target(row.step, a)) {
        error = "row for step " + std::to_string(row.step) + ", axis " + std::to_string(a) + ": target " +
                std::to_string(row.targets[static_cast<std::size_t>(a)]) + " differs from the plan's " +
                std::to_string(plan.target(row.step, a));
        return false;
      }
  }
  const int m = static_cast<int>(rows.size()) - 1, legs = m + 1;
  out = Plan{};
  out.manipulator_entries = plan.manipulator_entries;
  out.manipulator = plan.manipulator;
  out.cable_max_velocity = plan.cable_max_velocity;
  out.cable_max_acceleration = plan.cable_max_acceleration;
  out.feed_max_velocity = plan.feed_max_velocity;
  out.feed_max_acceleration = plan.feed_max_acceleration;
  out.limits = plan.limits;
  out.duration = Eigen::VectorXd::Zero(legs);
  out.target.resize(legs, axes);
  out.velocity = CountMatrix::Zero(legs, axes);
  out.acceleration = CountMatrix::Zero(legs, axes);
  out.base.resize(legs);
  out.angles.resize(legs, plan.angles.cols());
  actions.assign(static_cast<std::size_t>(legs), {});
  Counts from(axes), to(axes), v(axes), acc(axes);
  for (int i = 0; i < legs; ++i) {
    const HistoryRow& row = rows[static_cast<std::size_t>(m - i)];
    for (int a = 0; a < axes; ++a) out.target(i, a) = row.targets[static_cast<std::size_t>(a)];
    out.base[i] = plan.base[row.step];
    out.angles.row(i) = plan.angles.row(row.step);
    actions[static_cast<std::size_t>(i)].at_step = row.step;
    if (i == 0) continue;  // the approach: profiles from the actual positions, at run time
    actions[static_cast<std::size_t>(i)].delete_step = rows[static_cast<std::size_t>(m - i + 1)].step;
    from = out.target.row(i - 1).transpose();
    to = out.target.row(i).transpose();
    const MotionResult r = synchronize(plan.limits, from, to, v, acc);
    out.duration[i] = r.duration;
    out.velocity.row(i) = v.transpose();
    out.acceleration.row(i) = acc.transpose();
  }
  return true;
}

RetractEnvelope::RetractEnvelope(const Plan& plan, int last_step, std::int64_t window)
    : first_step_(std::max(last_step - 1, 0)),
      last_step_(last_step),
      next_step_(std::min(last_step + 1, plan.steps() - 1)),
      window_(window) {
  for (int a = 0; a < plan.manipulator.axes(); ++a) {
    std::int64_t lo = plan.target(last_step_, a), hi = lo;
    for (const int k : {first_step_, next_step_}) {
      lo = std::min<std::int64_t>(lo, plan.target(k, a));
      hi = std::max<std::int64_t>(hi, plan.target(k, a));
    }
    low_.push_back(lo - window);
    high_.push_back(hi + window);
  }
}

bool RetractEnvelope::accept(const Controller& controller) noexcept {
  int outside = 0, first = -1;
  for (int a = 0; a < controller.axes() && a < static_cast<int>(low_.size()); ++a) {
    const std::int64_t p = controller.position(a);
    if (p < low_[static_cast<std::size_t>(a)] || p > high_[static_cast<std::size_t>(a)]) {
      if (first < 0) first = a;
      ++outside;
    }
  }
  if (first < 0) return true;
  const auto f = static_cast<std::size_t>(first);
  char more[48] = "";
  if (outside > 1) std::snprintf(more, sizeof more, " (and %d more axes)", outside - 1);
  std::snprintf(refusal_, sizeof refusal_,
                "axis %d (node %d) is at %lld counts, outside the allowed window %lld..%lld (its targets "
                "in steps %d..%d around step %d, the last in the history, +-%lld counts)%s; the arm is not "
                "where the history says it stopped, and the way back from there would not follow the path",
                first, controller.node(first), static_cast<long long>(controller.position(first)),
                static_cast<long long>(low_[f]), static_cast<long long>(high_[f]), first_step_, next_step_,
                last_step_, static_cast<long long>(window_), more);
  return false;
}

int serpentine_can_main(int argc, char** argv) {
  ignore_sigpipe();
  Options o;
  if (const int code = parse(argc, argv, o); code >= 0) return code;
  try {
    if (o.command == "check") return command_check(o);
    if (o.command == "run") return command_run(o);
    return command_retract(o);
  } catch (const std::exception& e) {  // setup only: the loop throws nothing
    say("%s", e.what());
    return exit_code::error;
  }
}

}  // namespace serpentine::can
