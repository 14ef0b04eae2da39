#include "history.hpp"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>

#include "sha256.hpp"

namespace serpentine::can {

namespace {

constexpr const char* schema_sql = R"sql(
CREATE TABLE IF NOT EXISTS meta (
  key TEXT PRIMARY KEY,
  value TEXT NOT NULL
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS steps (
  step INTEGER PRIMARY KEY,
  time_unix_s REAL NOT NULL,
  elapsed_s REAL NOT NULL,
  duration_s REAL NOT NULL,
  base_mm REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS step_axes (
  step INTEGER NOT NULL REFERENCES steps(step),
  axis INTEGER NOT NULL,
  node_id INTEGER NOT NULL,
  target INTEGER NOT NULL,
  velocity INTEGER NOT NULL,
  acceleration INTEGER NOT NULL,
  PRIMARY KEY (step, axis)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS step_joints (
  step INTEGER NOT NULL REFERENCES steps(step),
  joint INTEGER NOT NULL,
  alpha_rad REAL NOT NULL,
  theta_rad REAL NOT NULL,
  PRIMARY KEY (step, joint)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS events (
  id INTEGER PRIMARY KEY,
  time_unix_s REAL NOT NULL,
  kind TEXT NOT NULL,
  step INTEGER,
  detail TEXT NOT NULL
);
)sql";

double unix_now() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<double>(t.tv_sec) + t.tv_nsec * 1e-9;
}

}  // namespace

std::unique_ptr<History> History::open(const std::string& path, std::string& error, bool create) {
  std::unique_ptr<History> h(new History);
  h->path_ = path;
  // Opened before SQLite's connection and closed after it (closing any descriptor of the file
  // would drop the process's fcntl locks, SQLite's included).
  h->lock_fd_ = ::open(path.c_str(), O_RDWR | O_CLOEXEC | (create ? O_CREAT : 0), 0644);
  if (h->lock_fd_ < 0) {
    error = errno == ENOENT && !create
                ? "history '" + path + "' does not exist (nothing was recorded there, so nothing to retract)"
                : "cannot open the history '" + path + "': " + std::strerror(errno);
    return nullptr;
  }
  if (flock(h->lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    error = errno == EWOULDBLOCK
                ? "history '" + path +
                      "' is in use by another process (a run or retract on it is still going): refusing "
                      "to share it"
                : "history '" + path + "': cannot lock it: " + std::strerror(errno);
    return nullptr;
  }
  if (sqlite3_open_v2(path.c_str(), &h->db_,
                      SQLITE_OPEN_READWRITE | (create ? SQLITE_OPEN_CREATE : 0) | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    error = "cannot open the history '" + path + "': " + (h->db_ ? sqlite3_errmsg(h->db_) : "out of memory");
    return nullptr;
  }
  sqlite3_busy_timeout(h->db_, 2000);
  // A damaged page must be found now, before anything moves, not when a step cannot be recorded.
  if (!h->intact(error)) return nullptr;
  if (!h->exec("PRAGMA journal_mode=WAL", error) || !h->exec("PRAGMA synchronous=FULL", error) ||
      !h->exec(schema_sql, error))
    return nullptr;
  if (h->pragma("journal_mode") != "wal") {
    error = "history '" + path + "': cannot switch to WAL mode (journal_mode is " +
            h->pragma("journal_mode") + ")";
    return nullptr;
  }
  const std::string schema = h->meta("schema");
  if (!schema.empty() && schema != history_schema_name) {
    error = "history '" + path + "' is not a serpentine history (meta schema = '" + excerpt(schema) + "')";
    return nullptr;
  }
  const std::string version = h->meta("schema_version");
  if (!version.empty() && version != std::to_string(history_schema_version)) {
    error = "history '" + path + "' has schema version " + excerpt(version) +
            "; this program writes version " + std::to_string(history_schema_version);
    return nullptr;
  }
  if (!h->prepare_all(error)) return nullptr;
  return h;
}

History::~History() {
  for (sqlite3_stmt* s : {begin_, commit_, rollback_, insert_step_, insert_axis_, insert_joint_, delete_step_,
                          delete_axes_, delete_joints_})
    sqlite3_finalize(s);
  if (db_) sqlite3_close(db_);
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

bool History::intact(std::string& error) {
  sqlite3_stmt* s = nullptr;
  std::string problems;
  int rc = sqlite3_prepare_v2(db_, "PRAGMA quick_check(3)", -1, &s, nullptr);
  while (rc == SQLITE_OK && (rc = sqlite3_step(s)) == SQLITE_ROW) {
    const unsigned char* text = sqlite3_column_text(s, 0);
    const std::string line = text ? reinterpret_cast<const char*>(text) : "";
    if (line != "ok") problems += (problems.empty() ? "" : "; ") + line;
    rc = SQLITE_OK;
  }
  const std::string why = rc == SQLITE_DONE || rc == SQLITE_OK ? problems : sqlite3_errmsg(db_);
  sqlite3_finalize(s);
  if (why.empty()) return true;
  error = "history '" + path_ + "' is damaged (SQLite quick_check: " + excerpt(why, 160) +
          "): refusing to use it; keep it for inspection and use another history file";
  return false;
}

bool History::exec(const char* sql, std::string& error) {
  char* message = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &message) != SQLITE_OK) {
    error = "history '" + path_ + "': " + (message ? message : sqlite3_errmsg(db_));
    sqlite3_free(message);
    return false;
  }
  return true;
}

bool History::prepare_all(std::string& error) {
  const struct {
    sqlite3_stmt** statement;
    const char* sql;
  } all[] = {
      {&begin_, "BEGIN IMMEDIATE"},
      {&commit_, "COMMIT"},
      {&rollback_, "ROLLBACK"},
      {&insert_step_,
       "INSERT INTO steps(step, time_unix_s, elapsed_s, duration_s, base_mm) VALUES (?, ?, ?, ?, ?)"},
      {&insert_axis_,
       "INSERT INTO step_axes(step, axis, node_id, target, velocity, acceleration) VALUES (?, ?, ?, ?, ?, "
       "?)"},
      {&insert_joint_, "INSERT INTO step_joints(step, joint, alpha_rad, theta_rad) VALUES (?, ?, ?, ?)"},
      {&delete_step_, "DELETE FROM steps WHERE step = ?"},
      {&delete_axes_, "DELETE FROM step_axes WHERE step = ?"},
      {&delete_joints_, "DELETE FROM step_joints WHERE step = ?"},
  };
  for (const auto& s : all)
    if (sqlite3_prepare_v3(db_, s.sql, -1, SQLITE_PREPARE_PERSISTENT, s.statement, nullptr) != SQLITE_OK) {
      error = "history '" + path_ + "': " + sqlite3_errmsg(db_);
      return false;
    }
  return true;
}

std::string History::pragma(const char* name) {
  const std::string sql = std::string("PRAGMA ") + name;
  sqlite3_stmt* s = nullptr;
  std::string value;
  if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &s, nullptr) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW) {
    const unsigned char* text = sqlite3_column_text(s, 0);
    value = text ? reinterpret_cast<const char*>(text) : "";
  }
  sqlite3_finalize(s);
  return value;
}

std::string History::meta(const std::string& key) {
  sqlite3_stmt* s = nullptr;
  std::string value;
  if (sqlite3_prepare_v2(db_, "SELECT value FROM meta WHERE key = ?", -1, &s, nullptr) == SQLITE_OK) {
    sqlite3_bind_text(s, 1, key.c_str(), -1, SQLITE_TRANSIENT);
    if (sqlite3_step(s) == SQLITE_ROW) {  // the whole value, NUL bytes and all (shown escaped)
      const unsigned char* text = sqlite3_column_text(s, 0);
      if (text) value.assign(reinterpret_cast<const char*>(text), sqlite3_column_bytes(s, 0));
    }
  }
  sqlite3_finalize(s);
  return value;
}

bool History::steps(std::vector<int>& out, std::string& error) {
  out.clear();
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT step FROM steps ORDER BY step", -1, &s, nullptr) != SQLITE_OK) {
    error = sqlite3_errmsg(db_);
    return false;
  }
  int rc;
  while ((rc = sqlite3_step(s)) == SQLITE_ROW) out.push_back(sqlite3_column_int(s, 0));
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) {
    error = sqlite3_errmsg(db_);
    return false;
  }
  return true;
}

