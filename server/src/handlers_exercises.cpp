// The teaching-lab exercises over the API (docs/exercises.md, docs/api.md):
// the catalogue, attempts (runs started for a task, with the exercise's locks,
// ranges, duration and plant change), submissions graded at once, the
// instructor's override, regrading, the preview of the reference solutions and
// the class's grade table (JSON and CSV).
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/db/exercises.hpp"
#include "robustlab/hardware/backend.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/server/access.hpp"
#include "robustlab/server/exercise_service.hpp"

#include <algorithm>
#include <set>
#include <sstream>

namespace rl::server {

using nlohmann::json;

ExerciseService::ExerciseService(const lab::ScenarioLibrary& lib, const std::filesystem::path& dir)
    : library_(lib, dir), cache_(lib) {
  for (const auto& e : library_.all())
    for (const auto& t : e.tasks)
      scenarios_[e.id + "/" + t.id] = std::make_unique<lab::Scenario>(exercises::taskScenario(t, lib.get(e.scenario)));
}

const lab::Scenario& ExerciseService::scenarioOf(const exercises::Exercise& e, const exercises::Task& t) const {
  return *scenarios_.at(e.id + "/" + t.id);
}

namespace {

ExerciseService& service(ApiServices& svc) {
  if (!svc.exercises) throw ApiError(404, "not_found", "this labd serves no exercises (start it with --exercises DIR)");
  return *svc.exercises;
}

const exercises::Exercise& exerciseOf(ApiServices& svc, RouteContext& ctx) {
  const auto& lib = service(svc).library();
  const std::string id = ctx.params.at("id");
  const auto* e = lib.find(id);
  if (!e) throw ApiError(404, "not_found", "there is no exercise '" + id + "'; allowed: " + join(lib.ids()), lib.ids());
  return *e;
}

const exercises::Task& taskOf(const exercises::Exercise& e, RouteContext& ctx) {
  const std::string id = ctx.params.at("task");
  const auto* t = e.findTask(id);
  if (!t)
    throw ApiError(404, "not_found", "exercise '" + e.id + "' has no task '" + id + "'; allowed: " + join(e.taskIds()),
                   e.taskIds());
  return *t;
}

// Who asks, as the exercises see them: the signed-in user (accounts), or the
// local user of a single-user labd, who is their own instructor.
struct Asker {
  long long userId = 0;
  std::string name = "local", displayName = "local user", className;
  bool teaches = true;  // instructors and admins: the grade table, overrides, preview
  bool admin = true;
};

Asker askerOf(RouteContext& ctx) {
  Asker a;
  if (ctx.principal.signedIn()) {
    a.userId = ctx.principal.id;
    a.name = ctx.principal.name;
    a.displayName = ctx.principal.displayName.empty() ? ctx.principal.name : ctx.principal.displayName;
    a.className = ctx.principal.className;
    a.admin = ctx.principal.role == db::Role::admin;
    a.teaches = a.admin || ctx.principal.role == db::Role::instructor;
  }
  return a;
}

void requireTeacher(RouteContext& ctx) {
  if (!askerOf(ctx).teaches) throw ApiError(403, "forbidden", "only an instructor may do this");
}

// The grades of `className` ("" : every submission, admins and the local user only).
void requireClass(ApiServices& svc, RouteContext& ctx, const std::string& className) {
  requireTeacher(ctx);
  if (svc.access && !className.empty() && !svc.access->accounts.findClass(className))
    throw ApiError(404, "not_found", "there is no class '" + className + "'");
  ctx.requireOn(Action::grade_exercise, ResourceOwner{0, className, false});
}

bool lateNow(const exercises::Exercise& e, const std::string& at) { return !e.deadline.empty() && at > e.deadline; }

json taskStanding(ApiServices& svc, const exercises::Exercise& e, const exercises::Task& t, const Asker& a) {
  const long long used = db::countSubmissions(svc.db, e.id, t.id, a.userId, a.name);
  json j = {{"submissions_used", used},
            {"submissions_left", e.submissions ? json(std::max<long long>(0, e.submissions - used)) : json()}};
  db::SubmissionFilter f;
  f.exercise = e.id;
  f.task = t.id;
  f.userId = a.userId;
  f.latestOnly = true;
  const auto latest = db::listSubmissions(svc.db, f);
  j["latest"] = nullptr;
  for (const auto& s : latest)
    if (s.student == a.name) j["latest"] = s.json();
  return j;
}

// The grade of `outcome` (null: no run) and `answers` for a task.
exercises::Grade gradeOf(ApiServices& svc, const exercises::Exercise& e, const exercises::Task& t,
                         const exercises::RunOutcome* outcome, const json& answers) {
  return exercises::grade(e, t, outcome, answers, service(svc).references().provider(e));
}

// A finished run of the task, as the grader sees it; ApiError naming what is wrong otherwise.
exercises::RunOutcome submittedRun(ApiServices& svc, RouteContext& ctx, const exercises::Exercise& e,
                                   const exercises::Task& t, long long runId, std::vector<std::string>& notes) {
  RunData d = runData(svc, runId, t.needsSeries());
  if (d.record.status == "running")
    throw ApiError(409, "conflict", "run " + std::to_string(runId) + " is still running; submit it when it has ended");
  const auto attempt = db::attemptOf(svc.db, runId);
  if (!attempt || attempt->exercise != e.id || attempt->task != t.id)
    throw ApiError(400, "bad_request",
                   "run " + std::to_string(runId) + " is not an attempt at task '" + t.id + "' of exercise '" + e.id +
                       "'; start runs for the task with POST /api/exercises/" + e.id + "/tasks/" + t.id + "/runs");
  if (attempt->exerciseHash != e.hash) notes.push_back("the exercise changed after this run started");
  if (ctx.principal.signedIn() && d.record.ownerId != ctx.principal.id)
    throw ApiError(403, "forbidden", "run " + std::to_string(runId) + " is not yours; submit a run you started for this task");
  std::shared_ptr<const lab::Recorder> series;
  if (t.needsSeries()) {
    if (d.live) series = std::shared_ptr<const lab::Recorder>(d.live, &d.live->recorder());
    else series = d.stored;
  }
  auto o = exercises::outcomeOf(d.record, series);
  const auto problems = exercises::runProblems(e, t, svc.lib.get(e.scenario), o);
  if (!problems.empty())
    throw ApiError(400, "bad_request", "run " + std::to_string(runId) + " cannot be submitted for task '" + t.id +
                                           "': " + join(problems));
  return o;
}

}  // namespace

Response getExercises(ApiServices& svc, RouteContext&) {
  json out = json::array();
  for (const auto& e : service(svc).library().all()) out.push_back(exercises::exerciseSummary(e));
  return jsonResponse(200, {{"exercises", out}});
}

Response getExercise(ApiServices& svc, RouteContext& ctx) {
  const auto& e = exerciseOf(svc, ctx);
  json j = exercises::exerciseJson(e, svc.lib, false);
  const Asker a = askerOf(ctx);
  j["late"] = lateNow(e, db::isoNow());
  for (std::size_t i = 0; i < e.tasks.size(); ++i) j["tasks"][i]["you"] = taskStanding(svc, e, e.tasks[i], a);
  return jsonResponse(200, j);
}

Response postExerciseRun(ApiServices& svc, RouteContext& ctx) {
  const auto& e = exerciseOf(svc, ctx);
  const auto& t = taskOf(e, ctx);
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"controller", "params", "mode", "speed", "backend"});
  if (!t.needsRun()) throw ApiError(400, "bad_request", "task '" + t.id + "' asks questions only; it needs no run");
  std::string controller = t.controllers.front();
  if (body.contains("controller")) {
    if (!body["controller"].is_string())
      throw ApiError(400, "wrong_type", "'controller' must be a string; allowed: " + join(t.controllers), t.controllers);
    controller = body["controller"].get<std::string>();
  }
  const ctrl::ParamValues params = body.contains("params") ? parseParams(body["params"], "params") : ctrl::ParamValues{};
  const lab::RunOptions opt = exercises::taskRunOptions(e, t, controller, params);
  db::RunRecord meta;
  meta.mode = "fast";
  if (body.contains("mode")) {
    const std::vector<std::string> modes = {"realtime", "fast"};
    if (!body["mode"].is_string() || std::find(modes.begin(), modes.end(), body["mode"].get<std::string>()) == modes.end())
      throw ApiError(400, "bad_request", "'mode' must be \"realtime\" or \"fast\", got " + body["mode"].dump(), modes);
    meta.mode = body["mode"].get<std::string>();
  }
  meta.speed = 1;
  if (body.contains("speed")) {
    if (!body["speed"].is_number() || !(body["speed"].get<double>() > 0) || body["speed"].get<double>() > 100)
      throw ApiError(400, "out_of_range", "'speed' must be a number in (0, 100], got " + body["speed"].dump());
    meta.speed = body["speed"].get<double>();
  }
  meta.backend = t.backend == "hardware" && !t.simulationAllowed ? "hardware" : "sim";
  if (body.contains("backend")) {
    std::vector<std::string> allowed = {t.backend == "hardware" ? "hardware" : "sim"};
    if (t.backend == "hardware" && t.simulationAllowed) allowed.push_back("sim");
    if (!body["backend"].is_string() ||
        std::find(allowed.begin(), allowed.end(), body["backend"].get<std::string>()) == allowed.end())
      throw ApiError(400, "bad_request", "'backend' of task '" + t.id + "' must be " + join(allowed) + ", got " +
                                             body["backend"].dump(), allowed);
    meta.backend = body["backend"].get<std::string>();
  }
  RunHooks hooks;
  lab::Experiment ex = lab::buildExperiment(service(svc).scenarioOf(e, t), opt);
  if (meta.backend == "hardware") {
    ctx.require(Action::start_hardware);
    if (!svc.hw) throw ApiError(409, "no_hardware", "labd was started without --hardware; run this task on the simulation");
    if (meta.mode != "realtime" || meta.speed != 1)
      throw ApiError(400, "bad_request", "a hardware run runs in real time at speed 1", {"realtime"});
    hooks = hardwareHooks(svc, ex);
  }
  meta.scenario = e.scenario;
  // The attempt belongs to the student (and their class), like any run they start.
  if (ctx.principal.signedIn()) {
    meta.ownerId = ctx.principal.id;
    meta.owner = ctx.principal.name;
    meta.className = ctx.principal.className;
  }
  std::shared_ptr<LiveRun> run;
  try {
    run = svc.runs.start(std::move(ex), std::move(meta), std::move(hooks));
  } catch (const hw::HardwareBusy& err) {
    throw ApiError(409, "conflict", err.what());
  } catch (const hw::HardwareError& err) {
    throw ApiError(503, "hardware_error", std::string("the hardware did not respond: ") + err.what());
  }
  db::addAttempt(svc.db, {run->meta.id, e.id, t.id, e.hash, ""});
  Response r = jsonResponse(201, {{"id", run->meta.id}, {"exercise", e.id}, {"task", t.id}});
  r.headers.emplace_back("Location", "/api/runs/" + std::to_string(run->meta.id));
  return r;
}

