// serpentine-can teleop: the operator flies the arm live (docs/design.md §14). One command per
// period from a gamepad, a pipe or an input log goes through the online executor (the planner
// in the loop) into the Controller's continuous, online motion (cyclic synchronous position);
// every waypoint the arm passes is committed to the history, so `retract` works afterwards.

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <sstream>

#include "cli.hpp"
#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/plan_set_points.hpp"
#include "serpentine/manipulator_toml.hpp"
#include "serpentine/plan_writer.hpp"
#include "teleop_history.hpp"
#include "teleop_input.hpp"
#include "teleop_loop.hpp"
#include "timing.hpp"

namespace serpentine::can {

using canopen::Controller;
using canopen::ControllerConfig;
using canopen::ControllerStatus;

namespace {

struct TeleopOptions {
  std::string bus, dry_run, history, manipulator, input, record, map;
  bool rt = false;
  long period_ms = 50, cycle_us = 1000, sync_ms = 10, heartbeat_ms = 100, sdo_timeout_ms = 100,
       pdo_timeout_ms = -1, max_steps = 100'000;
  double tip_speed = 20.0, turn_rate = 3.0, aim_rate = 10.0;
};

// --map yaw=0-,pitch=1-,feed=4-,enable=5,quick_stop=1,aim=4,dead_zone=0.1 over the API's default.
teleop::GamepadMap parse_map(const std::string& text, bool js) {
  teleop::GamepadMap m = js ? teleop::GamepadMap::xbox_js() : teleop::GamepadMap::xbox_evdev();
  std::stringstream in(text);
  std::string item;
  const std::string allowed =
      "expected KEY=VALUE items separated by commas: yaw, pitch, feed = an axis number (a trailing - "
      "inverts it), enable, quick_stop, aim = a button number (-1: none), dead_zone = 0 .. 0.99";
  while (std::getline(in, item, ',')) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) throw UsageError("--map " + excerpt(item) + ": " + allowed);
    const std::string key = item.substr(0, eq);
    std::string value = item.substr(eq + 1);
    char* end = nullptr;
    if (key == "dead_zone") {
      const double v = std::strtod(value.c_str(), &end);
      if (value.empty() || *end || !(v >= 0 && v <= 0.99))
        throw UsageError("--map dead_zone=" + excerpt(value) + ": expected a number 0 .. 0.99");
      m.dead_zone = v;
      continue;
    }
    const bool invert = !value.empty() && value.back() == '-' && value != "-1";
    if (invert) value.pop_back();
    const long v = std::strtol(value.c_str(), &end, 10);
    if (value.empty() || *end || v < -1 || v > 0x2FF)
      throw UsageError("--map " + key + "=" + excerpt(item.substr(eq + 1)) +
                       ": expected a number -1 .. 767 (the js number or the evdev code)");
    const int code = static_cast<int>(v);
    if (key == "yaw" || key == "pitch" || key == "feed") {
      teleop::AxisBinding& b = key == "yaw" ? m.yaw : key == "pitch" ? m.pitch : m.feed;
      b.code = code, b.invert = invert;
    } else if (key == "enable") {
      m.enable = code;
    } else if (key == "quick_stop") {
      m.quick_stop = code;
    } else if (key == "aim") {
      m.aim = code;
    } else {
      throw UsageError("--map " + excerpt(key) + ": not a map key; " + allowed);
    }
  }
  return m;
}

// The manipulator: --manipulator, else the one a teleop history's start plan holds, else the
// prototype. The start: row 0 of a history that holds only its start, else straight at base 0.
struct Setup {
  Manipulator arm = Manipulator::prototype();
  Planner* planner = nullptr;
  Plan start;
  std::string start_text;
  bool from_history = false;
};

