// Studies over the API (docs/api.md "Studies"): POST /api/studies queues a
// study (the JSON of a study file, docs/studies.md) in labd's study pool
// (study_manager.hpp); its progress streams on /ws/studies/{id}; the list,
// one study with its tallies and best runs, its runs page by page, its
// exports, cancel and delete.
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/db/studies.hpp"
#include "robustlab/server/study_manager.hpp"
#include "robustlab/studies/design.hpp"
#include "robustlab/studies/export.hpp"

#include <charconv>
#include <sstream>

namespace rl::server {

using nlohmann::json;

namespace {

StudyManager& manager(ApiServices& svc) {
  if (!svc.studies) throw ApiError(503, "unavailable", "this labd runs no studies");
  return *svc.studies;
}

bool flagParam(const Query& q, const std::string& name) {
  auto it = q.find(name);
  if (it == q.end()) return false;
  if (it->second == "true" || it->second == "1" || it->second.empty()) return true;
  if (it->second == "false" || it->second == "0") return false;
  throw ApiError(400, "wrong_type", name + " '" + it->second + "' is not a flag; allowed: true, false", {"true", "false"});
}

db::StudyRecord studyOr404(ApiServices& svc, long long id) {
  auto rec = db::StudyStore(svc.db).get(id);
  if (!rec) throw ApiError(404, "not_found", "there is no study " + std::to_string(id));
  return *rec;
}

// The listing form: the row without its file, the live progress when it runs.
json summaryOf(ApiServices& svc, const db::StudyRecord& rec) {
  json j = studies::studyJson(rec);
  j.erase("spec");
  j["stream"] = "/ws/studies/" + std::to_string(rec.id);
  auto live = manager(svc).progress(rec.id);
  j["live"] = live ? *live : json();
  if (live) {
    j["status"] = (*live)["status"];
    j["done"] = std::max<long long>(rec.done, (*live)["done"].get<long long>());
  }
  return j;
}

// {index} of a study run: 0, 1, 2, …
long long parseIndex(RouteContext& ctx) {
  const std::string& t = ctx.params.at("index");
  long long v = -1;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || end != t.data() + t.size() || v < 0)
    throw ApiError(404, "not_found", "'" + t + "' is not a run index (0, 1, 2, …)");
  return v;
}

json tallyJson(const db::StudyTally& t) {
  return {{"runs", t.runs},
          {"feasible", t.feasible},
          {"infeasible", t.runs - t.feasible},
          {"diverged", t.diverged},
          {"not_completed", t.notCompleted},
          {"conditions_fail", t.conditionsFail}};
}

}  // namespace

Response postStudy(ApiServices& svc, RouteContext& ctx) {
  const json body = parseBody(ctx.req.body);
  const bool replace = flagParam(ctx.query, "replace");
  const int jobs = static_cast<int>(intParam(ctx.query, "jobs", 0, 0, 1024));
  const json state = manager(svc).start(body, replace, jobs);
  const long long id = state.at("study").get<long long>();
  json out = summaryOf(svc, studyOr404(svc, id));
  if (out["live"].is_null()) out["live"] = state;  // it may already have ended
  return jsonResponse(202, out);
}

Response listStudies(ApiServices& svc, RouteContext&) {
  json out = json::array();
  for (const auto& rec : db::StudyStore(svc.db).list()) out.push_back(summaryOf(svc, rec));
  return jsonResponse(200, out);
}

Response getStudy(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  const auto rec = studyOr404(svc, id);
  db::StudyStore store(svc.db);
  json j = summaryOf(svc, rec);
  j["spec"] = rec.spec;
  j["tally"] = tallyJson(store.tally(id));
  const int bestN = static_cast<int>(intParam(ctx.query, "best", 5, 0, 100));
  json best = json::array();
  for (long long idx : store.best(id, bestN))
    if (auto r = store.run(id, idx)) best.push_back(studies::runJson(*r));
  j["best"] = best;
  return jsonResponse(200, j);
}

