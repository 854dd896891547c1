#include "robustlab/db/migrations.hpp"

#include "robustlab/db/database.hpp"
#include "robustlab/db/series.hpp"
#include "robustlab/db/sqlite.hpp"

#include <algorithm>
#include <array>
#include <set>

namespace rl::db {

namespace {

// The list. Append new migrations at the end with a new, descriptive name.
const std::array kMigrations = {
    Migration{"0001-runs", R"sql(
CREATE TABLE runs (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  scenario TEXT NOT NULL,
  controller TEXT NOT NULL,
  status TEXT NOT NULL,
  mode TEXT NOT NULL,
  speed REAL NOT NULL,
  seed INTEGER NOT NULL,
  duration REAL NOT NULL,
  ts REAL NOT NULL,
  created_at TEXT NOT NULL,
  ended_at TEXT,
  t_end REAL NOT NULL DEFAULT 0,
  steps INTEGER NOT NULL DEFAULT 0,
  cause TEXT NOT NULL DEFAULT '',
  rows INTEGER NOT NULL DEFAULT 0,
  channels TEXT NOT NULL,
  joints TEXT NOT NULL,
  conditions TEXT NOT NULL
);
CREATE INDEX runs_by_scenario ON runs(scenario);
CREATE INDEX runs_by_status ON runs(status);
CREATE TABLE params (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  value TEXT NOT NULL,
  PRIMARY KEY (run_id, name)
);
CREATE TABLE events (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  seq INTEGER NOT NULL,
  t REAL NOT NULL,
  name TEXT NOT NULL,
  old TEXT NOT NULL,
  new TEXT NOT NULL,
  PRIMARY KEY (run_id, seq)
);
CREATE TABLE metrics (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  joint INTEGER NOT NULL,
  joint_name TEXT NOT NULL,
  metric TEXT NOT NULL,
  value REAL,
  reason TEXT NOT NULL DEFAULT '',
  PRIMARY KEY (run_id, joint, metric)
);
CREATE TABLE series (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  channel INTEGER NOT NULL,
  chunk INTEGER NOT NULL,
  first_row INTEGER NOT NULL,
  count INTEGER NOT NULL,
  data BLOB NOT NULL,
  PRIMARY KEY (run_id, channel, chunk)
);
)sql"},
    // The backend a run ran on ("sim" or "hardware").
    Migration{"0002-run-backend", "ALTER TABLE runs ADD COLUMN backend TEXT NOT NULL DEFAULT 'sim';"},
    // Studies: gain sweeps, Monte Carlo and tuning (db/src/studies.cpp).
    Migration{"0003-studies", R"sql(
CREATE TABLE studies (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  name TEXT NOT NULL,
  kind TEXT NOT NULL,
  title TEXT NOT NULL DEFAULT '',
  scenario TEXT NOT NULL,
  controller TEXT NOT NULL,
  hash TEXT NOT NULL,
  spec TEXT NOT NULL,
  total INTEGER NOT NULL,
  status TEXT NOT NULL,
  created_at TEXT NOT NULL,
  updated_at TEXT NOT NULL,
  result TEXT NOT NULL DEFAULT '{}',
  UNIQUE (name, kind)
);
CREATE TABLE study_runs (
  study_id INTEGER NOT NULL REFERENCES studies(id) ON DELETE CASCADE,
  idx INTEGER NOT NULL,
  point INTEGER NOT NULL,
  plant INTEGER NOT NULL,
  seed INTEGER NOT NULL,
  status TEXT NOT NULL,
  t_end REAL NOT NULL,
  steps INTEGER NOT NULL,
  cause TEXT NOT NULL,
  params TEXT NOT NULL,
  plant_values TEXT NOT NULL,
  conditions_hold INTEGER NOT NULL,
  feasible INTEGER NOT NULL,
  violations TEXT NOT NULL,
  objective REAL,
  objectives TEXT NOT NULL,
  metrics TEXT NOT NULL,
  run_id INTEGER REFERENCES runs(id) ON DELETE SET NULL,
  PRIMARY KEY (study_id, idx)
) WITHOUT ROWID;
)sql"},
    // Tags and notes on runs (db/src/history.cpp).
    Migration{"0004-run-annotations", R"sql(
CREATE TABLE run_tags (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  tag TEXT NOT NULL,
  PRIMARY KEY (run_id, tag)
);
CREATE INDEX run_tags_by_tag ON run_tags(tag);
CREATE TABLE run_notes (
  run_id INTEGER PRIMARY KEY REFERENCES runs(id) ON DELETE CASCADE,
  notes TEXT NOT NULL,
  updated_at TEXT NOT NULL
);
)sql"},
    // Series chunks compressed (db/series.hpp): converts the raw float64 chunks of older runs.
    Migration{"0005-series-compressed", "", convertRawSeries},
    // A metric row says which space it belongs to (joint or task) and its units, so that a stored
    // run reads back exactly as it ended (task-space axes stay axes; '' = not recorded: older runs).
    Migration{"0006-metric-units", R"sql(
ALTER TABLE metrics ADD COLUMN space TEXT NOT NULL DEFAULT '';
ALTER TABLE metrics ADD COLUMN unit TEXT NOT NULL DEFAULT '';
ALTER TABLE metrics ADD COLUMN effort_unit TEXT NOT NULL DEFAULT '';
)sql"},
    // Teaching-lab exercises: attempts (runs started for a task) and
    // submissions with their grades (db/src/exercises.cpp).
    Migration{"0011-exercises", R"sql(
CREATE TABLE exercise_attempts (
  run_id INTEGER PRIMARY KEY REFERENCES runs(id) ON DELETE CASCADE,
  exercise TEXT NOT NULL,
  task TEXT NOT NULL,
  exercise_hash TEXT NOT NULL,
  created_at TEXT NOT NULL
);
CREATE INDEX exercise_attempts_by_task ON exercise_attempts(exercise, task);
CREATE TABLE exercise_submissions (
  id INTEGER PRIMARY KEY,
  exercise TEXT NOT NULL,
  task TEXT NOT NULL,
  user_id INTEGER NOT NULL DEFAULT 0,
  student TEXT NOT NULL,
  class TEXT NOT NULL DEFAULT '',
  run_id INTEGER REFERENCES runs(id) ON DELETE SET NULL,
  answers TEXT NOT NULL DEFAULT '{}',
  submitted_at TEXT NOT NULL,
  late INTEGER NOT NULL DEFAULT 0,
  exercise_hash TEXT NOT NULL,
  grade TEXT NOT NULL,
  points REAL NOT NULL,
  max_points REAL NOT NULL,
  passed INTEGER NOT NULL,
  pending INTEGER NOT NULL,
  override_points REAL,
  override_comment TEXT NOT NULL DEFAULT '',
  override_by TEXT NOT NULL DEFAULT '',
  override_at TEXT NOT NULL DEFAULT ''
);
CREATE INDEX exercise_submissions_by_student ON exercise_submissions(exercise, task, user_id, student);
CREATE INDEX exercise_submissions_by_class ON exercise_submissions(class);
)sql"},
    // How a run was asked for, so that "Run again" repeats it: on the nominal model
    // (ideal) or not, and the preset entry (variant) its gains came from.
    Migration{"0012-run-ideal-variant", R"sql(
ALTER TABLE runs ADD COLUMN ideal INTEGER NOT NULL DEFAULT 0;
ALTER TABLE runs ADD COLUMN variant TEXT NOT NULL DEFAULT '';
)sql"},
    // Each metric entry's index within its space (the history sorts by "joint 2" or "task
    // axis 3"), and the space and units of rows stored before 0006-metric-units: the entries
    // past the run's joints are task axes (m, N); a joint named y (the cart) is in m and N,
    // the others in rad and N·m (lab::runJson's rule).
    Migration{"0013-metric-space-index", R"sql(
ALTER TABLE metrics ADD COLUMN space_index INTEGER NOT NULL DEFAULT 0;
UPDATE metrics SET space = 'task', unit = 'm', effort_unit = 'N'
  WHERE space = '' AND joint >= (SELECT json_array_length(r.joints) FROM runs r WHERE r.id = metrics.run_id);
UPDATE metrics SET space = 'joint', unit = CASE WHEN joint_name = 'y' THEN 'm' ELSE 'rad' END,
  effort_unit = CASE WHEN joint_name = 'y' THEN 'N' ELSE 'N·m' END
  WHERE space = '';
UPDATE metrics SET space_index = CASE WHEN space = 'task'
  THEN joint - (SELECT json_array_length(r.joints) FROM runs r WHERE r.id = metrics.run_id) ELSE joint END;
)sql"},
    // Per-axis (task-space) metrics of study runs (db/src/studies.cpp).
    Migration{"0014-study-axis-metrics", "ALTER TABLE study_runs ADD COLUMN axis_metrics TEXT NOT NULL DEFAULT '{}';"},
    // Events with a kind (gain / plant / safety; older rows are gain changes)
    // and the details of plant and safety events; a hardware run's
    // saturation and overrun statistics.
    Migration{"0015-run-events-kind-and-hardware", R"sql(
ALTER TABLE events ADD COLUMN kind TEXT NOT NULL DEFAULT 'gain';
ALTER TABLE events ADD COLUMN data TEXT NOT NULL DEFAULT '{}';
ALTER TABLE runs ADD COLUMN hardware TEXT NOT NULL DEFAULT 'null';
)sql"},
    // Accounts (db/src/accounts.cpp, db/src/sessions.cpp): users, classes, sign-in
    // sessions and API tokens; secrets are stored as digests only.
    Migration{"0016-accounts", R"sql(
CREATE TABLE classes (
  name TEXT PRIMARY KEY COLLATE NOCASE,
  title TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL
);
CREATE TABLE users (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  name TEXT NOT NULL UNIQUE COLLATE NOCASE,
  display_name TEXT NOT NULL,
  role TEXT NOT NULL CHECK (role IN ('admin', 'instructor', 'student', 'observer')),
  class TEXT REFERENCES classes(name) ON UPDATE CASCADE ON DELETE SET NULL,
  password_hash TEXT NOT NULL,
  created_at TEXT NOT NULL,
  password_changed_at TEXT NOT NULL
);
CREATE INDEX users_by_class ON users(class);
CREATE TABLE sessions (
  digest TEXT PRIMARY KEY,
  user_id INTEGER NOT NULL REFERENCES users(id) ON DELETE CASCADE,
  created REAL NOT NULL,
  last_seen REAL NOT NULL,
  expires REAL NOT NULL,
  remote TEXT NOT NULL DEFAULT '',
  user_agent TEXT NOT NULL DEFAULT ''
);
CREATE INDEX sessions_by_user ON sessions(user_id);
CREATE TABLE api_tokens (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  user_id INTEGER NOT NULL REFERENCES users(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  digest TEXT NOT NULL UNIQUE,
  prefix TEXT NOT NULL,
  created_at TEXT NOT NULL,
  last_used_at TEXT
);
CREATE INDEX api_tokens_by_user ON api_tokens(user_id);
)sql"},
    // The audit log (db/src/audit.cpp). No foreign keys: rows outlive users and runs.
    Migration{"0017-audit", R"sql(
CREATE TABLE audit (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  at TEXT NOT NULL,
  user_id INTEGER,
  user_name TEXT NOT NULL DEFAULT '',
  class TEXT NOT NULL DEFAULT '',
  remote TEXT NOT NULL DEFAULT '',
  action TEXT NOT NULL,
  target TEXT NOT NULL DEFAULT '',
  detail TEXT NOT NULL DEFAULT '{}',
  ok INTEGER NOT NULL DEFAULT 1
);
CREATE INDEX audit_by_user ON audit(user_name COLLATE NOCASE);
CREATE INDEX audit_by_action ON audit(action);
CREATE INDEX audit_by_class ON audit(class COLLATE NOCASE);
)sql"},
    // Who a run belongs to: its owner (id and name at the time), their class,
    // and whether the owner shared it with everyone signed in.
    Migration{"0018-run-owner", R"sql(
ALTER TABLE runs ADD COLUMN owner_id INTEGER;
ALTER TABLE runs ADD COLUMN owner TEXT NOT NULL DEFAULT '';
ALTER TABLE runs ADD COLUMN class TEXT NOT NULL DEFAULT '';
ALTER TABLE runs ADD COLUMN shared INTEGER NOT NULL DEFAULT 0;
CREATE INDEX runs_by_owner ON runs(owner_id);
CREATE INDEX runs_by_class ON runs(class);
)sql"},
    // The arm's calendar (db/src/bookings.cpp): published slots, their holder, the queue.
    Migration{"0019-hardware-bookings", R"sql(
CREATE TABLE hw_slots (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  starts REAL NOT NULL,
  ends REAL NOT NULL,
  class TEXT NOT NULL DEFAULT '',
  holder_id INTEGER REFERENCES users(id) ON DELETE SET NULL,
  booked_at TEXT,
  created_by TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL
);
CREATE INDEX hw_slots_by_start ON hw_slots(starts);
CREATE INDEX hw_slots_by_holder ON hw_slots(holder_id);
CREATE TABLE hw_queue (
  user_id INTEGER PRIMARY KEY REFERENCES users(id) ON DELETE CASCADE,
  joined REAL NOT NULL
);
)sql"},
};

// Databases from before named migrations counted them in PRAGMA user_version.
constexpr int kLegacyCount = 2;

void ensureTable(sqlite3* db) {
  exec(db, "CREATE TABLE IF NOT EXISTS schema_migrations (name TEXT PRIMARY KEY, applied_at TEXT NOT NULL)");
}

}  // namespace

std::span<const Migration> migrations() { return kMigrations; }

std::vector<std::string> appliedMigrations(sqlite3* db) {
  std::vector<std::string> out;
  {
    Stmt s(db, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='schema_migrations'");
    if (!s.step() || s.i64(0) == 0) return out;
  }
  Stmt s(db, "SELECT name FROM schema_migrations ORDER BY rowid");
  while (s.step()) out.push_back(s.text(0));
  return out;
}

std::vector<std::string> applyMigrations(sqlite3* db, const std::string& where) {
  std::vector<std::string> applied;
  {
    Transaction tx(db);
    bool hasTable = false;
    {
      Stmt s(db, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='schema_migrations'");
      hasTable = s.step() && s.i64(0) > 0;
    }
    if (!hasTable) {
      int legacy = 0;
      {
        Stmt s(db, "PRAGMA user_version");
        if (s.step()) legacy = static_cast<int>(s.i64(0));
      }
      if (legacy > kLegacyCount)
        throw DbError("database '" + where + "' has schema version " + std::to_string(legacy) +
                      ", newer than this labd (" + std::to_string(kLegacyCount) + ")");
      ensureTable(db);
      Stmt ins(db, "INSERT INTO schema_migrations (name, applied_at) VALUES (?, ?)");
      for (int i = 0; i < legacy; ++i) {
        ins.bind(1, kMigrations[static_cast<std::size_t>(i)].name).bind(2, isoNow());
        ins.run();
      }
    }
    tx.commit();
  }
  const auto done = appliedMigrations(db);
  std::set<std::string> known;
  for (const auto& m : kMigrations) known.insert(m.name);
  for (const auto& name : done)
    if (!known.count(name))
      throw DbError("database '" + where + "' has migration '" + name +
                    "', which this labd does not know (the database was written by a newer labd)");
  const std::set<std::string> doneSet(done.begin(), done.end());
  for (const auto& m : kMigrations) {
    if (doneSet.count(m.name)) continue;
    Transaction tx(db);
    if (m.sql && *m.sql) exec(db, m.sql);
    if (m.code) m.code(db);
    Stmt ins(db, "INSERT INTO schema_migrations (name, applied_at) VALUES (?, ?)");
    ins.bind(1, m.name).bind(2, isoNow());
    ins.run();
    // Kept for tools that read the version number: the count of applied migrations.
    exec(db, ("PRAGMA user_version = " + std::to_string(done.size() + applied.size() + 1)).c_str());
    tx.commit();
    applied.emplace_back(m.name);
    // labd checkpoints by itself (wal_autocheckpoint 0): without this the WAL of a
    // new database would hold every migration's 64 KiB pages at once (megabytes).
    sqlite3_wal_checkpoint_v2(db, nullptr, SQLITE_CHECKPOINT_TRUNCATE, nullptr, nullptr);
  }
  return applied;
}

}  // namespace rl::db
