#pragma once
// The history of serpentine-can: an embedded SQLite database (journal_mode=WAL,
// synchronous=FULL) with one row per completed step, committed durably before the next step
// starts, so that after a crash or kill -9 at any moment it holds the steps completed and
// nothing else (at most the very last completed step is missing, if the process died between
// "every axis reached its target" and the commit; the arm then stands at that step or on the
// way to it, and `retract` starts by moving to the last recorded row).
//
// Schema (version 1), readable with Python's stdlib sqlite3:
//
//   meta(key TEXT PRIMARY KEY, value TEXT)      -- one row per key:
//       schema = 'serpentine-history', schema_version = '1', plan_path, plan_sha256 (hex of
//       the plan file's bytes, computed here: sha256.hpp), plan_text (the whole plan file), plan_steps, axes,
//       sections, node_ids (space-separated, axis order), created_unix_s, session ('teleop' when
//       written by serpentine-can teleop: the steps are its history entries, plan_text the
//       start; teleop_reach: per axis, how far past the last row the arm may stand),
//       dry_run ('1' when written by --dry-run: simulated steps, which a run or retract on a
//       real bus refuses; '0' or absent: the arm's own)
//   steps(step INTEGER PRIMARY KEY,             -- plan step index; 0 = the start
//         time_unix_s REAL,                     -- when every axis had reported target reached
//         elapsed_s REAL,                       -- since the run began (monotonic clock)
//         duration_s REAL,                      -- the step's planned duration
//         base_mm REAL)                         -- the arrangement's base displacement
//   step_axes(step, axis, node_id, target, velocity, acceleration)   -- PRIMARY KEY (step, axis)
//         axis 0..3N-1 the cables section-major, 3N the feed; target 0x607A (counts, absolute),
//         velocity 0x6081 (counts/s) and acceleration 0x6083 = 0x6084 (counts/s^2) of the step
//   step_joints(step, joint, alpha_rad, theta_rad)                    -- PRIMARY KEY (step, joint)
//   events(id INTEGER PRIMARY KEY, time_unix_s REAL, kind TEXT, step INTEGER, detail TEXT)
//         run / retract start and end, faults in words (informational)
//
// A step's rows (steps + step_axes + step_joints) are written in one transaction; `retract`
// deletes them the same way, newest first, after the arm has arrived at the row before. `run`
// refuses a history that holds a step beyond 0 (retract it first) or the start of another
// plan; the start of the same plan is kept until the new run reaches it again. `retract`
// requires the rows to be steps 0, 1, ..., m with none missing.
//
// A damaged file (a corrupted page) is refused when opened, before anything moves: `open` runs
// PRAGMA quick_check. Text from the file shown in messages is escaped and cut (excerpt()).
//
// One process at a time: `open` takes an exclusive flock(2) on the database file for as long as
// the History lives (flock and SQLite's own fcntl locks do not interact), so a second run or
// retract on the same file is refused at once.
//
// This class is the only writer of the schema: the executable uses it directly and Python binds
// it (serpentine._core.history, cpp/src/python/bind_history.cpp; serpentine.can.history wraps
// it), so both faces take the same lock, the same durability settings, the same quick_check and
// the same dry-run marking, and write the same rows.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "serpentine/plan_file.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace serpentine::can {

inline constexpr const char* history_schema_name = "serpentine-history";
inline constexpr int history_schema_version = 1;

/// One recorded step, as `retract` reads it.
struct HistoryRow {
  int step = 0;
  double base_mm = 0;
  std::vector<std::int64_t> targets;  ///< per axis
  std::vector<double> angles;         ///< alpha_1, theta_1, ... of every joint (step_joints)
};

/// An informational event row.
struct HistoryEvent {
  double time_unix_s = 0;
  std::string kind;
  int step = -1;  ///< -1: none (NULL)
  std::string detail;
};

/// What the meta rows of a run say about its plan (sha256 is computed from `plan_text`).
struct HistoryRun {
  std::string plan_path, plan_text;
  int plan_steps = 0, sections = 0;
  std::vector<int> node_ids;  ///< per axis
  std::string session;        ///< meta session: "" a plan's run, "teleop" a manual session's
  std::string reach;          ///< meta teleop_reach: per axis, counts the arm may be past the last row
};