int load_history(const TeleopOptions& o, History& history, Setup& s) {
  std::string error;
  std::vector<HistoryRow> rows;
  if (!history.rows(rows, error)) {
    say("history '%s': %s", o.history.c_str(), error.c_str());
    return exit_code::error;
  }
  if (rows.empty()) return -1;
  if (!o.dry_run.empty() != history.dry_run()) {
    say("history '%s' %s: use another history file", o.history.c_str(),
        history.dry_run() ? "was written by a dry run (its steps are simulated, not where the arm is)"
                          : "records the arm's real steps: a dry run does not write into it");
    return exit_code::error;
  }
  if (rows.size() > 1 || rows.front().step != 0) {
    say("history '%s' holds steps %d..%d: the arm is not at a start; retract it first (serpentine-can "
        "retract --history %s --bus ...) or use another history file",
        o.history.c_str(), rows.front().step, rows.back().step, o.history.c_str());
    return exit_code::error;
  }
  Plan stored;
  std::istringstream in(history.meta("plan_text"));
  if (const PlanError e = read_plan(in, stored); !e.ok()) {
    say("history '%s': its plan is invalid: %s", o.history.c_str(), e.what().c_str());
    return exit_code::error;
  }
  if (o.manipulator.empty()) s.arm = stored.manipulator;
  s.from_history = true;
  const HistoryRow& row = rows.front();
  Angles angles(s.arm.sections(), 2);
  if (static_cast<int>(row.angles.size()) != 2 * s.arm.sections()) {
    say("history '%s': its start has %zu joints, the manipulator %d", o.history.c_str(),
        row.angles.size() / 2, s.arm.sections());
    return exit_code::error;
  }
  for (int j = 0; j < s.arm.sections(); ++j)
    angles(j, 0) = row.angles[2 * j], angles(j, 1) = row.angles[2 * j + 1];
  if (!start_plan(s.arm, angles, row.base_mm, s.start, error)) {
    say("history '%s': %s", o.history.c_str(), error.c_str());
    return exit_code::error;
  }
  return -1;
}

