#include "runner.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cstring>

namespace serpentine::can {

using canopen::Controller;
using canopen::ControllerPhase;
using canopen::ControllerStatus;

std::int64_t monotonic_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

double unix_now() noexcept {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<double>(t.tv_sec) + t.tv_nsec * 1e-9;
}

namespace {
const char* program_name = "serpentine-can";

void write_stderr(const char* text, std::size_t n) noexcept {
  for (std::size_t done = 0; done < n;) {
    const ssize_t w = ::write(STDERR_FILENO, text + done, n - done);
    if (w <= 0) {
      if (w < 0 && errno == EINTR) continue;
      return;  // EPIPE (SIGPIPE is ignored), EAGAIN, ...: the line is lost, the program goes on
    }
    done += static_cast<std::size_t>(w);
  }
}

// The queue of MessageDrain: one producer (the loop's thread), one consumer (the drain's).
constexpr std::size_t drain_slots = 64, drain_line = 1024;
struct DrainQueue {
  char lines[drain_slots][drain_line];
  std::size_t length[drain_slots];
  std::atomic<std::uint64_t> head{0}, tail{0}, dropped{0};
  std::atomic<bool> active{false}, quit{false};
  sem_t wake;
  std::thread thread;
};
DrainQueue drain;
thread_local bool on_loop_thread = false;

bool queue_line(const char* text, std::size_t n) noexcept {
  if (!on_loop_thread || !drain.active.load(std::memory_order_acquire)) return false;
  const std::uint64_t tail = drain.tail.load(std::memory_order_relaxed);
  if (tail - drain.head.load(std::memory_order_acquire) >= drain_slots) {
    drain.dropped.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  const std::size_t slot = tail % drain_slots;
  std::memcpy(drain.lines[slot], text, n);
  drain.length[slot] = n;
  drain.tail.store(tail + 1, std::memory_order_release);
  sem_post(&drain.wake);
  return true;
}
}  // namespace

void set_program_name(const char* name) noexcept { program_name = name; }

void say(const char* format, ...) noexcept {
  char line[drain_line];
  int n = std::snprintf(line, sizeof line, "%s: ", program_name);
  if (n < 0) return;
  va_list args;
  va_start(args, format);
  const int m = std::vsnprintf(line + n, sizeof line - static_cast<std::size_t>(n) - 1, format, args);
  va_end(args);
  if (m > 0) n += std::min(m, static_cast<int>(sizeof line) - n - 2);
  line[n++] = '\n';
  if (!queue_line(line, static_cast<std::size_t>(n))) write_stderr(line, static_cast<std::size_t>(n));
}

MessageDrain::~MessageDrain() { finish(); }

void MessageDrain::start() {
  if (drain.thread.joinable()) return;
  sem_init(&drain.wake, 0, 0);
  drain.head = drain.tail = drain.dropped = 0;
  drain.quit = false;
  sigset_t previous;
  block_stop_signals(previous);
  drain.thread = std::thread([] {
    while (true) {
      while (sem_wait(&drain.wake) != 0 && errno == EINTR) {
      }
      std::uint64_t head = drain.head.load(std::memory_order_relaxed);
      while (head < drain.tail.load(std::memory_order_acquire)) {
        const std::size_t slot = head % drain_slots;
        write_stderr(drain.lines[slot], drain.length[slot]);
        drain.head.store(++head, std::memory_order_release);
      }
      if (drain.quit.load(std::memory_order_acquire) && head == drain.tail.load(std::memory_order_acquire))
        break;
    }
  });
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  drain.active.store(true, std::memory_order_release);
}

void MessageDrain::finish() {
  if (!drain.thread.joinable()) return;
  drain.active.store(false, std::memory_order_release);
  drain.quit.store(true, std::memory_order_release);
  sem_post(&drain.wake);
  drain.thread.join();
  sem_destroy(&drain.wake);
  if (const std::uint64_t lost = drain.dropped.load())
    say("%llu messages of the loop were dropped (stderr was not read fast enough)",
        static_cast<unsigned long long>(lost));
}

volatile std::sig_atomic_t stop_signal = 0;

namespace {
extern "C" void on_stop_signal(int signal) { stop_signal = signal; }
}  // namespace

void ignore_sigpipe() noexcept {
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGPIPE, &ignore, nullptr);
}

void block_stop_signals(sigset_t& previous) noexcept {
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  sigaddset(&stop, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &stop, &previous);
}

void install_stop_handlers() noexcept {
  ignore_sigpipe();
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: clock_nanosleep returns EINTR and the loop reacts now
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGHUP, &action, nullptr);  // the terminal or ssh session went away: halt, exit 129
}

const char* signal_name(int signal) noexcept {
  switch (signal) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default:
      return "signal";
  }
}

