#include "robustlab/db/database.hpp"

#include "robustlab/db/migrations.hpp"
#include "robustlab/db/series.hpp"
#include "robustlab/db/sqlite.hpp"

#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/statvfs.h>

#include <bit>
#include <chrono>
#include <cstring>
#include <ctime>
#include <map>

namespace rl::db {

static_assert(std::endian::native == std::endian::little, "series blobs are stored as little-endian float64");

using nlohmann::json;

namespace {

sqlite3* openConnection(const std::filesystem::path& path) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                                 nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw DbError("cannot open database '" + path.string() + "': " + msg);
  }
  sqlite3_busy_timeout(db, 5000);
  exec(db, "PRAGMA foreign_keys = ON");
  return db;
}

// JSON as stored: invalid UTF-8 is replaced rather than thrown (a throw would lose the run).
std::string jsonText(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

constexpr const char* kSummaryColumns =
    "id, scenario, controller, status, mode, speed, seed, duration, ts, created_at, ended_at, t_end, steps, cause, "
    "rows, channels, joints, conditions, backend, ideal, variant, COALESCE(owner_id, 0), owner, class, shared";

RunRecord readSummary(Stmt& s) {
  RunRecord r;
  r.id = s.i64(0);
  r.scenario = s.text(1);
  r.controller = s.text(2);
  r.status = s.text(3);
  r.mode = s.text(4);
  r.speed = s.f64(5);
  r.seed = static_cast<std::uint64_t>(s.i64(6));
  r.duration = s.f64(7);
  r.Ts = s.f64(8);
  r.createdAt = s.text(9);
  r.endedAt = s.text(10);
  r.tEnd = s.f64(11);
  r.steps = s.i64(12);
  r.cause = s.text(13);
  r.rows = s.i64(14);
  r.channels = json::parse(s.text(15), nullptr, false);
  r.joints = json::parse(s.text(16), nullptr, false);
  r.conditions = json::parse(s.text(17), nullptr, false);
  r.backend = s.text(18);
  r.ideal = s.i64(19) != 0;
  r.variant = s.text(20);
  r.ownerId = s.i64(21);
  r.owner = s.text(22);
  r.className = s.text(23);
  r.shared = s.i64(24) != 0;
  return r;
}

}  // namespace

std::string isoNow() {
  const auto now = std::chrono::system_clock::now();
  const auto secs = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, static_cast<int>(ms));
  return out;
}

Database::Database(const std::filesystem::path& path) : path_(path) {
  if (path.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(path.parent_path(), ec);
    if (ec) throw DbError("cannot create directory '" + path.parent_path().string() + "': " + ec.message());
  }
  writer_ = openConnection(path);
  try {
    // Large pages suit the series blobs (fewer overflow pages); effective on a new file only.
    exec(writer_, "PRAGMA page_size = 65536");
    exec(writer_, "PRAGMA journal_mode = WAL");
    exec(writer_, "PRAGMA synchronous = NORMAL");
    // Checkpoints are run by checkpoint() after a store, off the store's path.
    exec(writer_, "PRAGMA wal_autocheckpoint = 0");
    // The WAL is emptied at start-up (it may have grown without bound before).
    exec(writer_, "PRAGMA journal_size_limit = 67108864");
    migrate();
    sqlite3_wal_checkpoint_v2(writer_, nullptr, SQLITE_CHECKPOINT_TRUNCATE, nullptr, nullptr);
    reader_ = openConnection(path);
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0) {
      device_ = static_cast<unsigned long long>(st.st_dev);
      inode_ = static_cast<unsigned long long>(st.st_ino);
    }
  } catch (...) {
    sqlite3_close(writer_);
    throw;
  }
}

Database::~Database() {
  sqlite3_close(reader_);
  sqlite3_close(writer_);
}

int Database::schemaVersion() {
  std::lock_guard lock(readMutex_);
  return static_cast<int>(appliedMigrations(reader_).size());
}

std::vector<std::string> Database::migrationNames() {
  std::lock_guard lock(readMutex_);
  return appliedMigrations(reader_);
}

void Database::migrate() { applyMigrations(writer_, path_.string()); }

