// Reports of a run and of several runs (server/src/report/): HTML, PDF and
// MATLAB. The author's notes are the run's annotations (PUT /api/runs/{id}/annotations).
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/db/exercises.hpp"
#include "robustlab/db/history.hpp"
#include "robustlab/server/exercise_service.hpp"
#include "robustlab/server/mat_export.hpp"
#include "robustlab/server/pdf.hpp"
#include "robustlab/server/report.hpp"

namespace rl::server {

using nlohmann::json;

namespace {

ReportOptions reportOptions(const RouteContext& ctx) {
  ReportOptions opt;
  if (auto it = ctx.query.find("paper"); it != ctx.query.end() && !it->second.empty()) {
    const auto p = parsePaper(it->second);
    if (!p) throw ApiError(400, "bad_request", "paper='" + it->second + "' is not a paper size; allowed: a4, letter",
                           {"a4", "letter"});
    opt.paper = *p;
  }
  return opt;
}

// "Title (id)", or the id alone when the title is not known.
std::string titled(const std::string& title, const std::string& id) {
  return title.empty() || title == id ? id : title + " (" + id + ")";
}

// The grade of a submission as the report's grade section reads it: the points
// that count (the instructor's when overridden), each criterion and question,
// when it was handed in, the instructor's override and the grader's notes.
json gradeOfSubmission(const db::Submission& s) {
  json g = {{"score", s.finalPoints()}, {"max", s.maxPoints}, {"exercise", s.exercise}};
  if (s.pending) g["verdict"] = "an answer awaits the instructor's grade";
  else g["passed"] = s.passed;
  json items = json::array();
  for (const auto& c : s.grade.value("criteria", json::array())) {
    items.push_back({{"name", c.value("name", std::string())}, {"points", c.value("earned", 0.0)},
                     {"max", c.value("points", 0.0)}, {"passed", c.value("passed", json())},
                     {"measured", c.value("measured", json())}, {"detail", c.value("feedback", std::string())}});
  }
  for (const auto& q : s.grade.value("questions", json::array()))
    items.push_back({{"name", "question '" + q.value("id", std::string()) + "'"}, {"points", q.value("earned", 0.0)},
                     {"max", q.value("points", 0.0)}, {"passed", q.value("passed", json())},
                     {"detail", q.value("feedback", std::string())}});
  if (!items.empty()) g["criteria"] = items;
  g["submitted_at"] = s.submittedAt;
  g["late"] = s.late;
  if (s.overridePoints)
    g["override"] = {{"points", *s.overridePoints}, {"graded", s.points}, {"by", s.overrideBy}, {"comment", s.overrideComment}};
  g["notes"] = s.grade.value("notes", json::array());
  return g;
}

// A run started for an exercise's task: the exercise and task it was for and,
// once handed in, the grade of its latest submission — for the student whose
// run it is and for those who grade their class (another reader of the run,
// were it shared, sees no grade).
void addExercise(ApiServices& svc, const RouteContext& ctx, const db::RunRecord& run, json& j) {
  const long long runId = run.id;
  const auto attempt = db::attemptOf(svc.db, runId);
  if (!attempt) return;
  std::string exercise = attempt->exercise, task = attempt->task;
  if (svc.exercises)
    if (const auto* e = svc.exercises->library().find(attempt->exercise)) {
      exercise = titled(e->title, e->id);
      if (const auto* t = e->findTask(attempt->task)) task = titled(t->title, t->id);
      if (!e->course.empty()) j["course"] = e->course;
    }
  j["exercise"] = exercise;
  j["task"] = task;
  db::SubmissionFilter f;
  f.runId = runId;
  const bool mayReadGrade = (ctx.principal.signedIn() && ctx.principal.id == run.ownerId) ||
                            ctx.mayOn(Action::grade_exercise, ResourceOwner{run.ownerId, run.className, false});
  if (!mayReadGrade) return;
  const auto subs = db::listSubmissions(svc.db, f);  // newest first
  if (!subs.empty()) j["grade"] = gradeOfSubmission(subs.front());
}

// The run's detail for a report: the record plus its tags and notes, and its
// exercise and grade when it was an attempt at one.
json reportDetail(ApiServices& svc, const RouteContext& ctx, const RunData& d) {
  json j = detailJson(d.record);
  const auto a = db::getAnnotations(svc.db, d.record.id);
  if (!a.notes.empty()) j["report_notes"] = a.notes;
  if (!a.tags.empty()) j["tags"] = a.tags;
  addExercise(svc, ctx, d.record, j);
  return j;
}

Response withBody(std::string type, std::string body) {
  Response r;
  r.contentType = std::move(type);
  r.body = std::move(body);
  return r;
}

Response attachment(Response r, const std::string& filename) {
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"" + filename + "\"");
  return r;
}

Response pdfResponse(const std::string& html, const std::string& filename) {
  try {
    // A request waits a moment for one of the two printers, never its whole timeout on a worker.
    PdfOptions opt;
    opt.turnWait = std::chrono::seconds(3);
    return attachment(withBody("application/pdf", htmlToPdf(html, opt)), filename);
  } catch (const PdfError& e) {
    switch (e.kind()) {
      case PdfError::Kind::unavailable: throw ApiError(503, "pdf_unavailable", e.what());
      case PdfError::Kind::busy: throw ApiError(503, "pdf_busy", e.what());
      case PdfError::Kind::timeout: throw ApiError(503, "pdf_timeout", e.what());
      case PdfError::Kind::failed: break;
    }
    throw ApiError(500, "pdf_failed", e.what());
  }
}

std::vector<ReportRun> compareInput(ApiServices& svc, RouteContext& ctx, std::vector<RunData>& data) {
  data = compareRuns(svc, ctx);
  if (data.size() < 2)
    throw ApiError(400, "out_of_range", "a comparison report needs 2 to 8 runs; got " + std::to_string(data.size()));
  std::vector<ReportRun> rr;
  for (const auto& d : data) rr.push_back({reportDetail(svc, ctx, d), &d.series(), d.rows()});
  return rr;
}

std::string idsText(const std::vector<RunData>& data) {
  std::string s;
  for (const auto& d : data) {
    if (!s.empty()) s += '-';
    s += std::to_string(d.record.id);
  }
  return s;
}

}  // namespace