std::string enable_realtime(int priority) {
  std::string report;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    report = "memory locked (mlockall)";
    // Touch a stack reserve now so that the loop never page-faults on it.
    volatile char reserve[256 * 1024];
    for (std::size_t i = 0; i < sizeof reserve; i += 4096) reserve[i] = 0;
  } else {
    report = std::string("mlockall refused: ") + std::strerror(errno) +
             " (continuing with pageable memory; needs CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK)";
  }
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) == 0)
    report += "; SCHED_FIFO priority " + std::to_string(priority);
  else
    report += std::string("; SCHED_FIFO refused: ") + std::strerror(errno) +
              " (continuing with the default scheduler; needs CAP_SYS_NICE or an rtprio limit)";
  return report;
}

// ---------------------------------------------------------------------------------------------

void ImmediateRecorder::submit(int step, std::int64_t now_ns) noexcept {
  (void)now_ns;
  recorded_ = step;
  say("step %d completed", step);
}

HistoryWriter::HistoryWriter(History& history, const Plan& plan, std::vector<Action> actions,
                             std::int64_t t0_ns)
    : history_(history), plan_(plan), actions_(std::move(actions)), t0_ns_(t0_ns) {
  sem_init(&wake_, 0, 0);
}

HistoryWriter::~HistoryWriter() {
  finish();
  sem_destroy(&wake_);
}

void HistoryWriter::start() {
  // The thread is born with the stop signals blocked: they belong to the loop's thread.
  sigset_t previous;
  block_stop_signals(previous);
  thread_ = std::thread([this] { main(); });
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
}

void HistoryWriter::finish() {
  if (!thread_.joinable()) return;
  quit_.store(true, std::memory_order_release);
  sem_post(&wake_);
  thread_.join();
}

void HistoryWriter::submit(int step, std::int64_t now_ns) noexcept {
  submitted_ns_.store(now_ns, std::memory_order_relaxed);
  submitted_unix_.store(unix_now(), std::memory_order_relaxed);
  submitted_.store(step, std::memory_order_release);
  sem_post(&wake_);  // async-signal-safe and non-blocking: fine in the loop
}

void HistoryWriter::wait_for(int step) noexcept {
  while (recorded() < step && !failed()) {
    timespec pause{0, 100'000};
    nanosleep(&pause, nullptr);
  }
}

void HistoryWriter::main() noexcept {
  int done = -1;
  while (true) {
    while (sem_wait(&wake_) != 0 && errno == EINTR) {
    }
    const int step = submitted_.load(std::memory_order_acquire);
    const std::int64_t at_ns = submitted_ns_.load(std::memory_order_relaxed);
    const double at_unix = submitted_unix_.load(std::memory_order_relaxed);
    // Every step from the last one written on, in order: a continuous stream does not wait for the
    // rows, so steps that completed while the disk was busy come together (stamped when the newest
    // was submitted); stop-and-go holds each step until its row is durable, one at a time.
    for (int k = done + 1; k <= step && !failed(); ++k) {
      const Action action =
          k >= 0 && k < static_cast<int>(actions_.size()) ? actions_[static_cast<std::size_t>(k)] : Action{};
      bool ok = true;
      if (action.insert_step >= 0)
        ok = history_.insert_step(plan_, action.insert_step, at_unix, (at_ns - t0_ns_) * 1e-9);
      if (ok && action.delete_step >= 0) ok = history_.delete_step(action.delete_step);
      if (!ok) {
        std::snprintf(error_, sizeof error_, "%s", history_.last_error());
        failed_.store(true, std::memory_order_release);
        say("history: step %d could not be recorded: %s", action.insert_step >= 0 ? action.insert_step : k,
            error_);
        break;
      }
      done = k;
      recorded_.store(k, std::memory_order_release);
      if (action.insert_step >= 0)
        say("step %d completed (recorded)", action.insert_step);
      else if (action.delete_step >= 0)
        say("retract: back at step %d (step %d deleted from the history)", action.at_step,
            action.delete_step);
      else
        say("retract: at step %d", action.at_step);
    }
    if (quit_.load(std::memory_order_acquire) && submitted_.load(std::memory_order_acquire) <= done) break;
    if (quit_.load(std::memory_order_acquire) && failed()) break;
  }
}

// ---------------------------------------------------------------------------------------------

bool FrameLog::open(const std::string& path, std::string& error) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) {
    error = "--dry-run " + path + ": cannot write (" + std::strerror(errno) + ")";
    return false;
  }
  buffer_.resize(1 << 20);
  std::setvbuf(file_, buffer_.data(), _IOFBF, buffer_.size());
  return true;
}

FrameLog::~FrameLog() {
  std::string ignored;
  close(ignored);
}

void FrameLog::write(const CanFrame& frame, std::int64_t time_ns) noexcept {
  if (!file_) return;
  const canopen::FrameText text = canopen::format_candump_log(frame, time_ns, "can0");
  std::fwrite(text.chars.data(), 1, text.size, file_);
  std::fputc('\n', file_);
  ++frames_;
}

bool FrameLog::close(std::string& error) {
  if (!file_) return true;
  const bool ok = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok) error = std::string("cannot write the frame log: ") + std::strerror(errno);
  return ok;
}

// ---------------------------------------------------------------------------------------------

LoopObserver::LoopObserver(StepRecorder& recorder, int steps) : recorder_(recorder) {
  sent_.reserve(static_cast<std::size_t>(steps));
  received_.reserve(static_cast<std::size_t>(steps));
}