int command_teleop(const TeleopOptions& o) {
  Setup s;
  std::string error;
  if (!o.manipulator.empty()) {
    const DescriptionError e = read_manipulator_file(o.manipulator, s.arm);
    if (!e.ok()) {
      say("--manipulator: %s", e.message().c_str());
      return exit_code::error;
    }
  }
  std::unique_ptr<History> history;
  if (!o.history.empty()) {
    history = History::open(o.history, error);
    if (!history) {
      say("%s", error.c_str());
      return exit_code::error;
    }
    if (const int code = load_history(o, *history, s); code >= 0) return code;
  }
  Planner start_planner(s.arm);
  if (s.from_history) {
    // The planner starts straight at base 0; a history's start is that unless a plan put it
    // elsewhere, which the planner cannot take up (it knows no path there).
    if (!(s.start.angles.row(0).isZero() && s.start.base[0] == 0.0)) {
      say("history '%s' starts the arm bent or advanced (base %.3f mm): a manual session starts from the "
          "straight arm at base 0; retract it first",
          o.history.c_str(), s.start.base[0]);
      return exit_code::error;
    }
  } else if (!start_plan(s.arm, start_planner.angles(), start_planner.base(), s.start, error)) {
    say("%s", error.c_str());
    return exit_code::error;
  }
  {
    std::ostringstream text;
    write_plan(text, s.start);
    s.start_text = text.str();
  }
  teleop::Rates rates;
  rates.period = o.period_ms * 1e-3;
  rates.tip_speed = o.tip_speed;
  rates.turn_rate = o.turn_rate * pi / 180.0;
  rates.aim_rate = o.aim_rate * pi / 180.0;
  std::unique_ptr<teleop::Executor> executor;
  try {
    executor = std::make_unique<teleop::Executor>(start_planner, s.start.limits, rates,
                                                  static_cast<int>(o.max_steps));
  } catch (const std::invalid_argument& e) {
    say("%s", e.what());
    return exit_code::error;
  }
  std::unique_ptr<teleop::GamepadMap> map;
  if (!o.map.empty())
    map = std::make_unique<teleop::GamepadMap>(parse_map(o.map, o.input.rfind("js:", 0) == 0));
  std::unique_ptr<TeleopInput> input = TeleopInput::open(o.input, map.get(), rates.period, error);
  if (!input) {  // a log that cannot be read or is invalid, a device that is not there
    say("%s", error.c_str());
    return exit_code::error;
  }
  if (input->live() && !o.dry_run.empty()) {
    say("--dry-run flies an input log (FILE.jsonl) on simulated time; %s is live",
        input->description().c_str());
    return exit_code::usage;
  }
  TeleopRecord record;
  if (!o.record.empty() && !record.open(o.record, error)) {
    say("%s", error.c_str());
    return exit_code::error;
  }
  if (history) {
    HistoryRun run = history_run(s.start, "teleop " + o.input, s.start_text);
    run.session = "teleop";
    run.reach = teleop_reach_text(s.start.limits, rates.period, ControllerConfig{}.lookahead);
    if (!history->begin_run(run, s.from_history, !o.dry_run.empty(), error)) {
      say("%s", error.c_str());
      return exit_code::error;
    }
    history->log_event("teleop", -1, "input " + o.input + " on " + (o.dry_run.empty() ? o.bus : "dry run"));
  }
  // The bus: the real one, or the in-process drives at the start.
  std::unique_ptr<canopen::DriveNetwork> network;
  std::unique_ptr<Bus> bus;
  FrameLog frames;
  if (!o.dry_run.empty()) {
    std::vector<std::int64_t> at(static_cast<std::size_t>(s.arm.axes()));
    for (int a = 0; a < s.arm.axes(); ++a) at[static_cast<std::size_t>(a)] = s.start.target(0, a);
    network = std::make_unique<canopen::DriveNetwork>(simulated_drives(s.start, at));
    bus = std::make_unique<SimulatedBus>(*network);
    if (!frames.open(o.dry_run, error)) {
      say("%s", error.c_str());
      return exit_code::error;
    }
  } else {
    bool unavailable = false;
    bus = open_bus(o.bus, error, unavailable);
    if (!bus) {
      say("%s", error.c_str());
      return unavailable ? exit_code::bus_unavailable : exit_code::usage;
    }
  }
  ControllerConfig config =
      controller_timing({o.sync_ms, o.heartbeat_ms, o.sdo_timeout_ms, o.pdo_timeout_ms});
  config.motion = canopen::MotionMode::continuous;
  config.online = true;
  TeleopWaypoints waypoints(s.arm, static_cast<int>(o.max_steps) + 1);
  waypoints.set(0, executor->planner(), executor->targets());
  const std::int64_t t0 = monotonic_ns();
  TeleopHistoryWriter writer(history.get(), waypoints, s.from_history ? 0 : -1, t0);
  LoopObserver observer(writer, static_cast<int>(o.max_steps) + 1);
  std::unique_ptr<Controller> controller;
  try {
    controller = std::make_unique<Controller>(canopen::set_point_table(s.start), config, &observer);
  } catch (const std::exception& e) {
    say("%s", e.what());
    return exit_code::error;
  }
  observer.attach(*controller);
  RetractEnvelope at_start(s.start, 0, std::max(config.start_window, config.target_window));
  TeleopPeriods periods(*executor, *input, waypoints, writer, o.record.empty() ? nullptr : &record,
                        o.period_ms * 1'000'000, !o.dry_run.empty());
  LoopOptions options;
  options.cycle_ns = o.cycle_us * 1000;
  options.virtual_time = !o.dry_run.empty();
  options.log = o.dry_run.empty() ? nullptr : &frames;
  options.start_check = s.from_history ? &at_start : nullptr;
  options.hook = &periods;
  writer.start();
  input->start(t0);
  MessageDrain drain;
  drain.start();
  install_stop_handlers();
  if (o.rt) say("real time: %s", enable_realtime(80).c_str());
  say("teleop on %s: %s, period %ld ms, %d axes (nodes %d..%d), cycle %ld us, SYNC every %ld ms%s",
      bus->description(), input->description().c_str(), o.period_ms, s.arm.axes(), s.arm.node_id.minCoeff(),
      s.arm.node_id.maxCoeff(), o.cycle_us, o.sync_ms, options.virtual_time ? ", simulated time" : "");
  Loop loop(*controller, *bus, writer, options);
  const LoopReport report = loop.run();
  drain.finish();
  input->stop();
  writer.finish();
  if (!frames.close(error)) say("%s", error.c_str());
  if (!record.close(error)) say("%s", error.c_str());
  if (options.log)
    say("dry run: %llu frames written to %s", static_cast<unsigned long long>(frames.frames()),
        o.dry_run.c_str());
  say("teleop: %ld periods, %ld moves, %ld refused periods, %ld late periods; history at step %d",
      periods.periods(), periods.moves(), periods.refused(), periods.late_periods(), writer.top());
  if (!o.record.empty())
    say("recorded %llu samples to %s", static_cast<unsigned long long>(record.lines()), o.record.c_str());
  if (report.status == ControllerStatus::completed && periods.end() != TeleopPeriods::End::quick_stop) {
    const bool lost = periods.end() == TeleopPeriods::End::input_lost;
    const char* how = lost ? input->why()
                      : periods.end() == TeleopPeriods::End::step_limit
                          ? "the session's step limit (--max-steps) was reached"
                          : "the input log ended";
    say("teleop %s: %s; the arm rests at step %d", lost ? "halted" : "completed", how, writer.top());
    if (history) history->log_event(lost ? "teleop_input_lost" : "end", writer.top(), how);
    return lost ? exit_code::input_lost : exit_code::ok;
  }
  canopen::Fault f = controller->fault();
  char words[1024];
  canopen::describe_fault(f, words, 512);
  int code = fault_exit_code(f, report.stop_signal);
  if (report.start_refused) {
    f.kind = canopen::FaultClass::start_mismatch;
    std::snprintf(words, sizeof words, "teleop refused before moving: %s", at_start.refusal());
    code = fault_exit_code(f, 0);
  }
  say("FAULT (%s): %s", canopen::fault_class_name(f.kind), words);
  say("reaction: %s; %d of %d axes confirmed standing still; the history is at step %d; exit %d",
      canopen::reaction_name(f.reaction), controller->axes_standing_still(), controller->axes(), writer.top(),
      code);
  if (history)
    history->log_event("fault", writer.top(), std::string(canopen::fault_class_name(f.kind)) + ": " + words);
  return code;
}

}  // namespace

