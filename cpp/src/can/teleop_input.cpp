#include "teleop_input.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>

#include "runner.hpp"
#include "serpentine/teleop/input_log.hpp"
#include "serpentine/teleop/replay.hpp"

namespace serpentine::can {

using teleop::Command;

namespace {

bool starts_with(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

double seconds_since(std::int64_t t0_ns) noexcept { return (monotonic_ns() - t0_ns) * 1e-9; }

}  // namespace

std::unique_ptr<TeleopInput> TeleopInput::open(const std::string& spec, const teleop::GamepadMap* map,
                                               double period_s, std::string& error) {
  std::unique_ptr<TeleopInput> in(new TeleopInput());
  in->period_s_ = period_s;
  const bool js = starts_with(spec, "js:"), evdev = starts_with(spec, "evdev:");
  if (js || evdev) {
    const std::string device = spec.substr(js ? 3 : 6);
    in->kind_ = js ? Kind::js : Kind::evdev;
    in->fd_ = ::open(device.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (in->fd_ < 0) {
      error = "--input " + spec + ": cannot open " + device + ": " + std::strerror(errno) +
              " (expected a gamepad's " + (js ? "/dev/input/jsN" : "/dev/input/eventN") +
              ", readable by this user: the input group)";
      return nullptr;
    }
    in->pad_ = std::make_unique<teleop::GamepadState>(
        map ? *map : (js ? teleop::GamepadMap::xbox_js() : teleop::GamepadMap::xbox_evdev()));
    in->description_ = std::string(js ? "joystick " : "evdev ") + device;
    return in;
  }
  struct stat st {};
  const bool stdin_pipe = spec == "-";
  if (!stdin_pipe && ::stat(spec.c_str(), &st) != 0) {
    error = "--input " + spec + ": " + std::strerror(errno) +
            " (expected FILE.jsonl, - for standard input, js:/dev/input/jsN or evdev:/dev/input/eventN)";
    return nullptr;
  }
  if (stdin_pipe || S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode) || S_ISCHR(st.st_mode)) {
    in->kind_ = Kind::pipe;
    in->fd_ = stdin_pipe ? ::dup(STDIN_FILENO) : ::open(spec.c_str(), O_RDONLY | O_CLOEXEC);
    if (in->fd_ < 0) {
      error = "--input " + spec + ": cannot open it: " + std::strerror(errno);
      return nullptr;
    }
    in->description_ = stdin_pipe ? "standard input" : "pipe " + spec;
    return in;
  }
  try {
    in->log_ = teleop::read_input_log_file(spec);
  } catch (const teleop::InputLogError& e) {
    error = std::string("--input: ") + e.what();
    return nullptr;
  }
  if (in->log_.empty()) {
    error = "--input " + spec + ": the input log holds no sample (expected one JSON object per line)";
    return nullptr;
  }
  try {
    in->log_periods_ = teleop::replay_periods(in->log_, period_s);
  } catch (const std::invalid_argument& e) {
    error = std::string("--input ") + spec + ": " + e.what();
    return nullptr;
  }
  in->log_t0_ = in->log_.front().t;
  in->description_ = "input log " + spec + " (" + std::to_string(in->log_.size()) + " samples)";
  return in;
}

TeleopInput::~TeleopInput() {
  stop();
  if (fd_ >= 0) ::close(fd_);
}

void TeleopInput::start(std::int64_t t0_ns) {
  t0_ns_ = t0_ns;
  if (!live() || thread_.joinable()) return;
  sigset_t previous;
  block_stop_signals(previous);  // the stop signals belong to the loop's thread
  thread_ = std::thread([this] { kind_ == Kind::pipe ? read_lines() : read_device(); });
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
}

void TeleopInput::stop() {
  quit_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

TeleopInput::State TeleopInput::sample(long k, std::int64_t now_ns, double& now, Command& out) noexcept {
  if (!live()) {
    now = teleop::period_start(log_t0_, k, period_s_);
    if (k >= log_periods_) return State::ended;
    while (next_ + 1 < log_.size() && log_[next_ + 1].t <= now + teleop::replay_slack * period_s_) ++next_;
    out = log_[next_];
    return State::fresh;
  }
  now = (now_ns - t0_ns_) * 1e-9;  // the clock the reader stamps its samples with
  if (mutex_.try_lock()) {         // the reader holds it for a copy: never wait for it
    if (has_sample_) latest_ = shared_, has_latest_ = true;
    mutex_.unlock();
  }
  if (gone_.load(std::memory_order_acquire)) return State::gone;
  if (!has_latest_) return State::none_yet;
  out = latest_;
  return State::fresh;
}

void TeleopInput::post(const Command& c) noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  shared_ = c;
  has_sample_ = true;
}

void TeleopInput::lose(const char* why) noexcept {
  std::snprintf(why_, sizeof why_, "%s: %s", description_.c_str(), why);
  gone_.store(true, std::memory_order_release);
}

// A pipe: lines as they come, each stamped with its arrival; a bad line ends the input (the
// operator's program is broken: halting is the only safe reading of it).
void TeleopInput::read_lines() noexcept {
  try {
    teleop::InputLogReader reader(description_);
    std::string pending;
    char buffer[4096];
    while (!quit_.load(std::memory_order_acquire)) {
      pollfd p{fd_, POLLIN, 0};
      const int ready = ::poll(&p, 1, 20);
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0) continue;
      const ssize_t n = ::read(fd_, buffer, sizeof buffer);
      if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
      if (n <= 0) {
        lose(n == 0 ? "end of input (the pipe was closed)" : std::strerror(errno));
        return;
      }
      pending.append(buffer, static_cast<std::size_t>(n));
      for (std::size_t eol; (eol = pending.find('\n')) != std::string::npos;) {
        const std::string line = pending.substr(0, eol);
        pending.erase(0, eol + 1);
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        Command c = reader.read_line(line);
        c.t = seconds_since(t0_ns_);  // the pipe's own t says when it was written, not when it came
        post(c);
      }
    }
  } catch (const std::exception& e) {
    lose(e.what());
  }
}

// A gamepad: every event applied to the pad's state; alive while poll(2) says so.
void TeleopInput::read_device() noexcept {
  std::uint8_t buffer[64 * 24];
  std::size_t held = 0;
  const int timeout_ms = std::max(1, static_cast<int>(period_s_ * 1000 / 4));
  while (!quit_.load(std::memory_order_acquire)) {
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, timeout_ms);
    if (ready < 0 && errno != EINTR) {
      lose(std::strerror(errno));
      return;
    }
    if (ready > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL))) {
      lose("the device is gone (unplugged?)");
      return;
    }
    if (ready > 0) {
      const ssize_t n = ::read(fd_, buffer + held, sizeof buffer - held);
      if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
        lose(n == 0 ? "end of file (the device is gone)" : std::strerror(errno));  // ENODEV: unplugged
        return;
      }
      if (n > 0) {
        held += static_cast<std::size_t>(n);
        const std::size_t used =
            kind_ == Kind::js ? pad_->apply_js_bytes(buffer, held) : pad_->apply_evdev_bytes(buffer, held);
        std::memmove(buffer, buffer + used, held - used);
        held -= used;
      }
    }
    post(pad_->command(seconds_since(t0_ns_)));  // the pad's state, confirmed now
  }
}

