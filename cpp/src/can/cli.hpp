#pragma once
// The commands of serpentine-can (run, retract, check), their options and exit codes.

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "history.hpp"
#include "runner.hpp"
#include "serpentine/canopen/controller.hpp"
#include "serpentine/canopen/drive_simulator.hpp"
#include "serpentine/plan_file.hpp"

namespace CLI {
class App;
class Validator;
}  // namespace CLI

namespace serpentine::can {

namespace exit_code {
inline constexpr int ok = 0;
inline constexpr int error = 1;  ///< an invalid plan, an unusable history, a setup failure
inline constexpr int usage = 2;
inline constexpr int bus_unavailable = 3;  ///< the bus cannot be opened (no AF_CAN, no interface, bad fd)
inline constexpr int input_lost = 5;       ///< teleop: the input device or pipe is gone; the arm halted
}  // namespace exit_code

/// The exit code of a fault class: 10 + its place in FaultClass (heartbeat missing 10 ... history
/// failure 24); an operator stop exits 128 + the signal (129 SIGHUP, 130 SIGINT, 143 SIGTERM).
int fault_exit_code(const canopen::Fault& fault, int signal) noexcept;

/// Simulated drives at `positions` (one per axis of `plan`, with profile position and cyclic synchronous
/// position, as servo drives have), for --dry-run and serpentine-can-sim.
std::vector<canopen::DriveConfig> simulated_drives(const Plan& plan,
                                                   const std::vector<std::int64_t>& positions);

/// The plan `retract` runs: leg 0 goes from wherever the arm is to the last history row (the
/// controller's approach move), leg i to the row before, synchronised like the plan's steps.
/// `actions[i]` deletes the row left behind. False with `error` when the rows do not fit `plan`
/// or are not steps 0, 1, ..., m (the first missing step is named).
bool build_retract_plan(const Plan& plan, const std::vector<HistoryRow>& rows, Plan& out,
                        std::vector<HistoryWriter::Action>& actions, std::string& error);

/// `retract`'s check before it moves at all: every axis must be within its targets of plan steps
/// m - 1, m and m + 1, m = `last_step` the last history row, widened by `window` counts. The arm
/// stopped on the segment m .. m + 1 (a run, or a retract on its way back to m) or m .. m - 1 (a
/// retract that had reached m and deleted m + 1); anywhere else, the approach to the last row
/// would be a straight line in count space through the cavity, not follow-the-leader.
class RetractEnvelope final : public StartCheck {
 public:
  RetractEnvelope(const Plan& plan, int last_step, std::int64_t window);
  bool accept(const canopen::Controller& controller) noexcept override;
  /// Widens axis a's window by by[a] counts (a teleop history: the arm may stand up to the
  /// stream's look-ahead past its last row).
  void widen(const std::vector<std::int64_t>& by);
  /// Why accept() refused, in words (empty when it did not).
  const char* refusal() const noexcept { return refusal_; }
  std::int64_t low(int axis) const { return low_[static_cast<std::size_t>(axis)]; }
  std::int64_t high(int axis) const { return high_[static_cast<std::size_t>(axis)]; }

 private:
  std::vector<std::int64_t> low_, high_;
  int first_step_, last_step_, next_step_;
  std::int64_t window_;
  char refusal_[512] = "";
};

/// The work a subcommand chose; serpentine_can_main runs it after parsing and exits with it.
using Command = std::function<int()>;
/// Adds subcommands to serpentine-can's CLI11 app: their options, and a callback that checks
/// what must fit together (throwing UsageError) and sets `chosen`. One per file of commands,
/// listed once in cli.cpp.
using AddCommands = void (*)(CLI::App& app, Command& chosen);
void add_run_commands(CLI::App& app, Command& chosen);    ///< run, retract (cli_run.cpp)
void add_check_command(CLI::App& app, Command& chosen);   ///< check (cli_check.cpp)
void add_teleop_command(CLI::App& app, Command& chosen);  ///< teleop (cli_teleop.cpp)

/// Options that do not fit together, found after parsing: exit 2 like CLI11's own errors.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A CLI11 check: a whole number lo .. hi ("--steps: expected a whole number 1 .. 100000000, got
/// 'x'"), where CLI11's own Range calls a word "not in range".
CLI::Validator whole_number(long lo, long hi);

/// The bytes of a file; false with `error` when it cannot be read.
bool read_file(const std::string& path, std::string& text, std::string& error);
/// The plan's text and its validated contents; false (said why on stderr) when not.
bool load_plan(const std::string& path, std::string& text, Plan& plan);

int serpentine_can_main(int argc, char** argv);

}  // namespace serpentine::can