/// The rows of one step as plain arrays (a Plan's rows, or numpy rows from Python): the axes'
/// node ids, targets, velocities and accelerations, and alpha_1, theta_1, ... of every joint.
struct HistoryStep {
  int step = 0;
  double duration_s = 0, base_mm = 0;
  int axes = 0, joints = 0;
  const int* node_ids = nullptr;
  const std::int64_t* target = nullptr;
  const std::int64_t* velocity = nullptr;
  const std::int64_t* acceleration = nullptr;
  const double* angles = nullptr;  ///< 2 x joints
};

/// The meta of a run of `plan`, read from `plan_path` as `plan_text`.
HistoryRun history_run(const Plan& plan, const std::string& plan_path, const std::string& plan_text);
/// Step `step` of `plan`, pointing into its rows (valid while `plan` is).
HistoryStep history_step(const Plan& plan, int step) noexcept;

class History {
 public:
  /// Opens the database (creating it if needed when `create`; `retract` does not), takes the
  /// exclusive lock, checks it is intact (PRAGMA quick_check), sets WAL and synchronous=FULL,
  /// creates the schema. Null with `error` set on failure, when the file is missing and not to
  /// be created, when another process holds the lock, when the file is damaged, or when it is
  /// another program's database.
  static std::unique_ptr<History> open(const std::string& path, std::string& error, bool create = true);
  ~History();
  History(const History&) = delete;
  History& operator=(const History&) = delete;

  const std::string& path() const noexcept { return path_; }

  // --- setup time (allocates, reports errors as text) -----------------------------------------

  /// Step indices recorded, ascending.
  bool steps(std::vector<int>& out, std::string& error);
  bool rows(std::vector<HistoryRow>& out, std::string& error);
  bool events(std::vector<HistoryEvent>& out, std::string& error);
  /// Empty when the key is absent.
  std::string meta(const std::string& key);
  /// Starts a run: writes the meta rows of this plan (meta dry_run = '1' when `dry_run`: the
  /// steps will be simulated ones) and deletes every step row, except with `keep_start` the row
  /// of step 0 (the same plan's start, replaced when this run reaches it).
  bool begin_run(const HistoryRun& run, bool keep_start, bool dry_run, std::string& error);
  bool begin_run(const Plan& plan, const std::string& plan_path, const std::string& plan_text,
                 bool keep_start, bool dry_run, std::string& error) {
    return begin_run(history_run(plan, plan_path, plan_text), keep_start, dry_run, error);
  }
  /// Meta dry_run = '1': the rows are a --dry-run's, not the arm's.
  bool dry_run() { return meta("dry_run") == "1"; }
  bool log_event(const char* kind, int step, const std::string& detail);
  /// PRAGMA values of this connection, for tests and the start-up report.
  std::string pragma(const char* name);

  // --- the writer thread: prepared statements, no allocation by this code --------------------

  /// Writes the rows of a step in one transaction, replacing a row of that step (durable when
  /// true is returned).
  bool insert_step(const HistoryStep& row, double time_unix_s, double elapsed_s) noexcept;
  bool insert_step(const Plan& plan, int step, double time_unix_s, double elapsed_s) noexcept {
    return insert_step(history_step(plan, step), time_unix_s, elapsed_s);
  }
  /// Deletes step `step` in one transaction.
  bool delete_step(int step) noexcept;
  /// The SQLite message of the last failure.
  const char* last_error() const noexcept;

 private:
  History() = default;
  bool exec(const char* sql, std::string& error);
  bool intact(std::string& error);
  bool prepare_all(std::string& error);
  bool run(sqlite3_stmt* statement) noexcept;

  std::string path_;
  int lock_fd_ = -1;  ///< holds the flock; closed after the database
  sqlite3* db_ = nullptr;
  sqlite3_stmt* begin_ = nullptr;
  sqlite3_stmt* commit_ = nullptr;
  sqlite3_stmt* rollback_ = nullptr;
  sqlite3_stmt* insert_step_ = nullptr;
  sqlite3_stmt* insert_axis_ = nullptr;
  sqlite3_stmt* insert_joint_ = nullptr;
  sqlite3_stmt* delete_step_ = nullptr;
  sqlite3_stmt* delete_axes_ = nullptr;
  sqlite3_stmt* delete_joints_ = nullptr;
};

}  // namespace serpentine::can