Response postSubmission(ApiServices& svc, RouteContext& ctx) {
  const auto& e = exerciseOf(svc, ctx);
  const auto& t = taskOf(e, ctx);
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"run", "answers"});
  const Asker a = askerOf(ctx);
  const json answers = body.value("answers", json::object());
  exercises::checkAnswers(t, answers);
  const long long used = db::countSubmissions(svc.db, e.id, t.id, a.userId, a.name);
  if (e.submissions && used >= e.submissions)
    throw ApiError(409, "conflict", "you have used your " + std::to_string(e.submissions) + " submissions of task '" + t.id +
                                        "'; ask your instructor if you need another");
  std::vector<std::string> notes;
  std::optional<exercises::RunOutcome> outcome;
  long long runId = 0;
  if (t.needsRun()) {
    if (!body.contains("run")) throw ApiError(400, "bad_request", "task '" + t.id + "' is graded on a run: give 'run' (its id)");
    if (!body["run"].is_number_integer() || body["run"].get<long long>() <= 0)
      throw ApiError(400, "wrong_type", "'run' must be a run id (a positive integer), got " + body["run"].dump());
    runId = body["run"].get<long long>();
    outcome = submittedRun(svc, ctx, e, t, runId, notes);
  } else if (body.contains("run")) {
    throw ApiError(400, "bad_request", "task '" + t.id + "' asks questions only; leave 'run' out");
  }
  auto g = gradeOf(svc, e, t, outcome ? &*outcome : nullptr, answers);
  for (auto& n : notes) g.notes.push_back(n);
  db::Submission s;
  s.exercise = e.id;
  s.task = t.id;
  s.userId = a.userId;
  s.student = a.name;
  s.className = a.className;
  s.runId = runId;
  s.answers = answers;
  s.submittedAt = db::isoNow();
  s.late = lateNow(e, s.submittedAt);
  if (s.late) g.notes.push_back("submitted after the deadline (" + e.deadline + ")");
  s.exerciseHash = e.hash;
  s.grade = g.json();
  s.points = g.points;
  s.maxPoints = g.maxPoints;
  s.passed = g.passed;
  s.pending = g.pending;
  s = db::addSubmission(svc.db, s);
  Response r = jsonResponse(201, s.json());
  r.headers.emplace_back("Location", "/api/submissions/" + std::to_string(s.id));
  return r;
}

