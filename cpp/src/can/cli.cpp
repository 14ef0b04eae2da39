// serpentine-can's command line (CLI11): the subcommands each add themselves (cli_run.cpp: run
// and retract; cli_check.cpp: check; probe_cli.cpp: probe), usage errors exit 2 with one line saying what was
// wrong.

#include "cli.hpp"

#include <CLI/CLI.hpp>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>

#include "probe_cli.hpp"

namespace serpentine::can {

using canopen::Fault;
using canopen::FaultClass;

namespace {

constexpr const char* version_text = "serpentine-can 0.1.0";

// Every subcommand file's adder, once. A new subcommand: its own file with one AddCommands
// function, declared in cli.hpp, and one line here.
constexpr AddCommands commands[] = {
    add_run_commands,
    add_check_command,
    add_probe_command,
    add_teleop_command,
};

constexpr const char* description =
    R"(Runs a serpentine motion plan (serpentine-plan 1 or 2) on the CiA 402 drives of the arm, streamed
in cyclic synchronous position or stop-and-go in profile position as the plan says, or flies the
operator's commands live (teleop), recording every completed step in an SQLite history that
`retract` replays backwards to the start.)";

constexpr const char* exit_codes = R"(exit codes:
  0 done    1 invalid plan, history or setup    2 usage    3 bus unavailable
  4 probe: a drive of the plan or list is absent or unfit
  5 teleop: the input device or pipe is gone (the arm halted)
  10 heartbeat missing   11 EMCY   12 drive fault   13 following error   14 SDO abort
  15 SDO timeout   16 bus error (bus-off, error passive, closed)   17 TX queue full
  18 unexpected boot-up / NMT state   19 step overrun   20 bring-up failed   21 set-point refused
  22 not at the start (retract: the arm is not on the segment where the history stopped)
  23 TPDO timeout   24 history failure   129 SIGHUP   130 SIGINT   143 SIGTERM)";

int usage_error(const std::string& message) {
  say("%s", message.c_str());
  std::fputs("run 'serpentine-can --help' for usage\n", stderr);
  return exit_code::usage;
}

// CLI11's message, with the subcommand it was about and the commands when none was given.
std::string usage_message(const CLI::App& app, const CLI::ParseError& e) {
  std::string names;
  for (const CLI::App* c : app.get_subcommands([](const CLI::App*) { return true; }))
    names += (names.empty() ? "" : ", ") + c->get_name();
  const std::vector<CLI::App*> chosen = app.get_subcommands();
  if (chosen.empty()) {
    const std::vector<std::string> extra = app.remaining();
    if (!extra.empty() && (extra[0].empty() || extra[0][0] != '-'))
      return "unknown command '" + extra[0] + "' (expected " + names + ")";
    if (dynamic_cast<const CLI::RequiredError*>(&e)) return "expected a command: " + names;
    return e.what();
  }
  return chosen[0]->get_name() + ": " + e.what();
}

}  // namespace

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

CLI::Validator whole_number(long lo, long hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const long v = std::strtol(text.c_str(), &end, 10);
        if (errno == 0 && end != text.c_str() && *end == '\0' && v >= lo && v <= hi) return "";
        return "expected a whole number " + std::to_string(lo) + " .. " + std::to_string(hi) + ", got '" +
               excerpt(text) + "'";
      },
      std::to_string(lo) + " .. " + std::to_string(hi));
}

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
    c.supported_modes = 0x81;  // profile position and cyclic synchronous position, as servo drives have
    configs.push_back(c);
  }
  return configs;
}

namespace {

// --log FILE on every command with a --bus: what that bus carried, for a bus nobody else logs
// (a socketpair to serpentine-can-sim) or to keep with the history. A dry run writes its own.
void add_log_option(CLI::App& app, std::string& path) {
  for (CLI::App* c : app.get_subcommands([](const CLI::App*) { return true; })) {
    CLI::Option* bus = c->get_option_no_throw("--bus");
    if (!bus) continue;
    CLI::Option* log = c->add_option("--log", path,
                                     "write every frame sent and received on --bus to FILE in candump "
                                     "log format (wall-clock times, as candump -l)")
                           ->type_name("FILE")
                           ->needs(bus);
    if (CLI::Option* dry_run = c->get_option_no_throw("--dry-run")) log->excludes(dry_run);
  }
}

// The command, with every frame of its bus in `path` when --log was given.
int run_logged(const Command& chosen, const std::string& path) {
  if (path.empty()) return chosen();
  FrameLog log;
  std::string error;
  if (!log.open(path, error)) {  // FrameLog words it for --dry-run: keep only its "(reason)"
    say("--log %s: cannot write %s", path.c_str(), error.substr(error.rfind('(')).c_str());
    return exit_code::error;
  }
  log_opened_buses(&log);
  const int code = chosen();
  log_opened_buses(nullptr);
  if (!log.close(error)) {
    say("--log %s: %s", path.c_str(), error.c_str());
    return code == exit_code::ok ? exit_code::error : code;
  }
  say("--log: %llu frames written to %s", static_cast<unsigned long long>(log.frames()), path.c_str());
  return code;
}

}  // namespace

int serpentine_can_main(int argc, char** argv) {
  ignore_sigpipe();
  CLI::App app(description, "serpentine-can");
  app.footer(exit_codes);
  app.set_version_flag("--version", version_text);
  app.require_subcommand(1);
  Command chosen;
  for (const AddCommands add : commands) add(app, chosen);
  std::string log_path;
  add_log_option(app, log_path);
  try {
    if (argc == 2 && std::strcmp(argv[1], "help") == 0) throw CLI::CallForHelp();  // as before CLI11
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    if (!app.get_subcommands().empty()) return app.exit(e);
    std::cout << app.help("", CLI::AppFormatMode::All);  // every command's options, at once
    return exit_code::ok;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --version
    return usage_error(usage_message(app, e));
  } catch (const UsageError& e) {
    return usage_error(e.what());
  }
  try {
    return run_logged(chosen, log_path);
  } catch (const std::exception& e) {  // setup only: the loop throws nothing
    say("%s", e.what());
    return exit_code::error;
  }
}

}  // namespace serpentine::can