void add_teleop_command(CLI::App& app, Command& chosen) {
  auto o = std::make_shared<TeleopOptions>();
  CLI::App* c =
      app.add_subcommand("teleop",
                         "fly the arm by hand: a gamepad, a pipe or an input log, the planner in the loop, "
                         "every step in the history (--history), retract afterwards");
  c->add_option("--input", o->input,
                "FILE.jsonl (an input log, flown as recorded), - (JSON lines on standard input as they "
                "come), js:/dev/input/jsN or evdev:/dev/input/eventN (a gamepad; default map: Xbox layout, "
                "RB held = enable, right stick y = feed, left stick = yaw/pitch, LB held = aim, B = quick "
                "stop)")
      ->type_name("SOURCE")
      ->required();
  c->add_option("--bus", o->bus, "socketcan:IFACE or fd:N (a SOCK_SEQPACKET socketpair end)")
      ->type_name("BUS");
  c->add_option("--dry-run", o->dry_run,
                "no bus: simulated drives in this process, simulated time (an input log only); every "
                "frame sent is written to OUT.log in candump log format")
      ->type_name("OUT.log")
      ->excludes("--bus");
  c->add_option("--history", o->history,
                "the SQLite history (created if missing; one that holds steps beyond a start is refused: "
                "retract it first); every waypoint the arm passes is a row, every refusal an event")
      ->type_name("FILE");
  c->add_option("--manipulator", o->manipulator,
                "the manipulator TOML (default: the history's, else the prototype)")
      ->type_name("arm.toml");
  c->add_option("--record", o->record, "write each sample used as an input log (t on the session clock)")
      ->type_name("FILE.jsonl");
  c->add_option("--map", o->map,
                "gamepad map over the default, e.g. yaw=0-,pitch=1-,feed=4-,enable=5,quick_stop=1,aim=4,"
                "dead_zone=0.1 (js numbers or evdev codes; a trailing - inverts an axis)")
      ->type_name("MAP");
  c->add_flag("--rt", o->rt, "mlockall and SCHED_FIFO (refusals are reported, the session goes on)");
  c->add_option("--period-ms", o->period_ms, "operator period: one command, one step (default 50)")
      ->type_name("MS")
      ->check(whole_number(1, 1000));
  c->add_option("--tip-speed", o->tip_speed, "mm/s of tip travel at full feed (default 20)")
      ->type_name("MM_S");
  c->add_option("--turn-rate", o->turn_rate, "deg/s of turn at full yaw/pitch and feed (default 3)")
      ->type_name("DEG_S");
  c->add_option("--aim-rate", o->aim_rate, "deg/s of the distal section while aiming (default 10)")
      ->type_name("DEG_S");
  c->add_option("--max-steps", o->max_steps,
                "the session's most waypoints (default 100000), sized before the loop")
      ->type_name("N")
      ->check(whole_number(1, 10'000'000));
  c->add_option("--cycle-us", o->cycle_us, "loop period, default 1000")
      ->type_name("US")
      ->check(whole_number(100, 100'000));
  c->add_option("--sync-ms", o->sync_ms, "SYNC period = set-point period, default 10")
      ->type_name("MS")
      ->check(whole_number(1, 1000));
  c->add_option("--heartbeat-ms", o->heartbeat_ms, "heartbeat period, default 100")
      ->type_name("MS")
      ->check(whole_number(10, 10'000));
  c->add_option("--sdo-timeout-ms", o->sdo_timeout_ms, "SDO answer, default 100")
      ->type_name("MS")
      ->check(whole_number(1, 60'000));
  c->add_option("--pdo-timeout-ms", o->pdo_timeout_ms, "TPDO1 silence, default 100 or 10 SYNC periods")
      ->type_name("MS")
      ->check(whole_number(2, 60'000));
  c->footer("exit codes as run, plus 5: the input is gone (device unplugged, pipe closed): the arm halted");
  c->callback([&chosen, o] {
    if (o->bus.empty() == o->dry_run.empty())
      throw UsageError("teleop: expected exactly one of --bus BUS and --dry-run OUT.log");
    if (o->sync_ms * 1000 < o->cycle_us) throw UsageError("--sync-ms: expected at least one loop cycle");
    if (o->period_ms < o->sync_ms)
      throw UsageError("--period-ms " + std::to_string(o->period_ms) + " is shorter than --sync-ms " +
                       std::to_string(o->sync_ms) + ": expected at least one set-point per operator period");
    if (o->cycle_us * 4 > o->heartbeat_ms * 1000)
      throw UsageError("--cycle-us: expected at most a quarter of --heartbeat-ms");
    if (!o->map.empty() && o->input.rfind("js:", 0) != 0 && o->input.rfind("evdev:", 0) != 0)
      throw UsageError("--map: only for a gamepad input (js:... or evdev:...)");
    if (!o->map.empty()) (void)parse_map(o->map, o->input.rfind("js:", 0) == 0);  // usage errors now
    chosen = [o] { return command_teleop(*o); };
  });
}

}  // namespace serpentine::can