Response listExerciseSubmissions(ApiServices& svc, RouteContext& ctx) {
  const auto& e = exerciseOf(svc, ctx);
  const Asker a = askerOf(ctx);
  db::SubmissionFilter f;
  f.exercise = e.id;
  if (auto it = ctx.query.find("task"); it != ctx.query.end()) f.task = it->second;
  f.latestOnly = ctx.query.count("latest") && ctx.query.at("latest") != "0";
  if (!a.teaches) f.userId = a.userId;
  auto rows = db::listSubmissions(svc.db, f);
  // Students: their own; instructors: their class's (and their own); admins: all.
  std::erase_if(rows, [&](const db::Submission& s) {
    const bool own = s.userId == a.userId && s.student == a.name;
    return !own && !(a.teaches && ctx.mayOn(Action::grade_exercise, ResourceOwner{s.userId, s.className, false}));
  });
  json out = json::array();
  for (const auto& s : rows) out.push_back(s.json());
  return jsonResponse(200, {{"submissions", out}});
}

Response getSubmission(ApiServices& svc, RouteContext& ctx) {
  const auto s = db::getSubmission(svc.db, ctx.idParam());
  const Asker a = askerOf(ctx);
  const bool own = s && s->userId == a.userId && s->student == a.name;
  if (!s || (!own && !(a.teaches && ctx.mayOn(Action::grade_exercise, ResourceOwner{s->userId, s->className, false}))))
    throw ApiError(404, "not_found", "there is no submission " + ctx.params.at("id"));
  return jsonResponse(200, s->json());
}