bool History::rows(std::vector<HistoryRow>& out, std::string& error) {
  out.clear();
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT step, base_mm FROM steps ORDER BY step", -1, &s, nullptr) !=
      SQLITE_OK) {
    error = sqlite3_errmsg(db_);
    return false;
  }
  int rc;
  while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
    HistoryRow row;
    row.step = sqlite3_column_int(s, 0);
    row.base_mm = sqlite3_column_double(s, 1);
    out.push_back(row);
  }
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) {
    error = std::string("reading the steps: ") + sqlite3_errmsg(db_);
    out.clear();
    return false;
  }
  if (sqlite3_prepare_v2(db_, "SELECT axis, target FROM step_axes WHERE step = ? ORDER BY axis", -1, &s,
                         nullptr) != SQLITE_OK) {
    error = sqlite3_errmsg(db_);
    return false;
  }
  for (HistoryRow& row : out) {
    sqlite3_reset(s);
    sqlite3_bind_int(s, 1, row.step);
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
      const int axis = sqlite3_column_int(s, 0);
      if (axis != static_cast<int>(row.targets.size())) {
        error = "step " + std::to_string(row.step) + ": axis rows are not 0, 1, 2, ...";
        sqlite3_finalize(s);
        return false;
      }
      row.targets.push_back(sqlite3_column_int64(s, 1));
    }
    if (rc != SQLITE_DONE) {
      error = "reading the axes of step " + std::to_string(row.step) + ": " + sqlite3_errmsg(db_);
      sqlite3_finalize(s);
      out.clear();
      return false;
    }
  }
  sqlite3_finalize(s);
  if (sqlite3_prepare_v2(db_, "SELECT alpha_rad, theta_rad FROM step_joints WHERE step = ? ORDER BY joint",
                         -1, &s, nullptr) != SQLITE_OK) {
    error = sqlite3_errmsg(db_);
    return false;
  }
  for (HistoryRow& row : out) {
    sqlite3_reset(s);
    sqlite3_bind_int(s, 1, row.step);
    while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
      row.angles.push_back(sqlite3_column_double(s, 0));
      row.angles.push_back(sqlite3_column_double(s, 1));
    }
    if (rc != SQLITE_DONE) {
      error = "reading the joints of step " + std::to_string(row.step) + ": " + sqlite3_errmsg(db_);
      sqlite3_finalize(s);
      out.clear();
      return false;
    }
  }
  sqlite3_finalize(s);
  return true;
}