void LoopObserver::step_completed(int step, std::int64_t now_ns) noexcept {
  if (controller_ && sent_.size() < sent_.capacity()) {
    const canopen::ControllerStats& s = controller_->stats();
    sent_.push_back(s.frames_sent - last_sent_);  // within the reserved capacity: no allocation
    received_.push_back(s.frames_received - last_received_);
    last_sent_ = s.frames_sent;
    last_received_ = s.frames_received;
  }
  recorder_.submit(step, now_ns);
}

void LoopObserver::note(const canopen::DriveNote& note) noexcept {
  if (canopen::note_is_routine(note)) return;
  char text[256];
  canopen::describe_note(note, text, sizeof text);  // the bring-up, before any step: printing is fine
  say("note: %s", text);
}

// ---------------------------------------------------------------------------------------------

void Loop::flush(std::int64_t now_ns, std::int64_t deadline_ns, LoopReport& report) noexcept {
  while (controller_.tx_pending()) {
    const CanFrame& frame = controller_.tx_front();
    const SendResult result = bus_.send(frame, now_ns);
    if (result == SendResult::sent) {
      if (options_.log) options_.log->write(frame, now_ns);
      controller_.tx_pop(now_ns);
      continue;
    }
    if (result == SendResult::would_block) {
      controller_.tx_blocked(now_ns);
      // Poll for room until shortly before the next deadline; retry then, else next cycle.
      if (!options_.virtual_time && bus_.wait_writable(deadline_ns - 100'000)) {
        ++report.tx_waits;
        continue;
      }
      return;
    }
    controller_.bus_event(BusEvent::io_error, now_ns);
    return;
  }
}

void Loop::check_start(std::int64_t now_ns, LoopReport& report) noexcept {
  if (!options_.start_check || start_checked_ || controller_.step() != 0) return;
  const ControllerPhase phase = controller_.phase();
  if (phase != ControllerPhase::profiles && phase != ControllerPhase::moving) return;
  start_checked_ = true;
  if (options_.start_check->accept(controller_)) return;
  report.start_refused = true;
  // Before the flush: the fault drops whatever the controller queued for step 0.
  controller_.request_stop(now_ns, "the arm is not where the history says it stopped");
}

LoopReport Loop::run() noexcept {
  LoopReport report;
  on_loop_thread = true;
  const std::int64_t cycle = options_.cycle_ns;
  std::int64_t t = options_.virtual_time ? 0 : monotonic_ns();
  const std::int64_t t0 = t;
  std::int64_t deadline = t;
  bool stop_requested = false;
  controller_.start(t);
  while (true) {
    const std::int64_t now = options_.virtual_time ? t : monotonic_ns();
    if (!options_.virtual_time && report.cycles > 0) {
      const std::int64_t latency = now - deadline;
      report.max_latency_ns = std::max(report.max_latency_ns, latency);
      report.total_latency_ns += latency;
    }
    if (stop_signal != 0 && !stop_requested) {
      stop_requested = true;
      report.stop_signal = stop_signal;
      controller_.request_stop(now, signal_name(stop_signal));
    }
    const std::size_t n = bus_.receive(inputs_.data(), inputs_.size(), now);
    for (std::size_t i = 0; i < n; ++i) {
      if (inputs_[i].is_event)
        controller_.bus_event(inputs_[i].event, now);
      else
        controller_.receive(inputs_[i].frame, now);
    }
    check_start(now, report);
    if (recorder_.failed()) controller_.history_failed(now, "the history could not be written");
    // In simulated time the history keeps pace with the steps, so that a dry run is the same
    // every time: stop-and-go waits in `holding`, a continuous stream by recorded step + lookahead.
    if (options_.virtual_time &&
        (controller_.phase() == ControllerPhase::holding ||
         (controller_.continuous() && controller_.phase() == ControllerPhase::streaming)))
      recorder_.wait_for(controller_.completed_step());
    controller_.step_recorded(recorder_.recorded());
    if (options_.hook) options_.hook->cycle(controller_, now);
    const ControllerStatus status = controller_.tick(now);
    check_start(now, report);
    flush(now, deadline + cycle, report);
    bus_.advance(now);
    ++report.cycles;
    if (status != ControllerStatus::running) {
      report.status = status;
      report.elapsed_ns = now - t0;
      break;
    }
    deadline += cycle;
    if (options_.virtual_time) {
      t = deadline;
      continue;
    }
    const std::int64_t finished = monotonic_ns();
    const std::int64_t work = finished - now;
    report.max_work_ns = std::max(report.max_work_ns, work);
    report.total_work_ns += work;
    if (finished > deadline) {  // missed at least one deadline: keep the phase, count it
      ++report.overruns;
      while (deadline <= finished) deadline += cycle;
    }
    const timespec wake{static_cast<time_t>(deadline / 1'000'000'000),
                        static_cast<long>(deadline % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr) == EINTR && stop_signal == 0) {
    }
  }
  on_loop_thread = false;
  return report;
}

}  // namespace serpentine::can
