// serpentine-can run and retract: a plan, or the history's steps backwards, on the drives of a
// bus (or simulated ones with --dry-run), every completed step committed to the history.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <optional>
#include <sstream>

#include "cli.hpp"
#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/object_dictionary.hpp"
#include "serpentine/canopen/plan_set_points.hpp"
#include "sha256.hpp"
#include "teleop_history.hpp"
#include "timing.hpp"

namespace serpentine::can {

using canopen::Controller;
using canopen::ControllerConfig;
using canopen::ControllerStatus;
using canopen::Fault;
using canopen::FaultClass;

namespace {

struct Options {
  std::string command, plan, bus, history, dry_run, motion;  // motion empty: the plan's
  bool rt = false, approach = false;
  long steps = -1, cycle_us = 1000, sync_ms = 10;
  long heartbeat_ms = 100, sdo_timeout_ms = 100, pdo_timeout_ms = -1, step_margin_ms = 100,
       tx_deadline_ms = 50;
  std::vector<std::string> eds_options;           ///< --eds NODE=FILE as given
  std::vector<std::pair<long, std::string>> eds;  ///< and split
};

// The options both commands take: where the drives are, the history, the timing.
void add_bus_options(CLI::App& c, Options& o) {
  c.add_option("--bus", o.bus,
               "socketcan:IFACE (e.g. socketcan:can0), or fd:N, an open socketpair(AF_UNIX, "
               "SOCK_SEQPACKET) end carrying 16-byte struct can_frame records")
      ->type_name("BUS");
  c.add_option("--dry-run", o.dry_run,
               "no bus; simulated drives in this process, simulated time; every frame sent is "
               "written to OUT.log in candump log format")
      ->type_name("OUT.log")
      ->excludes("--bus");
  c.add_flag("--rt", o.rt, "mlockall and SCHED_FIFO (refusals are reported, the run goes on)");
  c.add_option("--eds", o.eds_options,
               "the EDS / DCF of the drive at NODE (repeatable): only objects it lists are "
               "written, optional ones it lacks are skipped, a missing required one refuses; drives "
               "without one are probed by SDO")
      ->type_name("NODE=FILE");
  c.add_option("--cycle-us", o.cycle_us, "loop period, default 1000 (at most a quarter of --heartbeat-ms)")
      ->type_name("US")
      ->check(whole_number(100, 100'000));
  c.add_option("--sync-ms", o.sync_ms, "SYNC (and TPDO1) period, default 10 (at most --heartbeat-ms)")
      ->type_name("MS")
      ->check(whole_number(1, 1000));
  c.add_option("--heartbeat-ms", o.heartbeat_ms,
               "heartbeat period of the host and of every drive, default 100 (a drive is missing after "
               "2.5 periods; the drives stop after 2.5 periods without ours)")
      ->type_name("MS")
      ->check(whole_number(10, 10'000));
  c.add_option("--sdo-timeout-ms", o.sdo_timeout_ms, "SDO answer, default 100")
      ->type_name("MS")
      ->check(whole_number(1, 60'000));
  c.add_option("--pdo-timeout-ms", o.pdo_timeout_ms,
               "TPDO1 silence and set-point acknowledge, default 100 or 10 SYNC periods")
      ->type_name("MS")
      ->check(whole_number(2, 60'000));
  c.add_option("--step-margin-ms", o.step_margin_ms,
               "step deadline beyond duration + tolerance + 10 %, default 100")
      ->type_name("MS")
      ->check(whole_number(0, 600'000));
  c.add_option("--tx-deadline-ms", o.tx_deadline_ms, "ENOBUFS retries, default 50")
      ->type_name("MS")
      ->check(whole_number(1, 60'000));
}

// What CLI11 cannot say per option: the options that must fit together.
void check_options(Options& o) {
  for (const std::string& text : o.eds_options) {
    const std::size_t eq = text.find('=');
    char* end = nullptr;
    const long node = eq == std::string::npos ? 0 : std::strtol(text.c_str(), &end, 10);
    if (eq == std::string::npos || eq + 1 == text.size())
      throw UsageError("--eds " + text + ": expected NODE=FILE (e.g. 5=drive.eds)");
    if (eq == 0 || end != text.c_str() + eq || node < 1 || node > 127)
      throw UsageError("--eds " + text + ": NODE: expected a node id 1..127");
    o.eds.emplace_back(node, text.substr(eq + 1));
  }
  if (o.bus.empty() == o.dry_run.empty())
    throw UsageError(o.command + ": expected exactly one of --bus BUS and --dry-run OUT.log");
  if (o.sync_ms * 1000 < o.cycle_us) throw UsageError("--sync-ms: expected at least one loop cycle");
  if (o.cycle_us * 4 > o.heartbeat_ms * 1000)
    throw UsageError("--cycle-us " + std::to_string(o.cycle_us) +
                     " is more than a quarter of --heartbeat-ms " + std::to_string(o.heartbeat_ms) + " (" +
                     std::to_string(o.heartbeat_ms * 250) +
                     " us): the loop would be too slow to keep the heartbeat");
  if (o.sync_ms > o.heartbeat_ms)
    throw UsageError("--sync-ms " + std::to_string(o.sync_ms) + " is more than --heartbeat-ms " +
                     std::to_string(o.heartbeat_ms) +
                     ": position feedback would be slower than the heartbeat");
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

// `plan`: the run's, whose motion line is the default of --motion (retract moves stop-and-go).
ControllerConfig controller_config(const Options& o, const Plan* plan = nullptr) {
  ControllerConfig c = controller_timing(
      {o.sync_ms, o.heartbeat_ms, o.sdo_timeout_ms, o.pdo_timeout_ms, o.step_margin_ms, o.tx_deadline_ms});
  c.approach_start = o.approach;
  c.last_step = o.steps > 0 ? static_cast<int>(o.steps - 1) : -1;
  const bool continuous =
      o.motion.empty() ? plan && plan->motion == PlanMotion::continuous : o.motion == "continuous";
  if (o.command == "run" && continuous) c.motion = canopen::MotionMode::continuous;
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
  say("%s on %s: steps 0..%d (step 0: the start), %d axes (nodes %d..%d), cycle %ld us, SYNC every %ld "
      "ms%s%s",
      what, session.bus->description(), controller->last_step(), plan.manipulator.axes(),
      plan.manipulator.node_id.minCoeff(), plan.manipulator.node_id.maxCoeff(), o.cycle_us, o.sync_ms,
      options.virtual_time ? ", simulated time" : "",
      config.motion == canopen::MotionMode::continuous ? ", continuous (CSP if every drive has it)" : "");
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

int command_run(const Options& o) {
  std::string text;
  Plan plan;
  if (!load_plan(o.plan, text, plan)) return exit_code::error;
  ControllerConfig config = controller_config(o, &plan);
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
    const std::string sha = sha256_hex(text);  // as begin_run records it
    const bool at_start = !recorded.empty();   // step 0 only
    if (at_start && history->meta("plan_sha256") != sha) {
      say("history '%s' holds the start of another plan (%s, sha256 %.12s): use another history file for %s",
          o.history.c_str(), excerpt(history->meta("plan_path"), 60).c_str(),
          excerpt(history->meta("plan_sha256"), 60).c_str(), o.plan.c_str());
      return exit_code::error;
    }
    if (!history->begin_run(plan, o.plan, text, at_start, !o.dry_run.empty(), error)) {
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
  if (history->meta("session") == "teleop") {  // a manual session's: its rows are the steps
    Plan flown;
    if (!teleop_rows_plan(plan, rows, flown, error)) {
      say("history '%s': %s", o.history.c_str(), error.c_str());
      return exit_code::error;
    }
    plan = std::move(flown);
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
  if (history->meta("session") == "teleop") envelope.widen(teleop_reach(history->meta("teleop_reach")));
  history->log_event("retract", rows.back().step, "from step " + std::to_string(rows.back().step));
  Session session;
  if (const int code = open_session(o, legs, rows.back().targets, session); code >= 0) return code;
  HistoryWriter writer(*history, legs, actions, monotonic_ns());
  return execute(o, legs, config, session, writer, &writer, history.get(), "retract", &envelope);
}

}  // namespace

void add_run_commands(CLI::App& app, Command& chosen) {
  auto o = std::make_shared<Options>();
  CLI::App* run = app.add_subcommand(
      "run", "run PLAN on the drives, recording every completed step in the history (--history)");
  run->add_option("PLAN", o->plan, "the plan file (serpentine-plan 1 or 2)")->type_name("")->required();
  run->add_option("--history", o->history,
                  "the SQLite history (created if missing; one that holds steps beyond the start is "
                  "refused: retract it first; a damaged one is refused before moving). One process at a "
                  "time per file. With --dry-run it is marked dry_run=1 and holds simulated steps: a dry "
                  "run refuses a history of the arm's steps, and a run on a bus refuses a dry run's")
      ->type_name("FILE");
  run->add_flag("--approach", o->approach,
                "move to the plan's start first instead of requiring the drives to be there");
  run->add_option("--steps", o->steps, "run steps 0..N-1 only")
      ->type_name("N")
      ->check(whole_number(1, 100'000'000));
  run->add_option("--motion", o->motion,
                  "how the steps are run (default: the plan's motion line): profile: stop-and-go, one "
                  "profile position move per step; continuous: set-points streamed every SYNC in cyclic "
                  "synchronous position through the steps without stopping (if any drive lacks CSP, 0x6502 "
                  "bit 7, the whole run is profile position and says so)")
      ->type_name("MODE")
      ->check(CLI::IsMember({"profile", "continuous"}));
  add_bus_options(*run, *o);
  CLI::App* retract = app.add_subcommand(
      "retract", "move the arm back through the history's steps to the start, deleting each row left");
  retract
      ->add_option("--history", o->history,
                   "the history of the run to undo (never created; a dry run's is refused on a bus)")
      ->type_name("FILE")
      ->required();
  add_bus_options(*retract, *o);
  for (CLI::App* command : {run, retract})
    command->callback([&chosen, o, command] {
      o->command = command->get_name();
      check_options(*o);
      chosen = [o] { return o->command == "run" ? command_run(*o) : command_retract(*o); };
    });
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

void RetractEnvelope::widen(const std::vector<std::int64_t>& by) {
  for (std::size_t a = 0; a < by.size() && a < low_.size(); ++a) low_[a] -= by[a], high_[a] += by[a];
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

}  // namespace serpentine::can
