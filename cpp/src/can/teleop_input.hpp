#pragma once
// Where `serpentine-can teleop` gets the operator's commands (docs/design.md §14), and where it
// records the ones it used:
//
//   FILE.jsonl          an input log, read whole before the loop and flown on the session's clock
//                       as serpentine.teleop.replay flies it (period k takes the newest sample at
//                       or before t0 + k * period): the same log gives the same steps;
//   -  or a FIFO        JSON lines as they arrive (a pipe from another program), each stamped with
//                       its arrival on the session's clock; end of file = the input is gone;
//   js:/dev/input/jsN   a gamepad through the joystick API, evdev:/dev/input/eventN through evdev,
//   evdev:...           decoded by teleop/gamepad.hpp through a GamepadMap (default: the Xbox
//                       layout); the device is alive while poll(2) says so, so a held stick,
//                       which sends nothing, stays fresh, and an unplugged pad (ENODEV, POLLHUP)
//                       is gone.
//
// Live sources are read by a thread of their own (parsing JSON allocates; a read may block): it
// hands the newest command to the loop under a mutex the loop only try-locks, so the loop never
// waits and never allocates. A reader that stops confirming the source (a silent pipe) leaves
// the command's t behind, and the executor halts on stale input after two periods.

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "serpentine/teleop/command.hpp"
#include "serpentine/teleop/gamepad.hpp"

namespace serpentine::can {

class TeleopInput {
 public:
  enum class Kind { log_file, pipe, js, evdev };
  enum class State { fresh, none_yet, ended, gone };

  /// Opens `spec` (see above); null with `error` naming what was wrong and what is allowed.
  /// `map` is the gamepad map of js: and evdev: (null: the default Xbox map for the API).
  static std::unique_ptr<TeleopInput> open(const std::string& spec, const teleop::GamepadMap* map,
                                           double period_s, std::string& error);
  ~TeleopInput();
  TeleopInput(const TeleopInput&) = delete;
  TeleopInput& operator=(const TeleopInput&) = delete;

  Kind kind() const noexcept { return kind_; }
  bool live() const noexcept { return kind_ != Kind::log_file; }
  const std::string& description() const noexcept { return description_; }
  /// Starts the reader thread of a live source; `t0_ns` (CLOCK_MONOTONIC) is t = 0 of the session.
  void start(std::int64_t t0_ns);
  /// Ends the reader thread (it stops within a poll timeout).
  void stop();

  /// The command of period k (0, 1, ...) and the period's start `now` on the commands' clock (a
  /// log's own, t0 + k * period exactly as teleop/replay.hpp computes it; for a live source the
  /// session's, `now_ns` (CLOCK_MONOTONIC) since start()): fresh (or stale: its t says), none_yet (no sample
  /// arrived yet), ended (past a log's last period: the session is over), gone (a live source closed or
  /// unplugged: `why()`). Never blocks or allocates.
  State sample(long k, std::int64_t now_ns, double& now, teleop::Command& out) noexcept;
  /// Why the source is gone (valid after sample() returned gone).
  const char* why() const noexcept { return why_; }
  /// A log file's samples (empty for live sources).
  const std::vector<teleop::Command>& log() const noexcept { return log_; }

 private:
  TeleopInput() = default;
  void read_lines() noexcept;
  void read_device() noexcept;
  void post(const teleop::Command& c) noexcept;
  void lose(const char* why) noexcept;

  Kind kind_ = Kind::log_file;
  std::string description_;
  int fd_ = -1;
  double period_s_ = 0.05;
  std::int64_t t0_ns_ = 0;
  // the log
  std::vector<teleop::Command> log_;
  std::size_t next_ = 0;
  double log_t0_ = 0;
  long log_periods_ = 0;
  // live sources
  std::unique_ptr<teleop::GamepadState> pad_;
  std::thread thread_;
  std::atomic<bool> quit_{false}, gone_{false};
  std::mutex mutex_;
  teleop::Command shared_{};
  bool has_sample_ = false;
  teleop::Command latest_{};
  bool has_latest_ = false;
  char why_[256] = "";
};

/// --record: the sample each period used, as input-log lines (a sample once, when it is first
/// used), t on the session clock, so that flying the record as a FILE gives the same steps.
/// Buffered in memory allocated by open(); the loop's writes do not allocate.
class TeleopRecord {
 public:
  bool open(const std::string& path, std::string& error);
  ~TeleopRecord();
  void write(const teleop::Command& c) noexcept;
  bool close(std::string& error);
  std::uint64_t lines() const noexcept { return lines_; }

 private:
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  teleop::Command last_{};
  bool any_ = false;
  std::uint64_t lines_ = 0;
};

}  // namespace serpentine::can
