#pragma once
// The deterministic loop of serpentine-can and what it needs around it: absolute-deadline
// cycles (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)) with overrun counts, optional
// mlockall + SCHED_FIFO, SIGINT / SIGTERM / SIGHUP as a flag the loop turns into a halt (SIGPIPE
// ignored), the loop's stderr lines through a bounded queue another thread writes, the history
// writer thread (SQLite commits off the loop; the controller holds each step until its row is
// durable), and the candump log of --dry-run. Everything is allocated before the loop starts;
// the loop itself allocates nothing (cpp/src/can/tests/test_controller_executable.cpp counts).

#include <semaphore.h>

#include <array>
#include <atomic>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "bus.hpp"
#include "history.hpp"
#include "serpentine/canopen/controller.hpp"

namespace serpentine::can {

std::int64_t monotonic_ns() noexcept;
double unix_now() noexcept;

/// "serpentine-can: <text>\n" to stderr in one write(2); no allocation.
void say(const char* format, ...) noexcept __attribute__((format(printf, 1, 2)));
/// The program name `say` prefixes (default "serpentine-can").
void set_program_name(const char* name) noexcept;

/// The signal the handler saw (0 for none).
extern volatile std::sig_atomic_t stop_signal;
/// SIGINT, SIGTERM and SIGHUP set `stop_signal`; SIGPIPE is ignored (a write to a closed
/// stderr pipe then fails with EPIPE, which `say` ignores).
void install_stop_handlers() noexcept;
/// SIGPIPE ignored (also done by install_stop_handlers); call first thing in main.
void ignore_sigpipe() noexcept;
/// Blocks the stop signals in the calling thread (the helper threads: they belong to the loop).
void block_stop_signals(sigset_t& previous) noexcept;

/// While started, `say` from the loop's thread does not write(2): the line goes into a bounded
/// queue (dropped, and counted, when full) that this thread writes to stderr, so that a slow or
/// stuck reader of stderr never blocks the loop. Other threads write directly as before.
class MessageDrain {
 public:
  MessageDrain() = default;
  ~MessageDrain();
  MessageDrain(const MessageDrain&) = delete;
  MessageDrain& operator=(const MessageDrain&) = delete;
  void start();
  /// Writes what is queued, then ends the thread; reports dropped lines.
  void finish();
};
const char* signal_name(int signal) noexcept;

/// mlockall(MCL_CURRENT | MCL_FUTURE) and SCHED_FIFO for the calling thread; what worked and
/// what was refused, in words (a refusal is reported, not fatal).
std::string enable_realtime(int priority);

// ---------------------------------------------------------------------------------------------

/// Where a completed step goes. Called from the loop: must not block.
class StepRecorder {
 public:
  virtual ~StepRecorder() = default;
  virtual void submit(int step, std::int64_t now_ns) noexcept = 0;
  /// The last step that is durable (-1 for none).
  virtual int recorded() const noexcept = 0;
  virtual bool failed() const noexcept { return false; }
  /// Blocks until `step` is recorded or recording failed (the --dry-run loop, which has no
  /// real time to keep).
  virtual void wait_for(int step) noexcept { (void)step; }
};

/// No history: a step is "recorded" as soon as it completes; prints it.
class ImmediateRecorder final : public StepRecorder {
 public:
  void submit(int step, std::int64_t now_ns) noexcept override;
  int recorded() const noexcept override { return recorded_; }

 private:
  int recorded_ = -1;
};

/// The history writer: its own thread commits (run) or deletes (retract) the rows, prints
/// "step k completed" once the row is durable, and tells the loop through an atomic.
class HistoryWriter final : public StepRecorder {
 public:
  struct Action {
    int insert_step = -1;  ///< plan step whose row to insert, or -1
    int delete_step = -1;  ///< history row to delete, or -1
    int at_step = 0;       ///< the plan step the arm is at when this is done (for the message)
  };
  /// `actions[k]`: what to do when controller step k completes. `plan`: the rows' source.
  HistoryWriter(History& history, const Plan& plan, std::vector<Action> actions, std::int64_t t0_ns);
  ~HistoryWriter() override;
  void start();
  /// Finishes the pending request, then ends the thread.
  void finish();

  void submit(int step, std::int64_t now_ns) noexcept override;
  int recorded() const noexcept override { return recorded_.load(std::memory_order_acquire); }
  bool failed() const noexcept override { return failed_.load(std::memory_order_acquire); }
  void wait_for(int step) noexcept override;
  const char* error() const noexcept { return error_; }