long long Database::createRun(const RunRecord& r) {
  std::lock_guard lock(writeMutex_);
  Transaction tx(writer_);
  Stmt s(writer_,
         "INSERT INTO runs (scenario, controller, status, mode, speed, seed, duration, ts, created_at, channels, joints, "
         "conditions, backend, ideal, variant, owner_id, owner, class, shared) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
  s.bind(1, r.scenario).bind(2, r.controller).bind(3, std::string("running")).bind(4, r.mode).bind(5, r.speed);
  s.bind(6, static_cast<long long>(r.seed)).bind(7, r.duration).bind(8, r.Ts).bind(9, r.createdAt);
  s.bind(10, jsonText(r.channels)).bind(11, jsonText(r.joints)).bind(12, jsonText(r.conditions));
  s.bind(13, r.backend).bind(14, static_cast<long long>(r.ideal)).bind(15, r.variant);
  if (r.ownerId > 0) s.bind(16, r.ownerId);
  else s.bindNull(16);
  s.bind(17, r.owner).bind(18, r.className).bind(19, r.shared ? 1 : 0);
  s.run();
  const long long id = sqlite3_last_insert_rowid(writer_);
  Stmt p(writer_, "INSERT INTO params (run_id, name, value) VALUES (?,?,?)");
  for (const auto& [name, value] : r.params.items()) {
    p.bind(1, id).bind(2, name).bind(3, jsonText(value));
    p.run();
  }
  tx.commit();
  return id;
}

namespace {

// Gain changes keep their columns (and whether they were scheduled, in `data`); plant and safety events (kind, migration
// 0015) keep their details as JSON in `data`, their type in `name`.
void writeEvents(sqlite3* db, const RunRecord& r) {
  Stmt s(db, "INSERT OR REPLACE INTO events (run_id, seq, t, name, old, new, kind, data) VALUES (?,?,?,?,?,?,?,?)");
  long long seq = 0;
  for (const auto& e : r.events) {
    const std::string kind = e.value("kind", std::string("gain"));
    s.bind(1, r.id).bind(2, seq++).bind(3, e.value("t", 0.0)).bind(7, kind);
    if (kind == "gain") {
      s.bind(4, e.at("name").get<std::string>()).bind(5, jsonText(e.at("old"))).bind(6, jsonText(e.at("new")));
      // A change the start request scheduled ("Run again"), not one made live: said in `data`.
      s.bind(8, e.value("scheduled", false) ? "{\"scheduled\":true}" : "{}");
    } else {
      s.bind(4, e.value("type", std::string())).bind(5, "null").bind(6, "null").bind(8, jsonText(e));
    }
    s.run();
  }
}

}  // namespace

void Database::flushRun(const RunRecord& r, const lab::Recorder& rec, std::size_t from, std::size_t to) {
  to = std::min(to, rec.published());
  std::lock_guard lock(writeMutex_);
  Transaction tx(writer_);
  {
    Stmt s(writer_, "UPDATE runs SET t_end=?, steps=?, rows=? WHERE id=? AND status='running'");
    s.bind(1, r.tEnd).bind(2, r.steps).bind(3, static_cast<long long>(to)).bind(4, r.id);
    s.run();
  }
  if (sqlite3_changes(writer_) != 1) throw DbError("run " + std::to_string(r.id) + " is not in the database");
  writeEvents(writer_, r);
  writeSeries(writer_, r.id, rec, from, to, false);
  tx.commit();
}

void Database::storeRun(const RunRecord& r, const lab::Recorder& rec, std::size_t rows, std::size_t from) {
  rows = std::min(rows, rec.published());
  std::lock_guard lock(writeMutex_);
  Transaction tx(writer_);
  {
    Stmt s(writer_,
           "UPDATE runs SET status=?, ended_at=?, t_end=?, steps=?, cause=?, rows=?, conditions=? WHERE id=?");
    s.bind(1, r.status).bind(2, r.endedAt).bind(3, r.tEnd).bind(4, r.steps).bind(5, r.cause);
    s.bind(6, static_cast<long long>(rows)).bind(7, jsonText(r.conditions)).bind(8, r.id);
    s.run();
  }
  if (sqlite3_changes(writer_) != 1) throw DbError("run " + std::to_string(r.id) + " is not in the database");
  writeEvents(writer_, r);
  {
    Stmt s(writer_, "UPDATE runs SET hardware=? WHERE id=?");
    s.bind(1, jsonText(r.hardware)).bind(2, r.id);
    s.run();
  }
  if (r.metrics.is_array()) {
    Stmt s(writer_,
           "INSERT OR REPLACE INTO metrics (run_id, joint, joint_name, metric, value, reason, space, unit, effort_unit, "
           "space_index) VALUES (?,?,?,?,?,?,?,?,?,?)");
    long long joint = 0;
    std::map<std::string, long long> inSpace;  // index of the entry within its space
    for (const auto& j : r.metrics) {
      const json& values = j.at("metrics");
      const json reasons = j.value("reasons", json::object());
      const std::string space = j.value("space", std::string("joint"));
      const long long index = inSpace[space]++;
      for (const auto& [name, v] : values.items()) {
        s.bind(1, r.id).bind(2, joint).bind(3, j.value("name", std::string())).bind(4, name);
        if (v.is_number()) s.bind(5, v.get<double>());
        else s.bindNull(5);
        s.bind(6, reasons.value(name, std::string()));
        s.bind(7, space).bind(8, j.value("unit", std::string())).bind(9, j.value("effort_unit", std::string()));
        s.bind(10, index);
        s.run();
      }
      ++joint;
    }
  }
  // The chunks from the one holding `from` (earlier ones were flushed and are final). A partial last
  // chunk that the flushes already wrote up to the end was written quickly: it is written again to stay.
  from = std::min(from, rows);
  if (from == rows && rows % kSeriesChunkRows != 0) from = rows - 1;
  writeSeries(writer_, r.id, rec, from, rows);
  {
    // Chunks past the end (none, unless a flush wrote rows the store does not keep).
    Stmt s(writer_, "DELETE FROM series WHERE run_id=? AND first_row >= ?");
    s.bind(1, r.id).bind(2, static_cast<long long>(rows));
    s.run();
  }
  tx.commit();
}

int Database::markInterrupted() {
  std::lock_guard lock(writeMutex_);
  Stmt s(writer_,
         "UPDATE runs SET status='interrupted', ended_at=?, "
         "cause='labd stopped before the run ended (killed, crashed or lost power); the samples flushed until then are kept' "
         "WHERE status='running'");
  s.bind(1, isoNow());
  s.run();
  return sqlite3_changes(writer_);
}

std::optional<RunRecord> Database::getRun(long long id, bool details) {
  std::lock_guard lock(readMutex_);
  RunRecord r;
  {
    Stmt s(reader_, (std::string("SELECT ") + kSummaryColumns + " FROM runs WHERE id=?").c_str());
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    r = readSummary(s);
  }
  if (!details) return r;
  {
    Stmt s(reader_, "SELECT name, value FROM params WHERE run_id=? ORDER BY name");
    s.bind(1, id);
    while (s.step()) r.params[s.text(0)] = json::parse(s.text(1), nullptr, false);
  }
  {
    Stmt s(reader_, "SELECT t, name, old, new, kind, data FROM events WHERE run_id=? ORDER BY seq");
    s.bind(1, id);
    while (s.step()) {
      const std::string kind = s.text(4);
      if (kind == "gain") {
        r.events.push_back({{"t", s.f64(0)},
                            {"kind", "gain"},
                            {"name", s.text(1)},
                            {"old", json::parse(s.text(2), nullptr, false)},
                            {"new", json::parse(s.text(3), nullptr, false)}});
        const json data = json::parse(s.text(5), nullptr, false);
        if (data.is_object() && data.value("scheduled", false) == true) r.events.back()["scheduled"] = true;
      } else {
        json e = json::parse(s.text(5), nullptr, false);
        if (!e.is_object()) e = json::object();
        e["t"] = s.f64(0);
        e["kind"] = kind;
        r.events.push_back(std::move(e));
      }
    }
  }
  {
    Stmt s(reader_, "SELECT hardware FROM runs WHERE id=?");
    s.bind(1, id);
    if (s.step()) r.hardware = json::parse(s.text(0), nullptr, false);
    if (r.hardware.is_discarded()) r.hardware = nullptr;
  }
  {
    Stmt s(reader_, "SELECT joint, joint_name, metric, value, reason, space, unit, effort_unit FROM metrics WHERE run_id=? "
                "ORDER BY joint, rowid");
    s.bind(1, id);
    json out = json::array();
    long long current = -1;
    while (s.step()) {
      if (s.i64(0) != current) {
        current = s.i64(0);
        json entry = {{"name", s.text(1)}};
        // The same keys as the run's own document (lab/run.hpp); runs stored before the units
        // were kept have none.
        if (!s.text(5).empty()) entry["space"] = s.text(5);
        if (!s.text(6).empty()) entry["unit"] = s.text(6);
        if (!s.text(7).empty()) entry["effort_unit"] = s.text(7);
        entry["metrics"] = json::object();
        entry["reasons"] = json::object();
        out.push_back(std::move(entry));
      }
      json& j = out.back();
      const std::string metric = s.text(2);
      j["metrics"][metric] = s.isNull(3) ? json() : json(s.f64(3));
      if (s.isNull(3)) j["reasons"][metric] = s.text(4);
    }
    r.metrics = out.empty() ? json() : out;
  }
  return r;
}

std::vector<RunRecord> Database::listRuns(const RunFilter& f, long long* total) {
  std::lock_guard lock(readMutex_);
  const std::string where =
      " FROM runs WHERE (?1 = '' OR scenario = ?1) AND (?2 = '' OR controller = ?2) AND (?3 = '' OR status = ?3)"
      " AND (?6 = '' OR owner = ?6 COLLATE NOCASE)"
      " AND (?7 = 1 OR (?8 > 0 AND owner_id = ?8) OR (?9 <> '' AND class = ?9 COLLATE NOCASE) OR (?10 = 1 AND shared = 1))";
  auto bindFilter = [&](Stmt& s) {
    s.bind(1, f.scenario).bind(2, f.controller).bind(3, f.status).bind(6, f.owner);
    s.bind(7, f.visible.all ? 1 : 0).bind(8, f.visible.ownerId).bind(9, f.visible.className);
    s.bind(10, f.visible.shared ? 1 : 0);
  };
  {
    Stmt s(reader_, ("SELECT count(*)" + where).c_str());
    bindFilter(s);
    *total = s.step() ? s.i64(0) : 0;
  }
  Stmt s(reader_, (std::string("SELECT ") + kSummaryColumns + where + " ORDER BY id DESC LIMIT ?4 OFFSET ?5").c_str());
  bindFilter(s);
  s.bind(4, static_cast<long long>(f.limit)).bind(5, static_cast<long long>(f.offset));
  std::vector<RunRecord> out;
  while (s.step()) out.push_back(readSummary(s));
  return out;
}

namespace {

std::vector<lab::Channel> channelsOf(const RunRecord& run) {
  std::vector<lab::Channel> channels;
  for (const auto& c : run.channels)
    if (c.is_object())
      channels.push_back({c.value("name", ""), c.value("unit", ""), c.value("group", ""),
                          c.value("joint", -1), c.value("description", "")});
  return channels;
}

}  // namespace

std::unique_ptr<lab::Recorder> Database::loadSeries(long long id) {
  const auto run = getRun(id, false);
  if (!run) return nullptr;
  return loadRows(id, 0, static_cast<std::size_t>(std::max(0LL, run->rows)));
}

std::unique_ptr<lab::Recorder> Database::loadRows(long long id, std::size_t first, std::size_t count,
                                                  std::vector<std::size_t> channels) {
  const auto run = getRun(id, false);
  if (!run) return nullptr;
  const auto layout = channelsOf(*run);
  const auto rows = static_cast<std::size_t>(std::max(0LL, run->rows));
  first = std::min(first, rows);
  count = std::min(count, rows - first);
  if (channels.empty())
    for (std::size_t c = 0; c < layout.size(); ++c) channels.push_back(c);
  std::lock_guard lock(readMutex_);
  return readSeries(reader_, id, layout, first, count, channels);
}

bool Database::setShared(long long id, bool shared) {
  std::lock_guard lock(writeMutex_);
  Stmt s(writer_, "UPDATE runs SET shared = ? WHERE id = ?");
  s.bind(1, shared ? 1 : 0).bind(2, id);
  s.run();
  return sqlite3_changes(writer_) > 0;
}

bool Database::deleteRun(long long id) {
  std::lock_guard lock(writeMutex_);
  Stmt s(writer_, "DELETE FROM runs WHERE id=?");
  s.bind(1, id);
  s.run();
  return sqlite3_changes(writer_) > 0;
}

bool Database::checkpoint(bool truncate) {
  std::lock_guard lock(writeMutex_);
  return sqlite3_wal_checkpoint_v2(writer_, nullptr, truncate ? SQLITE_CHECKPOINT_TRUNCATE : SQLITE_CHECKPOINT_PASSIVE,
                                   nullptr, nullptr) == SQLITE_OK;
}

std::optional<std::string> Database::fileProblem() const {
  struct stat st {};
  if (::stat(path_.c_str(), &st) != 0)
    return "the database file '" + path_.string() +
           "' was deleted while labd runs: what labd writes now is lost at exit; restart labd (with --db)";
  if (static_cast<unsigned long long>(st.st_dev) != device_ || static_cast<unsigned long long>(st.st_ino) != inode_)
    return "the database file '" + path_.string() +
           "' was replaced by another file while labd runs: labd still writes to the old one; restart labd";
  return std::nullopt;
}

std::optional<unsigned long long> Database::freeBytes() const {
  struct statvfs vfs {};
  const auto dir = path_.has_parent_path() ? path_.parent_path() : std::filesystem::path(".");
  if (::statvfs(dir.c_str(), &vfs) != 0) return std::nullopt;
  return static_cast<unsigned long long>(vfs.f_bavail) * vfs.f_frsize;
}

std::string Database::integrityCheck() {
  std::lock_guard lock(readMutex_);
  Stmt s(reader_, "PRAGMA integrity_check");
  std::string out;
  while (s.step()) out += (out.empty() ? "" : "; ") + s.text(0);
  return out;
}

}  // namespace rl::db
