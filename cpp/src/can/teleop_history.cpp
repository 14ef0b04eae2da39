#include "teleop_history.hpp"

#include <pthread.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "serpentine/plan_writer.hpp"

namespace serpentine::can {

bool start_plan(const Manipulator& arm, const Angles& angles, double base, Plan& out, std::string& error) {
  out = Plan{};
  PlanError e = set_plan_manipulator(arm, 1e-3, out);
  StepAngles row(1, 2 * arm.sections());
  for (int j = 0; j < arm.sections(); ++j) row(0, 2 * j) = angles(j, 0), row(0, 2 * j + 1) = angles(j, 1);
  if (e.ok()) e = set_arrangements(out, row, Eigen::VectorXd::Constant(1, base));
  if (!e.ok()) error = "the start of the session: " + e.what();
  return e.ok();
}

bool teleop_rows_plan(const Plan& start, const std::vector<HistoryRow>& rows, Plan& out, std::string& error) {
  const int joints = start.manipulator.sections(), n = static_cast<int>(rows.size());
  StepAngles angles(n, 2 * joints);
  Eigen::VectorXd base(n);
  for (int i = 0; i < n; ++i) {
    const HistoryRow& row = rows[static_cast<std::size_t>(i)];
    if (static_cast<int>(row.angles.size()) != 2 * joints) {
      error = "row for step " + std::to_string(row.step) + " has " + std::to_string(row.angles.size() / 2) +
              " joints, the manipulator " + std::to_string(joints);
      return false;
    }
    for (int c = 0; c < 2 * joints; ++c) angles(i, c) = row.angles[static_cast<std::size_t>(c)];
    base[i] = row.base_mm;
  }
  out = Plan{};
  out.manipulator_entries = start.manipulator_entries;
  out.manipulator = start.manipulator;
  out.limits = start.limits;
  const PlanError e = set_arrangements(out, angles, base);
  if (!e.ok()) error = "the teleop rows: " + e.what();
  return e.ok();
}

std::string teleop_reach_text(const DriveLimits& limits, double period_s, int lookahead) {
  std::string text;
  for (Eigen::Index a = 0; a < limits.max_velocity.size(); ++a) {
    const double reach = std::ceil(static_cast<double>(limits.max_velocity[a]) * period_s) * (lookahead + 1);
    text += (a ? " " : "") + std::to_string(static_cast<std::int64_t>(reach));
  }
  return text;
}

std::vector<std::int64_t> teleop_reach(const std::string& text) {
  std::vector<std::int64_t> out;
  std::istringstream in(text);
  for (std::int64_t v; in >> v;) out.push_back(v < 0 ? 0 : v);
  return in.eof() ? out : std::vector<std::int64_t>{};
}

// ---------------------------------------------------------------------------------------------

TeleopWaypoints::TeleopWaypoints(const Manipulator& m, int capacity)
    : axes_(m.axes()),
      joints_(m.sections()),
      node_ids_(m.node_id.data(), m.node_id.data() + m.axes()),
      entry_(static_cast<std::size_t>(capacity), 0),
      base_(static_cast<std::size_t>(capacity), 0.0),
      angles_(static_cast<std::size_t>(capacity) * 2 * m.sections(), 0.0),
      targets_(static_cast<std::size_t>(capacity) * m.axes(), 0),
      zeros_(static_cast<std::size_t>(m.axes()), 0) {}

void TeleopWaypoints::set(int k, const Planner& planner, const Counts& targets) noexcept {
  const auto i = static_cast<std::size_t>(k);
  entry_[i] = planner.history_size() - 1;
  base_[i] = planner.base();
  const Angles& a = planner.angles();
  for (int j = 0; j < joints_; ++j) {
    angles_[i * 2 * joints_ + 2 * j] = a(j, 0);
    angles_[i * 2 * joints_ + 2 * j + 1] = a(j, 1);
  }
  for (int x = 0; x < axes_; ++x) targets_[i * axes_ + x] = targets[x];
}

HistoryStep TeleopWaypoints::row(int k, int step) const noexcept {
  const auto i = static_cast<std::size_t>(k);
  HistoryStep r;
  r.step = step;
  r.base_mm = base_[i];
  r.axes = axes_, r.joints = joints_;
  r.node_ids = node_ids_.data();
  r.target = targets_.data() + i * axes_;
  r.velocity = r.acceleration = zeros_.data();  // cyclic synchronous position: no step profile
  r.angles = angles_.data() + i * 2 * joints_;
  return r;
}

// ---------------------------------------------------------------------------------------------

TeleopHistoryWriter::TeleopHistoryWriter(History* history, const TeleopWaypoints& waypoints, int first_top,
                                         std::int64_t t0_ns)
    : history_(history), waypoints_(waypoints), t0_ns_(t0_ns), top_(first_top) {
  sem_init(&wake_, 0, 0);
  last_told_.reserve(512);
}

TeleopHistoryWriter::~TeleopHistoryWriter() {
  finish();
  sem_destroy(&wake_);
}

void TeleopHistoryWriter::start() {
  sigset_t previous;
  block_stop_signals(previous);
  thread_ = std::thread([this] { main(); });
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
}

void TeleopHistoryWriter::finish() {
  if (!thread_.joinable()) return;
  quit_.store(true, std::memory_order_release);
  sem_post(&wake_);
  thread_.join();
}

void TeleopHistoryWriter::submit(int step, std::int64_t now_ns) noexcept {
  submitted_ns_.store(now_ns, std::memory_order_relaxed);
  submitted_.store(step, std::memory_order_release);
  sem_post(&wake_);
}

void TeleopHistoryWriter::wait_for(int step) noexcept {
  while (recorded() < step && !failed()) {
    timespec pause{0, 100'000};
    nanosleep(&pause, nullptr);
  }
}

void TeleopHistoryWriter::event(const teleop::PeriodResult& r, int entry) noexcept {
  const std::uint64_t tail = events_tail_.load(std::memory_order_relaxed);
  if (tail - events_head_.load(std::memory_order_acquire) >= event_slots) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  Slot& slot = events_[tail % event_slots];
  slot.result = r;
  slot.entry = entry;
  events_tail_.store(tail + 1, std::memory_order_release);
  sem_post(&wake_);
}

// Waypoint k reached: its row in, or the rows above it out. A waypoint whose entry is more than
// one above the top follows pushes the stream found equal to the last (the axes' targets the
// same to the count): those entries get its arrangement, which is theirs to the count.
bool TeleopHistoryWriter::apply(int k) noexcept {
  const int j = waypoints_.entry(k), top = top_.load(std::memory_order_relaxed);
  if (!history_) {
    top_.store(j, std::memory_order_release);
    return true;
  }
  const double elapsed = (submitted_ns_.load(std::memory_order_relaxed) - t0_ns_) * 1e-9;
  bool ok = true;
  if (j > top || k == 0) {
    for (int row = k == 0 ? j : top + 1; ok && row <= j; ++row)
      ok = history_->insert_step(waypoints_.row(k, row), unix_now(), elapsed);
  } else {
    for (int row = top; ok && row > j; --row) ok = history_->delete_step(row);
  }
  if (!ok) {
    say("history: step %d could not be recorded: %s", j, history_->last_error());
    failed_.store(true, std::memory_order_release);
    return false;
  }
  top_.store(j, std::memory_order_release);
  return true;
}

void TeleopHistoryWriter::tell(const teleop::PeriodResult& r, int entry, long repeats) {
  std::string words = teleop::describe(r);
  if (repeats > 1) words += " (" + std::to_string(repeats) + " periods)";
  say("teleop: t = %.3f s at step %d: %s", r.time, entry, words.c_str());
  if (history_)
    history_->log_event((std::string("teleop_") + teleop::event_name(r.event)).c_str(), entry, words);
}

void TeleopHistoryWriter::main() noexcept {
  int done = -1;
  while (true) {
    while (sem_wait(&wake_) != 0 && errno == EINTR) {
    }
    const int step = submitted_.load(std::memory_order_acquire);
    while (done < step && !failed()) {
      if (!apply(done + 1)) break;
      recorded_.store(++done, std::memory_order_release);
    }
    try {  // the operator's events: a repeated refusal (the stick held into a limit) told once
      std::uint64_t head = events_head_.load(std::memory_order_relaxed);
      while (head < events_tail_.load(std::memory_order_acquire)) {
        const Slot& slot = events_[head % event_slots];
        const std::string words = teleop::describe(slot.result);
        if (words == last_told_ && slot.entry == last_entry_) {
          ++repeats_;
        } else {
          if (repeats_ > 1) tell(last_result_, last_entry_, repeats_);
          tell(slot.result, slot.entry, 1);
          last_told_ = words, last_result_ = slot.result, last_entry_ = slot.entry, repeats_ = 1;
        }
        events_head_.store(++head, std::memory_order_release);
      }
    } catch (const std::exception&) {  // out of memory for a message: the motion is unaffected
    }
    const bool quit = quit_.load(std::memory_order_acquire);
    if (quit && (submitted_.load(std::memory_order_acquire) <= done || failed()) &&
        events_head_.load() == events_tail_.load()) {
      if (repeats_ > 1) tell(last_result_, last_entry_, repeats_);
      break;
    }
  }
}

}  // namespace serpentine::can