HistoryRun history_run(const Plan& plan, const std::string& plan_path, const std::string& plan_text) {
  HistoryRun run{plan_path, plan_text, plan.steps(), plan.manipulator.sections(), {}, {}, {}};
  for (int a = 0; a < plan.manipulator.axes(); ++a) run.node_ids.push_back(plan.manipulator.node_id[a]);
  return run;
}

HistoryStep history_step(const Plan& plan, int step) noexcept {
  HistoryStep row;
  row.step = step;
  row.duration_s = plan.duration[step];
  row.base_mm = plan.base[step];
  row.axes = plan.manipulator.axes();
  row.joints = plan.manipulator.sections();
  row.node_ids = plan.manipulator.node_id.data();
  row.target = plan.target.row(step).data();  // row-major: a step's row is contiguous
  row.velocity = plan.velocity.row(step).data();
  row.acceleration = plan.acceleration.row(step).data();
  row.angles = plan.angles.row(step).data();
  return row;
}

bool History::events(std::vector<HistoryEvent>& out, std::string& error) {
  out.clear();
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT time_unix_s, kind, step, detail FROM events ORDER BY id", -1, &s,
                         nullptr) != SQLITE_OK) {
    error = sqlite3_errmsg(db_);
    return false;
  }
  const auto text = [&](int column) {
    const unsigned char* t = sqlite3_column_text(s, column);
    return t ? std::string(reinterpret_cast<const char*>(t), sqlite3_column_bytes(s, column)) : std::string();
  };
  int rc;
  while ((rc = sqlite3_step(s)) == SQLITE_ROW)
    out.push_back({sqlite3_column_double(s, 0), text(1),
                   sqlite3_column_type(s, 2) == SQLITE_NULL ? -1 : sqlite3_column_int(s, 2), text(3)});
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) {
    error = std::string("reading the events: ") + sqlite3_errmsg(db_);
    return false;
  }
  return true;
}

bool History::begin_run(const HistoryRun& run, bool keep_start, bool dry_run, std::string& error) {
  if (!exec("BEGIN IMMEDIATE", error)) return false;
  std::ostringstream ids;
  for (std::size_t a = 0; a < run.node_ids.size(); ++a) ids << (a ? " " : "") << run.node_ids[a];
  std::vector<std::pair<const char*, std::string>> entries = {
      {"schema", history_schema_name},
      {"schema_version", std::to_string(history_schema_version)},
      {"plan_path", run.plan_path},
      {"plan_sha256", sha256_hex(run.plan_text)},
      {"plan_text", run.plan_text},
      {"plan_steps", std::to_string(run.plan_steps)},
      {"axes", std::to_string(run.node_ids.size())},
      {"sections", std::to_string(run.sections)},
      {"node_ids", ids.str()},
      {"created_unix_s", std::to_string(unix_now())},
      {"dry_run", dry_run ? "1" : "0"},
  };
  if (!run.session.empty()) entries.emplace_back("session", run.session);
  if (!run.reach.empty()) entries.emplace_back("teleop_reach", run.reach);
  bool ok = exec(keep_start
                     ? "DELETE FROM step_joints WHERE step > 0; DELETE FROM step_axes WHERE step > 0; "
                       "DELETE FROM steps WHERE step > 0; DELETE FROM meta;"
                     : "DELETE FROM step_joints; DELETE FROM step_axes; DELETE FROM steps; DELETE FROM meta;",
                 error);
  sqlite3_stmt* s = nullptr;
  if (ok &&
      sqlite3_prepare_v2(db_, "INSERT INTO meta(key, value) VALUES (?, ?)", -1, &s, nullptr) != SQLITE_OK) {
    error = sqlite3_errmsg(db_);
    ok = false;
  }
  for (const auto& [key, value] : entries) {
    if (!ok) break;
    sqlite3_reset(s);
    sqlite3_bind_text(s, 1, key, -1, SQLITE_STATIC);
    sqlite3_bind_text(s, 2, value.c_str(), static_cast<int>(value.size()), SQLITE_TRANSIENT);
    if (sqlite3_step(s) != SQLITE_DONE) {
      error = sqlite3_errmsg(db_);
      ok = false;
    }
  }
  sqlite3_finalize(s);
  if (!ok) {
    std::string ignored;
    exec("ROLLBACK", ignored);
    error = "history '" + path_ + "': " + error;
    return false;
  }
  return exec("COMMIT", error);
}

