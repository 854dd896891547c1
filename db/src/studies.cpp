#include "robustlab/db/studies.hpp"

#include "robustlab/db/sqlite.hpp"

namespace rl::db {

using nlohmann::json;

namespace {

constexpr const char* kStudyColumns =
    "s.id, s.name, s.kind, s.title, s.scenario, s.controller, s.hash, s.spec, s.total, s.status, s.created_at, "
    "s.updated_at, s.result, (SELECT count(*) FROM study_runs r WHERE r.study_id = s.id)";

StudyRecord readStudy(Stmt& s) {
  StudyRecord r;
  r.id = s.i64(0);
  r.name = s.text(1);
  r.kind = s.text(2);
  r.title = s.text(3);
  r.scenario = s.text(4);
  r.controller = s.text(5);
  r.hash = s.text(6);
  r.spec = json::parse(s.text(7), nullptr, false);
  r.total = s.i64(8);
  r.status = s.text(9);
  r.createdAt = s.text(10);
  r.updatedAt = s.text(11);
  r.result = json::parse(s.text(12), nullptr, false);
  r.done = s.i64(13);
  return r;
}

constexpr const char* kRunColumns =
    "idx, point, plant, seed, status, t_end, steps, cause, params, plant_values, conditions_hold, feasible, "
    "violations, objective, objectives, metrics, run_id, axis_metrics";

StudyRunRecord readRun(Stmt& s) {
  StudyRunRecord r;
  r.index = s.i64(0);
  r.point = s.i64(1);
  r.plant = s.i64(2);
  r.seed = static_cast<std::uint64_t>(s.i64(3));
  r.status = s.text(4);
  r.tEnd = s.f64(5);
  r.steps = s.i64(6);
  r.cause = s.text(7);
  r.params = json::parse(s.text(8), nullptr, false);
  r.plantValues = json::parse(s.text(9), nullptr, false);
  r.conditionsHold = s.i64(10) != 0;
  r.feasible = s.i64(11) != 0;
  r.violations = json::parse(s.text(12), nullptr, false);
  if (!s.isNull(13)) r.objective = s.f64(13);
  r.objectives = json::parse(s.text(14), nullptr, false);
  r.metrics = json::parse(s.text(15), nullptr, false);
  if (!s.isNull(16)) r.runId = s.i64(16);
  r.axisMetrics = json::parse(s.text(17), nullptr, false);
  return r;
}

std::optional<StudyRecord> findOn(sqlite3* c, const std::string& name, const std::string& kind) {
  Stmt s(c, (std::string("SELECT ") + kStudyColumns + " FROM studies s WHERE s.name=? AND s.kind=?").c_str());
  s.bind(1, name).bind(2, kind);
  if (!s.step()) return std::nullopt;
  return readStudy(s);
}

}  // namespace

StudyRecord StudyStore::open(const StudyRecord& r, bool replace) {
  return db_.write([&](sqlite3* c) {
    Transaction tx(c);
    if (auto existing = findOn(c, r.name, r.kind)) {
      if (existing->hash == r.hash) {
        Stmt u(c, "UPDATE studies SET status='running', updated_at=? WHERE id=?");
        u.bind(1, isoNow()).bind(2, existing->id);
        u.run();
        tx.commit();
        existing->status = "running";
        return *existing;
      }
      if (!replace)
        throw DbError("study '" + r.name + "' is already in '" + db_.path().string() +
                      "' with a different definition (its file or its preset changed); give the study another id, "
                      "use another --db, or --replace to discard the stored results");
      Stmt d(c, "DELETE FROM studies WHERE id=?");
      d.bind(1, existing->id);
      d.run();
    }
    const std::string now = isoNow();
    Stmt s(c,
           "INSERT INTO studies (name, kind, title, scenario, controller, hash, spec, total, status, created_at, "
           "updated_at, result) VALUES (?,?,?,?,?,?,?,?,?,?,?,?)");
    s.bind(1, r.name).bind(2, r.kind).bind(3, r.title).bind(4, r.scenario).bind(5, r.controller).bind(6, r.hash);
    s.bind(7, r.spec.dump()).bind(8, r.total).bind(9, std::string("running")).bind(10, now).bind(11, now);
    s.bind(12, r.result.dump());
    s.run();
    StudyRecord out = r;
    out.id = sqlite3_last_insert_rowid(c);
    out.status = "running";
    out.createdAt = out.updatedAt = now;
    out.done = 0;
    tx.commit();
    return out;
  });
}

std::optional<StudyRecord> StudyStore::find(const std::string& name, const std::string& kind) {
  return db_.read([&](sqlite3* c) { return findOn(c, name, kind); });
}

std::optional<StudyRecord> StudyStore::get(long long id) {
  return db_.read([&](sqlite3* c) -> std::optional<StudyRecord> {
    Stmt s(c, (std::string("SELECT ") + kStudyColumns + " FROM studies s WHERE s.id=?").c_str());
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return readStudy(s);
  });
}

std::vector<StudyRecord> StudyStore::list() {
  return db_.read([&](sqlite3* c) {
    Stmt s(c, (std::string("SELECT ") + kStudyColumns + " FROM studies s ORDER BY s.id DESC").c_str());
    std::vector<StudyRecord> out;
    while (s.step()) out.push_back(readStudy(s));
    return out;
  });
}

bool StudyStore::remove(long long id) {
  return db_.write([&](sqlite3* c) {
    Stmt s(c, "DELETE FROM studies WHERE id=?");
    s.bind(1, id);
    s.run();
    return sqlite3_changes(c) > 0;
  });
}

std::vector<long long> StudyStore::doneIndices(long long studyId) {
  return db_.read([&](sqlite3* c) {
    Stmt s(c, "SELECT idx FROM study_runs WHERE study_id=? ORDER BY idx");
    s.bind(1, studyId);
    std::vector<long long> out;
    while (s.step()) out.push_back(s.i64(0));
    return out;
  });
}

void StudyStore::insertRuns(long long studyId, std::span<const StudyRunRecord> runs, bool replace) {
  if (runs.empty()) return;
  db_.write([&](sqlite3* c) {
    Transaction tx(c);
    Stmt s(c, (std::string(replace ? "INSERT OR REPLACE" : "INSERT OR IGNORE") + " INTO study_runs (study_id, " + kRunColumns +
               ") VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)")
                  .c_str());
    for (const auto& r : runs) {
      s.bind(1, studyId).bind(2, r.index).bind(3, r.point).bind(4, r.plant).bind(5, static_cast<long long>(r.seed));
      s.bind(6, r.status).bind(7, r.tEnd).bind(8, r.steps).bind(9, r.cause).bind(10, r.params.dump());
      s.bind(11, r.plantValues.dump()).bind(12, static_cast<long long>(r.conditionsHold));
      s.bind(13, static_cast<long long>(r.feasible)).bind(14, r.violations.dump());
      if (r.objective) s.bind(15, *r.objective);
      else s.bindNull(15);
      s.bind(16, r.objectives.dump()).bind(17, r.metrics.dump());
      if (r.runId) s.bind(18, *r.runId);
      else s.bindNull(18);
      s.bind(19, r.axisMetrics.dump());
      s.run();
    }
    Stmt u(c, "UPDATE studies SET updated_at=? WHERE id=?");
    u.bind(1, isoNow()).bind(2, studyId);
    u.run();
    tx.commit();
  });
}

std::vector<StudyRunRecord> StudyStore::runs(long long studyId, long long offset, long long limit) {
  return db_.read([&](sqlite3* c) {
    Stmt s(c, (std::string("SELECT ") + kRunColumns +
               " FROM study_runs WHERE study_id=? ORDER BY idx LIMIT ? OFFSET ?")
                  .c_str());
    s.bind(1, studyId).bind(2, limit).bind(3, offset);
    std::vector<StudyRunRecord> out;
    while (s.step()) out.push_back(readRun(s));
    return out;
  });
}

std::optional<StudyRunRecord> StudyStore::run(long long studyId, long long index) {
  return db_.read([&](sqlite3* c) -> std::optional<StudyRunRecord> {
    Stmt s(c, (std::string("SELECT ") + kRunColumns + " FROM study_runs WHERE study_id=? AND idx=?").c_str());
    s.bind(1, studyId).bind(2, index);
    if (!s.step()) return std::nullopt;
    return readRun(s);
  });
}

std::vector<long long> StudyStore::best(long long studyId, int n) {
  return db_.read([&](sqlite3* c) {
    Stmt s(c,
           "SELECT idx FROM study_runs WHERE study_id=? AND feasible=1 AND objective IS NOT NULL "
           "ORDER BY objective, idx LIMIT ?");
    s.bind(1, studyId).bind(2, static_cast<long long>(n));
    std::vector<long long> out;
    while (s.step()) out.push_back(s.i64(0));
    return out;
  });
}

long long StudyStore::count(long long studyId) {
  return db_.read([&](sqlite3* c) {
    Stmt s(c, "SELECT count(*) FROM study_runs WHERE study_id=?");
    s.bind(1, studyId);
    return s.step() ? s.i64(0) : 0LL;
  });
}

void StudyStore::linkSeries(long long studyId, long long index, long long runId) {
  db_.write([&](sqlite3* c) {
    Stmt s(c, "UPDATE study_runs SET run_id=? WHERE study_id=? AND idx=?");
    s.bind(1, runId).bind(2, studyId).bind(3, index);
    s.run();
  });
}

void StudyStore::setStatus(long long studyId, const std::string& status) {
  db_.write([&](sqlite3* c) {
    Stmt s(c, "UPDATE studies SET status=?, updated_at=? WHERE id=?");
    s.bind(1, status).bind(2, isoNow()).bind(3, studyId);
    s.run();
  });
}

StudyTally StudyStore::tally(long long studyId) {
  return db_.read([&](sqlite3* c) {
    Stmt s(c,
           "SELECT count(*), coalesce(sum(feasible), 0), coalesce(sum(status = 'diverged'), 0), "
           "coalesce(sum(status <> 'completed'), 0), coalesce(sum(conditions_hold = 0), 0) "
           "FROM study_runs WHERE study_id=?");
    s.bind(1, studyId);
    StudyTally t;
    if (s.step()) {
      t.runs = s.i64(0);
      t.feasible = s.i64(1);
      t.diverged = s.i64(2);
      t.notCompleted = s.i64(3);
      t.conditionsFail = s.i64(4);
    }
    return t;
  });
}

int StudyStore::markInterrupted() {
  return db_.write([&](sqlite3* c) {
    Stmt s(c, "UPDATE studies SET status='interrupted', updated_at=? WHERE status IN ('running', 'queued')");
    s.bind(1, isoNow());
    s.run();
    return sqlite3_changes(c);
  });
}

void StudyStore::setResult(long long studyId, const json& result) {
  db_.write([&](sqlite3* c) {
    Stmt s(c, "UPDATE studies SET result=?, updated_at=? WHERE id=?");
    s.bind(1, result.dump()).bind(2, isoNow()).bind(3, studyId);
    s.run();
  });
}

}  // namespace rl::db