Response patchSubmission(ApiServices& svc, RouteContext& ctx) {
  requireTeacher(ctx);
  const long long id = ctx.idParam();
  const auto s = db::getSubmission(svc.db, id);
  if (!s) throw ApiError(404, "not_found", "there is no submission " + std::to_string(id));
  ctx.requireOn(Action::grade_exercise, ResourceOwner{s->userId, s->className, false});
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"points", "comment"});
  if (!body.contains("points")) throw ApiError(400, "bad_request", "give 'points' (a number, or null to remove the override)");
  std::optional<double> points;
  if (!body["points"].is_null()) {
    if (!body["points"].is_number())
      throw ApiError(400, "wrong_type", "'points' must be a number or null, got " + body["points"].dump());
    points = body["points"].get<double>();
    if (!(*points >= 0) || *points > s->maxPoints)
      throw ApiError(400, "out_of_range", "points " + lab::formatNumber(*points) + " is out of range; allowed: [0, " +
                                              lab::formatNumber(s->maxPoints) + "]");
  }
  std::string comment;
  if (body.contains("comment")) {
    if (!body["comment"].is_string()) throw ApiError(400, "wrong_type", "'comment' must be text");
    comment = body["comment"].get<std::string>();
    if (comment.size() > 4000) throw ApiError(400, "out_of_range", "'comment': at most 4000 characters");
  }
  if (points && comment.empty()) throw ApiError(400, "bad_request", "an override needs a 'comment' saying why");
  return jsonResponse(200, db::overrideSubmission(svc.db, id, points, comment, askerOf(ctx).name)->json());
}

