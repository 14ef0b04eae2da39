#pragma once
// The history of a manual session (serpentine-can teleop, docs/design.md §14): its rows are the
// planner's history entries, row 0 the arrangement the session started from, so that
// `serpentine-can retract` takes the arm back along the path it was flown on, as after a plan.
//
//   meta       as a plan's run, with session = 'teleop' and plan_text the one-step plan of the
//              start (the manipulator and the drive limits; serpentine-plan 1);
//   waypoint k (the controller's step k) reached: an advance or aim inserts row j (the entry
//              it made), a retract deletes the rows above the entry it went back to;
//   events     the operator's: every refusal with the planner's reason, the dead-man, stale or
//              lost input, quick stop (kind 'teleop_<event>', the step the arm held at).
//
// The loop writes waypoint k's arrangement into a table sized before it starts, then submits;
// one thread of its own does the SQLite work, formats the operator's messages and prints them
// (so the loop neither allocates nor blocks), like HistoryWriter for a plan.

#include <semaphore.h>

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "history.hpp"
#include "runner.hpp"
#include "serpentine/plan_file.hpp"
#include "serpentine/teleop/executor.hpp"

namespace serpentine::can {

/// The one-step plan of `arm` at the arrangement (`angles`, `base`): the table of an online
/// Controller and the plan_text of a teleop history. False with `error` (what and why).
bool start_plan(const Manipulator& arm, const Angles& angles, double base, Plan& out, std::string& error);

/// The plan `retract` flies for a teleop history: the start plan's manipulator and limits, one
/// step per row (the rows' arrangements, synchronised). False with `error`.
bool teleop_rows_plan(const Plan& start, const std::vector<HistoryRow>& rows, Plan& out, std::string& error);

/// How far (counts per axis) the arm may stand past the last durable row: the stream runs up to
/// `lookahead` waypoints past it, each at most one period of the axis' maximum velocity away.
/// As text for the meta teleop_reach, and back (empty on a malformed value: no widening).
std::string teleop_reach_text(const DriveLimits& limits, double period_s, int lookahead);
std::vector<std::int64_t> teleop_reach(const std::string& text);

/// Waypoint k of a session: the planner history entry it reaches and its arrangement.
class TeleopWaypoints {
 public:
  TeleopWaypoints(const Manipulator& m, int capacity);
  int capacity() const noexcept { return static_cast<int>(entry_.size()); }
  /// Sets waypoint k (k < capacity) to where `planner` is now (its newest history entry).
  void set(int k, const Planner& planner, const Counts& targets) noexcept;
  int entry(int k) const noexcept { return entry_[static_cast<std::size_t>(k)]; }
  HistoryStep row(int k, int step) const noexcept;

 private:
  int axes_, joints_;
  std::vector<int> node_ids_;
  std::vector<int> entry_;
  std::vector<double> base_, angles_;
  std::vector<std::int64_t> targets_, zeros_;
};

class TeleopHistoryWriter final : public StepRecorder {
 public:
  /// `history` null: no history (steps are "recorded" when reached, messages still printed).
  TeleopHistoryWriter(History* history, const TeleopWaypoints& waypoints, int first_top, std::int64_t t0_ns);
  ~TeleopHistoryWriter() override;
  void start();
  void finish();

  void submit(int step, std::int64_t now_ns) noexcept override;
  int recorded() const noexcept override { return recorded_.load(std::memory_order_acquire); }
  bool failed() const noexcept override { return failed_.load(std::memory_order_acquire); }
  void wait_for(int step) noexcept override;
  /// An operator event of a period (a refusal, the dead-man, ...), at the waypoint the arm holds:
  /// told on stderr and logged in the history (consecutive repeats once, with their count).
  void event(const teleop::PeriodResult& r, int entry) noexcept;
  /// The planner history entry durable at the top of the rows.
  int top() const noexcept { return top_.load(std::memory_order_acquire); }
  std::uint64_t events_dropped() const noexcept { return dropped_.load(); }

 private:
  void main() noexcept;
  bool apply(int k) noexcept;
  void tell(const teleop::PeriodResult& r, int entry, long repeats);

  History* history_;
  const TeleopWaypoints& waypoints_;
  std::int64_t t0_ns_;
  sem_t wake_{};
  std::thread thread_;
  std::atomic<int> submitted_{-1}, recorded_{-1}, top_;
  std::atomic<bool> failed_{false}, quit_{false};
  std::atomic<std::int64_t> submitted_ns_{0};
  static constexpr std::size_t event_slots = 256;
  struct Slot {
    teleop::PeriodResult result;
    int entry = 0;
  };
  std::vector<Slot> events_ = std::vector<Slot>(event_slots);
  std::atomic<std::uint64_t> events_head_{0}, events_tail_{0}, dropped_{0};
  std::string last_told_;
  long repeats_ = 0;
  teleop::PeriodResult last_result_{};
  int last_entry_ = 0;
};

}  // namespace serpentine::can