// ---------------------------------------------------------------------------------------------

bool TeleopRecord::open(const std::string& path, std::string& error) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) {
    error = "--record " + path + ": cannot write (" + std::strerror(errno) + ")";
    return false;
  }
  buffer_.resize(1 << 20);
  std::setvbuf(file_, buffer_.data(), _IOFBF, buffer_.size());
  return true;
}

TeleopRecord::~TeleopRecord() {
  std::string ignored;
  close(ignored);
}

void TeleopRecord::write(const Command& c) noexcept {
  if (!file_) return;
  const bool same = c.t == last_.t && c.yaw == last_.yaw && c.pitch == last_.pitch && c.feed == last_.feed &&
                    c.enable == last_.enable && c.quick_stop == last_.quick_stop && c.aim == last_.aim;
  if (any_ && same) return;  // the same sample, used again
  char line[teleop::input_log_line_max + 1];
  const std::size_t n = teleop::format_input_log_line(c, line, sizeof line);
  line[n] = '\n';
  std::fwrite(line, 1, n + 1, file_);
  last_ = c, any_ = true;
  ++lines_;
}

bool TeleopRecord::close(std::string& error) {
  if (!file_) return true;
  const bool ok = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok) error = std::string("--record: cannot write: ") + std::strerror(errno);
  return ok;
}

}  // namespace serpentine::can