Response postRegrade(ApiServices& svc, RouteContext& ctx) {
  requireTeacher(ctx);
  const auto& e = exerciseOf(svc, ctx);
  const bool all = ctx.query.count("all") && ctx.query.at("all") != "0";
  db::SubmissionFilter f;
  f.exercise = e.id;
  int regraded = 0, unchanged = 0;
  json skipped = json::array();
  for (const auto& s : db::listSubmissions(svc.db, f)) {
    if (!ctx.mayOn(Action::grade_exercise, ResourceOwner{s.userId, s.className, false})) continue;
    if (!all && s.exerciseHash == e.hash) {
      ++unchanged;
      continue;
    }
    const auto* t = e.findTask(s.task);
    if (!t) {
      skipped.push_back({{"id", s.id}, {"why", "the exercise has no task '" + s.task + "' any more"}});
      continue;
    }
    std::optional<exercises::RunOutcome> o;
    if (t->needsRun()) {
      if (!s.runId) {
        skipped.push_back({{"id", s.id}, {"why", "its run was deleted"}});
        continue;
      }
      auto rec = svc.db.getRun(s.runId, true);
      if (!rec) {
        skipped.push_back({{"id", s.id}, {"why", "its run was deleted"}});
        continue;
      }
      std::shared_ptr<const lab::Recorder> series;
      if (t->needsSeries()) series = std::shared_ptr<const lab::Recorder>(svc.db.loadSeries(s.runId));
      o = exercises::outcomeOf(*rec, series);
    }
    auto g = gradeOf(svc, e, *t, o ? &*o : nullptr, s.answers);
    g.notes.push_back("regraded after the exercise changed");
    if (s.late) g.notes.push_back("submitted after the deadline (" + e.deadline + ")");
    db::regradeSubmission(svc.db, s.id, g.json(), g.points, g.maxPoints, g.passed, g.pending, e.hash);
    ++regraded;
  }
  return jsonResponse(200, {{"exercise", e.id}, {"hash", e.hash}, {"regraded", regraded}, {"unchanged", unchanged},
                            {"skipped", skipped}});
}

Response getExercisePreview(ApiServices& svc, RouteContext& ctx) {
  requireTeacher(ctx);
  const auto& e = exerciseOf(svc, ctx);
  const auto checks = exercises::checkExercise(e, svc.lib, service(svc).references());
  json tasks = json::array();
  bool ok = true;
  for (const auto& c : checks) {
    ok = ok && c.ok();
    const auto* t = e.findTask(c.task);
    json tj = {{"task", c.task}, {"ok", c.ok()}, {"problems", c.problems}};
    if (c.reference) tj["reference"] = {{"solution", {{"controller", t->reference->controller}, {"params", t->reference->params},
                                                      {"answers", t->reference->answers}}},
                                        {"grade", c.reference->json()}};
    if (c.wrong) tj["wrong"] = {{"solution", {{"controller", t->wrong->controller}, {"params", t->wrong->params},
                                              {"answers", t->wrong->answers}, {"why", t->wrong->why}}},
                                {"grade", c.wrong->json()}};
    tasks.push_back(tj);
  }
  return jsonResponse(200, {{"exercise", e.id}, {"ok", ok}, {"tasks", tasks}});
}