bool History::log_event(const char* kind, int step, const std::string& detail) {
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, "INSERT INTO events(time_unix_s, kind, step, detail) VALUES (?, ?, ?, ?)", -1,
                         &s, nullptr) != SQLITE_OK)
    return false;
  sqlite3_bind_double(s, 1, unix_now());
  sqlite3_bind_text(s, 2, kind, -1, SQLITE_STATIC);
  if (step >= 0)
    sqlite3_bind_int(s, 3, step);
  else
    sqlite3_bind_null(s, 3);
  sqlite3_bind_text(s, 4, detail.c_str(), static_cast<int>(detail.size()), SQLITE_TRANSIENT);
  const bool ok = sqlite3_step(s) == SQLITE_DONE;
  sqlite3_finalize(s);
  return ok;
}

// ---------------------------------------------------------------------------------------------

bool History::run(sqlite3_stmt* statement) noexcept {
  const int rc = sqlite3_step(statement);
  sqlite3_reset(statement);
  return rc == SQLITE_DONE || rc == SQLITE_ROW;
}

bool History::insert_step(const HistoryStep& row, double time_unix_s, double elapsed_s) noexcept {
  if (!run(begin_)) return false;
  bool ok = true;
  const int step = row.step;
  for (sqlite3_stmt* s : {delete_joints_, delete_axes_, delete_step_})  // a row of this step is replaced
    ok = ok && sqlite3_bind_int(s, 1, step) == SQLITE_OK && run(s);
  ok = ok && sqlite3_bind_int(insert_step_, 1, step) == SQLITE_OK &&
       sqlite3_bind_double(insert_step_, 2, time_unix_s) == SQLITE_OK &&
       sqlite3_bind_double(insert_step_, 3, elapsed_s) == SQLITE_OK &&
       sqlite3_bind_double(insert_step_, 4, row.duration_s) == SQLITE_OK &&
       sqlite3_bind_double(insert_step_, 5, row.base_mm) == SQLITE_OK && run(insert_step_);
  for (int a = 0; ok && a < row.axes; ++a) {
    ok = sqlite3_bind_int(insert_axis_, 1, step) == SQLITE_OK &&
         sqlite3_bind_int(insert_axis_, 2, a) == SQLITE_OK &&
         sqlite3_bind_int(insert_axis_, 3, row.node_ids[a]) == SQLITE_OK &&
         sqlite3_bind_int64(insert_axis_, 4, row.target[a]) == SQLITE_OK &&
         sqlite3_bind_int64(insert_axis_, 5, row.velocity[a]) == SQLITE_OK &&
         sqlite3_bind_int64(insert_axis_, 6, row.acceleration[a]) == SQLITE_OK && run(insert_axis_);
  }
  for (int j = 0; ok && j < row.joints; ++j) {
    ok = sqlite3_bind_int(insert_joint_, 1, step) == SQLITE_OK &&
         sqlite3_bind_int(insert_joint_, 2, j + 1) == SQLITE_OK &&
         sqlite3_bind_double(insert_joint_, 3, row.angles[2 * j]) == SQLITE_OK &&
         sqlite3_bind_double(insert_joint_, 4, row.angles[2 * j + 1]) == SQLITE_OK && run(insert_joint_);
  }
  if (!ok) {
    run(rollback_);
    return false;
  }
  return run(commit_);
}

bool History::delete_step(int step) noexcept {
  if (!run(begin_)) return false;
  bool ok = true;
  for (sqlite3_stmt* s : {delete_joints_, delete_axes_, delete_step_})
    ok = ok && sqlite3_bind_int(s, 1, step) == SQLITE_OK && run(s);
  if (!ok) {
    run(rollback_);
    return false;
  }
  return run(commit_);
}

const char* History::last_error() const noexcept { return db_ ? sqlite3_errmsg(db_) : "no database"; }

}  // namespace serpentine::can
