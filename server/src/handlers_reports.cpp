// Reports of a run and of several runs (server/src/report/): HTML, PDF and
// MATLAB, and the author's notes the report prints.
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/db/run_notes.hpp"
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

// The run's detail for a report: the record plus its notes.
json reportDetail(ApiServices& svc, const RunData& d) {
  json j = detailJson(d.record);
  if (auto n = db::getRunNotes(svc.db, d.record.id)) j["report_notes"] = n->text;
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
    return attachment(withBody("application/pdf", htmlToPdf(html)), filename);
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
  for (const auto& d : data) rr.push_back({reportDetail(svc, d), &d.series(), d.rows()});
  return rr;
}

std::string idsText(const std::vector<RunData>& data) {
  std::string s;
  for (const auto& d : data) s += (s.empty() ? "" : "-") + std::to_string(d.record.id);
  return s;
}

json notesJson(long long id, const std::optional<db::RunNotes>& n) {
  return {{"run", id},
          {"notes", n ? n->text : std::string()},
          {"updated_at", n ? json(n->updatedAt) : json()},
          {"updated_by", n && !n->updatedBy.empty() ? json(n->updatedBy) : json()}};
}

}  // namespace

Response getRunReport(ApiServices& svc, RouteContext& ctx) {
  const auto opt = reportOptions(ctx);
  auto d = runData(svc, ctx.idParam(), true);
  return withBody("text/html; charset=utf-8",
                  runReportHtml({reportDetail(svc, d), &d.series(), d.rows()}, svc.lib.find(d.record.scenario), opt));
}

Response getRunReportPdf(ApiServices& svc, RouteContext& ctx) {
  const auto opt = reportOptions(ctx);
  auto d = runData(svc, ctx.idParam(), true);
  const auto html = runReportHtml({reportDetail(svc, d), &d.series(), d.rows()}, svc.lib.find(d.record.scenario), opt);
  return pdfResponse(html, "run-" + std::to_string(d.record.id) + "-report.pdf");
}

Response getRunMat(ApiServices& svc, RouteContext& ctx) {
  auto d = runData(svc, ctx.idParam(), true);
  try {
    return attachment(withBody("application/x-matlab-data",
                               runMatBytes({reportDetail(svc, d), &d.series(), d.rows()}, svc.lib.find(d.record.scenario))),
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

Response getRunNotes(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  runData(svc, id, false);  // 404 when there is no such run
  return jsonResponse(200, notesJson(id, db::getRunNotes(svc.db, id)));
}

Response patchRunNotes(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  runData(svc, id, false);
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"notes"});
  if (!body.contains("notes") || !body["notes"].is_string())
    throw ApiError(400, "wrong_type", "send {\"notes\": \"text\"}; 'notes' must be a string (empty removes them)");
  const std::string text = body["notes"].get<std::string>();
  if (text.size() > db::kMaxRunNotesBytes)
    throw ApiError(400, "out_of_range", "notes of " + std::to_string(text.size()) + " bytes; allowed: at most " +
                                            std::to_string(db::kMaxRunNotesBytes));
  try {
    const auto n = db::setRunNotes(svc.db, id, text, "");
    return jsonResponse(200, notesJson(id, text.empty() ? std::nullopt : std::optional<db::RunNotes>(n)));
  } catch (const db::DbError&) {
    // A live run is in the database from its start; a run deleted meanwhile is not.
    throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
  }
}

}  // namespace rl::server
