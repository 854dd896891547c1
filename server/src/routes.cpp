// THE route table of labd: one row per endpoint. Add an endpoint by adding a
// row here and its handler in server/src/handlers_<area>.cpp; the router, the
// guard, the route test and docs/api.md (the block between the route markers,
// regenerated with `labd --print-routes`) follow from it.
#include "robustlab/server/routes.hpp"

#include "handlers.hpp"

#include <array>
#include <sstream>

namespace rl::server {

namespace {

using A = Action;
using R = Resource;

const std::array kRoutes = {
    // Catalogue
    Route{"GET", "/api/health", A::public_, R::none, getHealth,
          "status, version, active runs, free disk and the database's state", Exec::io},
    Route{"GET", "/api/scenarios", A::catalogue, R::none, getScenarios, "the scenario presets"},
    Route{"GET", "/api/controllers", A::catalogue, R::none, getControllers, "controllers, parameter schemas, signals"},
    Route{"GET", "/api/metrics", A::catalogue, R::none, getMetricDefinitions,
          "the metrics: label, symbol, unit and one-line definition of each"},
    Route{"POST", "/api/conditions", A::catalogue, R::none, postConditions,
          "stability conditions of a gain set, without running it"},
    // Runs
    Route{"POST", "/api/runs", A::start_run, R::none, postRun,
          "start a run (simulation, or the arm with backend \"hardware\")"},
    Route{"GET", "/api/runs", A::read_run, R::none, listRuns, "the runs, newest first, filtered"},
    Route{"GET", "/api/runs/{id}", A::read_run, R::run, getRun, "a run: summary, gains, events, metrics"},
    Route{"PATCH", "/api/runs/{id}", A::share_run, R::run, patchRun, "share a run with everyone signed in, or stop sharing it"},
    Route{"DELETE", "/api/runs/{id}", A::delete_run, R::run, deleteRun, "delete a run (a running run is stopped first)"},
    Route{"PATCH", "/api/runs/{id}/params", A::control_run, R::run, patchRunParams, "change gains while the run runs"},
    Route{"POST", "/api/runs/{id}/stop", A::control_run, R::run, postRunStop, "stop a run"},
    Route{"POST", "/api/runs/{id}/store", A::control_run, R::run, postRunStore,
          "store again a run whose storing failed (disk full); its samples wait in memory"},
    Route{"POST", "/api/runs/{id}/conditions", A::read_run, R::run, postRunConditions,
          "stability conditions over the run's current gains"},
    Route{"GET", "/api/runs/{id}/series", A::read_run, R::run, getRunSeries, "samples, by channel and time window"},
    Route{"GET", "/api/runs/{id}/export.csv", A::read_run, R::run, getRunCsv, "the samples as CSV"},
    Route{"GET", "/api/runs/{id}/export.json", A::read_run, R::run, getRunJson, "the run and its samples as JSON"},
    Route{"GET", "/api/runs/{id}/export.mat", A::read_run, R::run, getRunMat,
          "the run as a MATLAB file: samples, gains, events, metrics"},
    Route{"GET", "/api/runs/{id}/report.html", A::read_run, R::run, getRunReport,
          "the run's report (HTML; ?paper=a4 or letter for printing)"},
    Route{"GET", "/api/runs/{id}/report.pdf", A::read_run, R::run, getRunReportPdf,
          "the run's report as PDF (?paper=a4 or letter; 503 when Chromium is missing)"},
    Route{"GET", "/api/compare", A::read_run, R::none, getCompare, "several runs on a common time grid"},
    Route{"GET", "/api/compare/report.html", A::read_run, R::none, getCompareReport,
          "a comparison report of 2–8 runs (HTML)"},
    Route{"GET", "/api/compare/report.pdf", A::read_run, R::none, getCompareReportPdf,
          "a comparison report of 2–8 runs as PDF"},
    Route{"GET", "/ws/runs/{id}", A::read_run, R::run, getRunStream, "a run's live stream (WebSocket upgrade; frames below)"},
    // History as a dashboard (handlers_history.cpp)
    Route{"GET", "/api/history", A::read_run, R::none, getHistory,
          "runs with metric columns, tags and notes: sort by any metric, search by controller, tag and gain"},
    Route{"GET", "/api/runs/{id}/annotations", A::read_run, R::run, getRunAnnotations, "a run's tags and notes"},
    Route{"PUT", "/api/runs/{id}/annotations", A::control_run, R::run, putRunAnnotations, "set a run's tags and notes"},
    Route{"GET", "/api/robots/{name}", A::catalogue, R::none, getRobot, "a robot description (URDF) for the 3D view"},
    // Hardware
    Route{"GET", "/api/hardware", A::read_hardware, R::none, getHardware, "the arm: owner, torque, bus health, events"},
    Route{"POST", "/api/hardware/estop", A::estop, R::none, postHardwareEstop,
          "emergency stop: torque off on every servo, the owning run stopped"},
    Route{"GET", "/api/hardware/camera", A::watch_camera, R::none, getCameraStatus,
          "the camera relay (labd --camera): connected, frames, error"},
    Route{"GET", "/api/hardware/camera.jpg", A::watch_camera, R::none, getCameraFrame,
          "the camera's latest frame (JPEG; ?after=N: 204 while frame N is the latest)"},
    // The arm's calendar (hardware sessions)
    Route{"GET", "/api/slots", A::read_bookings, R::none, listSlots, "the arm's slots (?from=&to=, ISO 8601) and the queue"},
    Route{"POST", "/api/slots", A::manage_slots, R::none, postSlots, "publish slots: {from, to, length_minutes, class?}"},
    Route{"DELETE", "/api/slots/{id}", A::manage_slots, R::slot, deleteSlot, "delete a slot"},
    Route{"POST", "/api/slots/{id}/booking", A::book_hardware, R::none, postBooking, "book a slot for yourself"},
    Route{"DELETE", "/api/slots/{id}/booking", A::book_hardware, R::slot, deleteBooking, "cancel a booking"},
    Route{"POST", "/api/hardware/queue", A::book_hardware, R::none, postQueue, "queue for the next free slot"},
    Route{"DELETE", "/api/hardware/queue", A::book_hardware, R::none, deleteQueue, "leave the queue"},
    // Accounts
    Route{"POST", "/api/login", A::public_, R::none, postLogin, "sign in: {user, password} → the session cookie"},
    Route{"POST", "/api/logout", A::public_, R::none, postLogout, "sign out (ends the session)"},
    Route{"GET", "/api/me", A::public_, R::none, getMe, "who is asking, the mode (single-user or accounts), what they may do"},
    Route{"POST", "/api/me/password", A::own_account, R::none, postMyPassword, "change your password: {old, new}"},
    Route{"GET", "/api/tokens", A::own_account, R::none, listTokens, "your API tokens (without their secrets)"},
    Route{"POST", "/api/tokens", A::own_account, R::none, postToken, "create an API token: {name} → the secret, once"},
    Route{"DELETE", "/api/tokens/{id}", A::own_account, R::token, deleteToken, "revoke an API token"},
    Route{"GET", "/api/users", A::manage_users, R::none, listUsers, "users (instructors: their class)"},
    Route{"POST", "/api/users", A::manage_users, R::none, postUser,
          "add a user: {name, role, class?, display_name?, password?} (a generated password is returned once)"},
    Route{"GET", "/api/users/{name}", A::manage_users, R::user, getUser, "a user"},
    Route{"PATCH", "/api/users/{name}", A::manage_users, R::user, patchUser, "change a user's role, class or display name"},
    Route{"DELETE", "/api/users/{name}", A::manage_users, R::user, deleteUser, "remove a user (their runs stay)"},
    Route{"POST", "/api/users/{name}/password", A::manage_users, R::user, postUserPassword,
          "set (or generate) a user's password; ends their sessions"},
    Route{"GET", "/api/classes", A::manage_users, R::none, listClasses, "classes and their sizes"},
    Route{"POST", "/api/classes", A::manage_classes, R::none, postClass, "create a class: {name, title?}"},
    Route{"GET", "/api/audit", A::read_audit, R::none, getAudit,
          "the audit log, newest first (?user=&action=&class=&from=&to=&limit=&offset=)"},
    Route{"GET", "/api/audit.csv", A::read_audit, R::none, getAuditCsv, "the audit log as CSV (same filters)"},
    // Studies (handlers_studies.cpp): many runs over gains and plants on the server's cores
    Route{"POST", "/api/studies", A::run_study, R::none, postStudy,
          "run a study (the JSON of a study file; ?replace=true, ?jobs=N) in labd's study pool; 202 and its stream"},
    Route{"GET", "/api/studies", A::read_study, R::none, listStudies, "the studies, newest first, with live progress"},
    Route{"GET", "/api/studies/{id}", A::read_study, R::none, getStudy,
          "a study: its file, progress, tallies (feasible, diverged, conditions failing) and best runs"},
    Route{"GET", "/api/studies/{id}/runs", A::read_study, R::none, getStudyRuns,
          "a study's runs (gains, plant, status, objective, metrics per joint and per axis), ?offset, ?limit"},
    Route{"GET", "/api/studies/{id}/runs/{index}", A::read_study, R::none, getStudyRun,
          "one run of a study, with the whole gain set, duration and seed it ran with (to run it again)"},
    Route{"GET", "/api/studies/{id}/export.csv", A::read_study, R::none, getStudyCsv, "a study's runs as CSV"},
    Route{"GET", "/api/studies/{id}/export.json", A::read_study, R::none, getStudyJson, "a study and its runs as JSON"},
    Route{"POST", "/api/studies/{id}/cancel", A::run_study, R::none, postStudyCancel,
          "stop a study after its runs under way (what finished is kept; send it again to resume)"},
    Route{"DELETE", "/api/studies/{id}", A::run_study, R::none, deleteStudy, "delete a stored study and its runs"},
    Route{"GET", "/ws/studies/{id}", A::read_study, R::none, getStudyStream,
          "a study's progress (WebSocket upgrade; frames in Studies below)"},
    // Exercises (handlers_exercises.cpp; docs/exercises.md)
    Route{"GET", "/api/exercises", A::catalogue, R::none, getExercises, "the exercises: title, preset, tasks, points"},
    Route{"GET", "/api/exercises/{id}", A::catalogue, R::none, getExercise,
          "an exercise: instructions, what the student may set, tasks, criteria, questions, the asker's standing"},
    Route{"POST", "/api/exercises/{id}/tasks/{task}/runs", A::submit_exercise, R::none, postExerciseRun,
          "start an attempt at a task (the exercise's locks, ranges, duration and plant change)"},
    Route{"POST", "/api/exercises/{id}/tasks/{task}/submissions", A::submit_exercise, R::none, postSubmission,
          "submit a run and answers for a task: the grade, per criterion and question"},
    Route{"GET", "/api/exercises/{id}/submissions", A::read_run, R::none, listExerciseSubmissions,
          "submissions of an exercise (students: their own)"},
    Route{"POST", "/api/exercises/{id}/regrade", A::grade_exercise, R::none, postRegrade,
          "regrade the submissions made before the exercise changed (?all=1: every one)"},
    Route{"GET", "/api/exercises/{id}/preview", A::grade_exercise, R::none, getExercisePreview,
          "run every task's reference solution and wrong answer and grade them"},
    Route{"GET", "/api/submissions/{id}", A::read_run, R::none, getSubmission, "a submission and its grade"},
    Route{"PATCH", "/api/submissions/{id}", A::grade_exercise, R::none, patchSubmission,
          "override a submission's points with a comment (null points: remove the override)"},
    Route{"GET", "/api/classes/{class}/grades", A::grade_exercise, R::none, getClassGrades,
          "the class's grade table: students × tasks (class \"-\": every submission)"},
    Route{"GET", "/api/classes/{class}/grades.csv", A::grade_exercise, R::none, getClassGradesCsv,
          "the class's grade table as CSV for a gradebook"},
    // The dashboard (anything outside /api/ and /ws/)
    Route{"GET", "/{*path}", A::public_, R::none, getStaticFile, "the dashboard's files"},
};

std::vector<std::string_view> segments(std::string_view p) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < p.size()) {
    while (i < p.size() && p[i] == '/') ++i;
    const std::size_t j = p.find('/', i);
    const std::size_t end = j == std::string_view::npos ? p.size() : j;
    if (end > i) out.push_back(p.substr(i, end - i));
    i = end;
  }
  return out;
}