Response getRunReport(ApiServices& svc, RouteContext& ctx) {
  const auto opt = reportOptions(ctx);
  auto d = runData(svc, ctx.idParam(), true);
  return withBody("text/html; charset=utf-8",
                  runReportHtml({reportDetail(svc, ctx, d), &d.series(), d.rows()}, svc.lib.find(d.record.scenario), opt));
}

Response getRunReportPdf(ApiServices& svc, RouteContext& ctx) {
  const auto opt = reportOptions(ctx);
  auto d = runData(svc, ctx.idParam(), true);
  const auto html = runReportHtml({reportDetail(svc, ctx, d), &d.series(), d.rows()}, svc.lib.find(d.record.scenario), opt);
  return pdfResponse(html, "run-" + std::to_string(d.record.id) + "-report.pdf");
}

Response getRunMat(ApiServices& svc, RouteContext& ctx) {
  auto d = runData(svc, ctx.idParam(), true);
  try {
    return attachment(withBody("application/x-matlab-data",
                               runMatBytes({reportDetail(svc, ctx, d), &d.series(), d.rows()}, svc.lib.find(d.record.scenario))),
                      "run-" + std::to_string(d.record.id) + ".mat");
  } catch (const std::runtime_error& e) {
    throw ApiError(500, "export_failed", e.what());
  }
}

Response getCompareReport(ApiServices& svc, RouteContext& ctx) {
  const auto opt = reportOptions(ctx);
  std::vector<RunData> data;
  const auto rr = compareInput(svc, ctx, data);
  return withBody("text/html; charset=utf-8", compareReportHtml(rr, [&](const std::string& id) { return svc.lib.find(id); }, opt));
}

Response getCompareReportPdf(ApiServices& svc, RouteContext& ctx) {
  const auto opt = reportOptions(ctx);
  std::vector<RunData> data;
  const auto rr = compareInput(svc, ctx, data);
  const auto html = compareReportHtml(rr, [&](const std::string& id) { return svc.lib.find(id); }, opt);
  return pdfResponse(html, "compare-" + idsText(data) + ".pdf");
}

}  // namespace rl::server