Response getStudyRuns(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  const auto rec = studyOr404(svc, id);
  const long long offset = intParam(ctx.query, "offset", 0, 0, 1'000'000'000'000);
  const long long limit = intParam(ctx.query, "limit", 1000, 1, 20000);
  db::StudyStore store(svc.db);
  json runs = json::array();
  for (const auto& r : store.runs(id, offset, limit)) runs.push_back(studies::runJson(r));
  return jsonResponse(200, {{"study", id}, {"stored", store.count(id)}, {"total", rec.total}, {"offset", offset},
                            {"runs", std::move(runs)}});
}

Response getStudyRun(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  const auto rec = studyOr404(svc, id);
  const long long index = parseIndex(ctx);
  db::StudyStore store(svc.db);
  const auto row = store.run(id, index);
  if (!row)
    throw ApiError(404, "not_found", "study " + std::to_string(id) + " has no stored run " + std::to_string(index) +
                                         " (it has " + std::to_string(store.count(id)) + " of " + std::to_string(rec.total) + ")");
  json j = studies::runJson(*row);
  // What it takes to run it again from the run set-up: the whole gain set it ran
  // with (the preset's, the study's fixed gains and the point's), duration and seed.
  j["scenario"] = rec.scenario;
  j["controller"] = rec.controller;
  try {
    const auto study = studies::parseStudy(rec.spec, svc.lib);
    const studies::Design design(study, svc.lib.get(study.scenario));
    lab::RunOptions opt;
    opt.controller = study.controller;
    opt.params = design.gains(row->point);
    opt.duration = study.duration;
    opt.seed = row->seed;
    const auto exp = lab::buildExperiment(svc.lib.get(study.scenario), opt);
    j["gains"] = exp.controller->params();
    j["duration"] = exp.duration;
    j["seed"] = exp.seed;
  } catch (const lab::ScenarioError& e) {
    // The preset changed since (the study's hash no longer matches it): the stored row stands alone.
    j["gains"] = nullptr;
    j["gains_note"] = std::string("the gains cannot be rebuilt: ") + e.what();
  }
  return jsonResponse(200, j);
}

Response getStudyCsv(ApiServices& svc, RouteContext& ctx) {
  const auto rec = studyOr404(svc, ctx.idParam());
  db::StudyStore store(svc.db);
  std::ostringstream os;
  studies::writeStudyCsv(store, rec, svc.lib, os);
  Response r;
  r.contentType = "text/csv; charset=utf-8";
  r.body = os.str();
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"study-" + std::to_string(rec.id) + ".csv\"");
  return r;
}

Response getStudyJson(ApiServices& svc, RouteContext& ctx) {
  const auto rec = studyOr404(svc, ctx.idParam());
  db::StudyStore store(svc.db);
  std::ostringstream os;
  studies::writeStudyJson(store, rec, os);
  Response r;
  r.body = os.str();
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"study-" + std::to_string(rec.id) + ".json\"");
  return r;
}

Response postStudyCancel(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  const auto rec = studyOr404(svc, id);
  if (!manager(svc).cancel(id))
    throw ApiError(409, "not_running",
                   "study " + std::to_string(id) + " is not running here (it is " + rec.status +
                       "); send it again with POST /api/studies to resume it");
  return jsonResponse(202, summaryOf(svc, rec));
}

Response deleteStudy(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  studyOr404(svc, id);
  if (manager(svc).progress(id))
    throw ApiError(409, "running", "study " + std::to_string(id) + " is running; cancel it first (POST /api/studies/" +
                                       std::to_string(id) + "/cancel)");
  db::StudyStore(svc.db).remove(id);
  Response r;
  r.status = 204;
  r.contentType.clear();
  return r;
}

Response getStudyStream(ApiServices&, RouteContext& ctx) {
  throw ApiError(426, "upgrade_required",
                 ctx.path + " is a WebSocket: open it with an Upgrade: websocket request (see docs/api.md, Studies)");
}

}  // namespace rl::server
