// Attempts and submissions of the exercises (robustlab/db/exercises.hpp).
#include "robustlab/db/exercises.hpp"

#include "robustlab/db/sqlite.hpp"

namespace rl::db {

using nlohmann::json;

namespace {

constexpr const char* kColumns =
    "id, exercise, task, user_id, student, class, run_id, answers, submitted_at, late, exercise_hash, grade, points, "
    "max_points, passed, pending, override_points, override_comment, override_by, override_at";

json parsed(const std::string& text, json fallback) {
  try {
    return json::parse(text);
  } catch (const json::exception&) {
    return fallback;
  }
}

Submission rowOf(Stmt& s) {
  Submission r;
  r.id = s.i64(0);
  r.exercise = s.text(1);
  r.task = s.text(2);
  r.userId = s.i64(3);
  r.student = s.text(4);
  r.className = s.text(5);
  r.runId = s.isNull(6) ? 0 : s.i64(6);
  r.answers = parsed(s.text(7), json::object());
  r.submittedAt = s.text(8);
  r.late = s.i64(9) != 0;
  r.exerciseHash = s.text(10);
  r.grade = parsed(s.text(11), json());
  r.points = s.f64(12);
  r.maxPoints = s.f64(13);
  r.passed = s.i64(14) != 0;
  r.pending = s.i64(15) != 0;
  if (!s.isNull(16)) r.overridePoints = s.f64(16);
  r.overrideComment = s.text(17);
  r.overrideBy = s.text(18);
  r.overrideAt = s.text(19);
  return r;
}

}  // namespace

json Submission::json() const {
  nlohmann::json j = {{"id", id},
                      {"exercise", exercise},
                      {"task", task},
                      {"user_id", userId},
                      {"student", student},
                      {"class", className},
                      {"run", runId ? nlohmann::json(runId) : nlohmann::json()},
                      {"answers", answers},
                      {"submitted_at", submittedAt},
                      {"late", late},
                      {"exercise_hash", exerciseHash},
                      {"grade", grade},
                      {"points", points},
                      {"max_points", maxPoints},
                      {"passed", passed},
                      {"pending", pending},
                      {"final_points", finalPoints()},
                      {"override", nullptr}};
  if (overridePoints)
    j["override"] = {{"points", *overridePoints}, {"comment", overrideComment}, {"by", overrideBy}, {"at", overrideAt}};
  return j;
}

void addAttempt(Database& db, const Attempt& a) {
  db.write([&](sqlite3* c) {
    Stmt s(c, "INSERT INTO exercise_attempts (run_id, exercise, task, exercise_hash, created_at) VALUES (?,?,?,?,?)");
    s.bind(1, a.runId).bind(2, a.exercise).bind(3, a.task).bind(4, a.exerciseHash)
        .bind(5, a.createdAt.empty() ? isoNow() : a.createdAt).run();
  });
}

std::optional<Attempt> attemptOf(Database& db, long long runId) {
  return db.read([&](sqlite3* c) -> std::optional<Attempt> {
    Stmt s(c, "SELECT run_id, exercise, task, exercise_hash, created_at FROM exercise_attempts WHERE run_id=?");
    s.bind(1, runId);
    if (!s.step()) return std::nullopt;
    return Attempt{s.i64(0), s.text(1), s.text(2), s.text(3), s.text(4)};
  });
}

long long countSubmissions(Database& db, const std::string& exercise, const std::string& task, long long userId,
                           const std::string& student) {
  return db.read([&](sqlite3* c) {
    Stmt s(c, "SELECT count(*) FROM exercise_submissions WHERE exercise=? AND task=? AND user_id=? AND student=?");
    s.bind(1, exercise).bind(2, task).bind(3, userId).bind(4, student);
    s.step();
    return s.i64(0);
  });
}

Submission addSubmission(Database& db, Submission r) {
  if (r.submittedAt.empty()) r.submittedAt = isoNow();
  r.id = db.write([&](sqlite3* c) {
    Stmt s(c, "INSERT INTO exercise_submissions (exercise, task, user_id, student, class, run_id, answers, submitted_at, "
              "late, exercise_hash, grade, points, max_points, passed, pending) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
    s.bind(1, r.exercise).bind(2, r.task).bind(3, r.userId).bind(4, r.student).bind(5, r.className);
    if (r.runId) s.bind(6, r.runId);
    else s.bindNull(6);
    s.bind(7, r.answers.dump()).bind(8, r.submittedAt).bind(9, r.late ? 1 : 0).bind(10, r.exerciseHash)
        .bind(11, r.grade.dump()).bind(12, r.points).bind(13, r.maxPoints).bind(14, r.passed ? 1 : 0)
        .bind(15, r.pending ? 1 : 0).run();
    return static_cast<long long>(sqlite3_last_insert_rowid(c));
  });
  return r;
}

std::optional<Submission> getSubmission(Database& db, long long id) {
  return db.read([&](sqlite3* c) -> std::optional<Submission> {
    Stmt s(c, std::string("SELECT ") + kColumns + " FROM exercise_submissions WHERE id=?");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return rowOf(s);
  });
}

std::vector<Submission> listSubmissions(Database& db, const SubmissionFilter& f) {
  std::string where = " WHERE 1=1";
  if (!f.exercise.empty()) where += " AND exercise=?1";
  if (!f.task.empty()) where += " AND task=?2";
  if (f.userId) where += " AND user_id=?3";
  if (f.className) where += " AND class=?4 COLLATE NOCASE";
  if (f.runId) where += " AND run_id=?5";
  std::string sql = std::string("SELECT ") + kColumns + " FROM exercise_submissions" + where;
  if (f.latestOnly)
    sql += " AND id IN (SELECT max(id) FROM exercise_submissions GROUP BY exercise, task, user_id, student)";
  sql += " ORDER BY id DESC";
  return db.read([&](sqlite3* c) {
    Stmt s(c, sql);
    if (!f.exercise.empty()) s.bind(1, f.exercise);
    if (!f.task.empty()) s.bind(2, f.task);
    if (f.userId) s.bind(3, *f.userId);
    if (f.className) s.bind(4, *f.className);
    if (f.runId) s.bind(5, *f.runId);
    std::vector<Submission> out;
    while (s.step()) out.push_back(rowOf(s));
    return out;
  });
}

std::optional<Submission> overrideSubmission(Database& db, long long id, std::optional<double> points,
                                             const std::string& comment, const std::string& by) {
  db.write([&](sqlite3* c) {
    Stmt s(c, "UPDATE exercise_submissions SET override_points=?, override_comment=?, override_by=?, override_at=? "
              "WHERE id=?");
    if (points) s.bind(1, *points);
    else s.bindNull(1);
    s.bind(2, points ? comment : std::string()).bind(3, points ? by : std::string())
        .bind(4, points ? isoNow() : std::string()).bind(5, id).run();
  });
  return getSubmission(db, id);
}

void regradeSubmission(Database& db, long long id, const json& grade, double points, double maxPoints, bool passed,
                       bool pending, const std::string& exerciseHash) {
  db.write([&](sqlite3* c) {
    Stmt s(c, "UPDATE exercise_submissions SET grade=?, points=?, max_points=?, passed=?, pending=?, exercise_hash=? "
              "WHERE id=?");
    s.bind(1, grade.dump()).bind(2, points).bind(3, maxPoints).bind(4, passed ? 1 : 0).bind(5, pending ? 1 : 0)
        .bind(6, exerciseHash).bind(7, id).run();
  });
}

}  // namespace rl::db