namespace {

struct GradeTable {
  std::vector<const exercises::Exercise*> exercises;
  struct Row {
    long long userId = 0;
    std::string name, displayName, className;
    std::map<std::string, db::Submission> cells;  // "exercise/task" → latest
  };
  std::vector<Row> rows;
};

// `className` "" : every submission (the local user's lab without accounts).
GradeTable gradeTable(ApiServices& svc, const std::string& className, const std::string& exerciseFilter) {
  // With accounts, every student of the class has a row, submitted or not.
  std::vector<db::User> members;
  if (svc.access && !className.empty())
    for (auto& u : svc.access->accounts.listUsers(className))
      if (u.role == db::Role::student) members.push_back(std::move(u));
  GradeTable g;
  for (const auto& e : service(svc).library().all())
    if (exerciseFilter.empty() || e.id == exerciseFilter) g.exercises.push_back(&e);
  db::SubmissionFilter f;
  f.latestOnly = true;
  f.exercise = exerciseFilter;
  if (!className.empty()) f.className = className;
  std::map<std::pair<long long, std::string>, std::size_t> index;
  for (const auto& u : members) {
    index.emplace(std::make_pair(u.id, u.name), g.rows.size());
    g.rows.push_back({u.id, u.name, u.displayName.empty() ? u.name : u.displayName, u.className, {}});
  }
  for (const auto& s : db::listSubmissions(svc.db, f)) {
    const auto key = std::make_pair(s.userId, s.student);
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, g.rows.size()).first;
      g.rows.push_back({s.userId, s.student, s.student, s.className, {}});
    }
    g.rows[it->second].cells.emplace(s.exercise + "/" + s.task, s);
  }
  std::sort(g.rows.begin(), g.rows.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return g;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

Response getClassGrades(ApiServices& svc, RouteContext& ctx) {
  const std::string cls = ctx.params.at("class");
  requireClass(svc, ctx, cls == "-" ? "" : cls);
  const std::string ex = ctx.query.count("exercise") ? ctx.query.at("exercise") : "";
  const auto g = gradeTable(svc, cls == "-" ? "" : cls, ex);
  json exs = json::array();
  for (const auto* e : g.exercises) exs.push_back(exercises::exerciseSummary(*e));
  json students = json::array();
  for (const auto& r : g.rows) {
    json cells = json::object();
    double total = 0;
    for (const auto& [k, s] : r.cells) {
      cells[k] = {{"submission", s.id},  {"run", s.runId ? json(s.runId) : json()}, {"points", s.finalPoints()},
                  {"max_points", s.maxPoints}, {"passed", s.passed},          {"pending", s.pending},
                  {"late", s.late},      {"overridden", s.overridePoints.has_value()}, {"submitted_at", s.submittedAt}};
      total += s.finalPoints();
    }
    students.push_back({{"user_id", r.userId}, {"name", r.name}, {"display_name", r.displayName}, {"class", r.className},
                        {"cells", cells}, {"total", total}});
  }
  return jsonResponse(200, {{"class", cls}, {"exercises", exs}, {"students", students}});
}

// Columns a gradebook imports: the user's login name first (Moodle's "username",
// Canvas's "SIS Login ID"), then one column of points per task and a total.
Response getClassGradesCsv(ApiServices& svc, RouteContext& ctx) {
  const std::string cls = ctx.params.at("class");
  requireClass(svc, ctx, cls == "-" ? "" : cls);
  const std::string ex = ctx.query.count("exercise") ? ctx.query.at("exercise") : "";
  const auto g = gradeTable(svc, cls == "-" ? "" : cls, ex);
  std::ostringstream os;
  os << "username,display_name,class";
  double max = 0;
  for (const auto* e : g.exercises)
    for (const auto& t : e->tasks) {
      os << "," << csvField(e->id + " " + t.id + " (" + lab::formatNumber(t.maxPoints()) + ")");
      max += t.maxPoints();
    }
  os << "," << csvField("total (" + lab::formatNumber(max) + ")") << ",late\r\n";
  for (const auto& r : g.rows) {
    os << csvField(r.name) << "," << csvField(r.displayName) << "," << csvField(r.className);
    double total = 0;
    std::string late;
    for (const auto* e : g.exercises)
      for (const auto& t : e->tasks) {
        os << ",";
        if (auto it = r.cells.find(e->id + "/" + t.id); it != r.cells.end()) {
          os << lab::formatNumber(it->second.finalPoints());
          total += it->second.finalPoints();
          if (it->second.late) late += (late.empty() ? "" : " ") + e->id + "/" + t.id;
        }
      }
    os << "," << lab::formatNumber(total) << "," << csvField(late) << "\r\n";
  }
  Response r;
  r.status = 200;
  r.contentType = "text/csv; charset=utf-8";
  r.body = os.str();
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"grades-" + (cls == "-" ? std::string("all") : cls) + ".csv\"");
  return r;
}

}  // namespace rl::server