bool matches(const Route& r, const std::string& path, std::map<std::string, std::string>& params) {
  const auto pat = segments(r.pattern);
  const auto got = segments(path);
  for (std::size_t i = 0; i < pat.size(); ++i) {
    const auto seg = pat[i];
    if (seg.size() > 3 && seg.substr(0, 2) == "{*") {
      // The rest of the path; never the API's own prefixes.
      if (!got.empty() && (got[0] == "api" || got[0] == "ws")) return false;
      params[std::string(seg.substr(2, seg.size() - 3))] = path;
      return true;
    }
    if (i >= got.size()) return false;
    if (seg.size() > 2 && seg.front() == '{' && seg.back() == '}') params[std::string(seg.substr(1, seg.size() - 2))] = std::string(got[i]);
    else if (seg != got[i]) return false;
  }
  return got.size() == pat.size();
}

}  // namespace

std::span<const Route> routes() { return kRoutes; }

std::vector<RouteMatch> matchRoutes(const std::string& path) {
  std::vector<RouteMatch> out;
  for (const auto& r : kRoutes) {
    std::map<std::string, std::string> params;
    if (matches(r, path, params)) out.push_back({&r, std::move(params)});
  }
  return out;
}

std::string routesMarkdown() {
  std::ostringstream os;
  os << "| method | path | permission | what |\n|---|---|---|---|\n";
  for (const auto& r : kRoutes)
    os << "| " << r.method << " | `" << r.pattern << "` | `" << actionName(r.action) << "` | " << r.doc << " |\n";
  return os.str();
}

}  // namespace rl::server