 private:
  void main() noexcept;
  History& history_;
  const Plan& plan_;
  std::vector<Action> actions_;
  std::int64_t t0_ns_;
  sem_t wake_{};
  std::thread thread_;
  std::atomic<int> submitted_{-1}, recorded_{-1};
  std::atomic<bool> failed_{false}, quit_{false};
  std::atomic<std::int64_t> submitted_ns_{0};
  std::atomic<double> submitted_unix_{0};
  char error_[256] = "";
};

/// candump -l text of every frame sent, for --dry-run.
class FrameLog {
 public:
  bool open(const std::string& path, std::string& error);
  ~FrameLog();
  void write(const CanFrame& frame, std::int64_t time_ns) noexcept;
  bool close(std::string& error);
  std::uint64_t frames() const noexcept { return frames_; }

 private:
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  std::uint64_t frames_ = 0;
};

// ---------------------------------------------------------------------------------------------

/// Asked once, when the controller has read every axis's position at the start of step 0 and
/// before any set-point of it goes out (`retract`: is the arm where the history says it
/// stopped?). Called from the loop: must not block or allocate.
class StartCheck {
 public:
  virtual ~StartCheck() = default;
  /// False refuses the move: the loop halts every axis (LoopReport::start_refused).
  virtual bool accept(const canopen::Controller& controller) noexcept = 0;
};

/// Called every cycle just before the controller's tick (serpentine-can teleop: the operator's
/// periods, which extend the controller's motion online). Called from the loop: must not block
/// or allocate.
class CycleHook {
 public:
  virtual ~CycleHook() = default;
  virtual void cycle(canopen::Controller& controller, std::int64_t now_ns) noexcept = 0;
};

struct LoopOptions {
  std::int64_t cycle_ns = 1'000'000;
  bool virtual_time = false;  ///< --dry-run: no sleeping, time advances one cycle per iteration
  FrameLog* log = nullptr;
  StartCheck* start_check = nullptr;
  CycleHook* hook = nullptr;
};

struct LoopReport {
  canopen::ControllerStatus status = canopen::ControllerStatus::running;
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;  ///< cycles whose work ended after the next deadline
  std::int64_t max_work_ns = 0, total_work_ns = 0;
  std::int64_t max_latency_ns = 0, total_latency_ns = 0;  ///< wake-up after the deadline
  std::uint64_t tx_waits = 0;                             ///< polls for POLLOUT after ENOBUFS
  std::int64_t elapsed_ns = 0;
  int stop_signal = 0;
  bool start_refused = false;  ///< the StartCheck refused the move of step 0
};

/// The controller's observer in the executable: hands completed steps to the recorder and
/// keeps the frame counts of every step. Sized before the loop.
class LoopObserver final : public canopen::ControllerObserver {
 public:
  LoopObserver(StepRecorder& recorder, int steps);
  void attach(const canopen::Controller& controller) noexcept { controller_ = &controller; }
  void step_completed(int step, std::int64_t now_ns) noexcept override;
  /// A bring-up note (a skipped object, the error register, ...): printed on stderr.
  void note(const canopen::DriveNote& note) noexcept override;
  const std::vector<std::uint64_t>& sent() const noexcept { return sent_; }
  const std::vector<std::uint64_t>& received() const noexcept { return received_; }

 private:
  StepRecorder& recorder_;
  const canopen::Controller* controller_ = nullptr;
  std::vector<std::uint64_t> sent_, received_;
  std::uint64_t last_sent_ = 0, last_received_ = 0;
};

/// The loop: receive, tick, send (ENOBUFS: poll for POLLOUT until the next deadline, then
/// retry next cycle), sleep to the next absolute deadline. Returns when the controller is done.
class Loop {
 public:
  Loop(canopen::Controller& controller, Bus& bus, StepRecorder& recorder, const LoopOptions& options)
      : controller_(controller), bus_(bus), recorder_(recorder), options_(options) {}
  LoopReport run() noexcept;

 private:
  void flush(std::int64_t now_ns, std::int64_t deadline_ns, LoopReport& report) noexcept;
  void check_start(std::int64_t now_ns, LoopReport& report) noexcept;
  canopen::Controller& controller_;
  Bus& bus_;
  StepRecorder& recorder_;
  LoopOptions options_;
  std::array<BusInput, 256> inputs_{};
  bool start_checked_ = false;
};

}  // namespace serpentine::can
