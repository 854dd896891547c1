// The history as a dashboard: GET /api/history (metric columns, sort by any metric,
// tags, search by controller and gain), GET/PUT /api/runs/{id}/annotations (tags and
// notes), and GET /api/robots/{name} (the robot descriptions for the dashboard's 3D view).
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/db/history.hpp"
#include "robustlab/sim/urdf_chain.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

namespace rl::server {

using nlohmann::json;

namespace {

json annotationsJson(const db::Annotations& a) {
  return {{"tags", a.tags}, {"notes", a.notes}, {"updated_at", a.updatedAt.empty() ? json() : json(a.updatedAt)}};
}

// {metric: [value per joint]} (null where undefined) from [{name, metrics}]
json metricColumns(const json& metrics) {
  json out = json::object();
  if (!metrics.is_array()) return out;
  for (std::size_t j = 0; j < metrics.size(); ++j) {
    const json values = metrics[j].value("metrics", json::object());
    for (const auto& [k, v] : values.items()) {
      if (!out.contains(k)) out[k] = json::array();
      while (out[k].size() < j) out[k].push_back(nullptr);
      out[k].push_back(v);
    }
  }
  return out;
}

}  // namespace

Response getHistory(ApiServices& svc, RouteContext& ctx) {
  db::HistoryQuery q;
  auto get = [&](const char* k) { auto it = ctx.query.find(k); return it == ctx.query.end() ? std::string() : it->second; };
  q.scenario = get("scenario");
  q.controller = get("controller");
  q.status = get("status");
  q.tag = get("tag");
  try {
    db::parseSearch(get("q"), q);
  } catch (const std::invalid_argument& e) {
    throw ApiError(400, "bad_request", e.what());
  }
  for (const auto& g : q.gains)
    if (!std::regex_match(g.name, std::regex("[A-Za-z_][A-Za-z0-9_]*")))
      throw ApiError(400, "bad_request", "'" + g.name + "' is not a parameter name");
  if (const std::string s = get("sort"); !s.empty()) {
    if (!std::regex_match(s, std::regex("[a-z][a-z0-9_]*")))
      throw ApiError(400, "bad_request", "sort '" + s + "' is not allowed; allowed: id, duration or a metric name (rmse, tv, ...)");
    q.sort = s;
  }
  if (const std::string o = get("order"); !o.empty()) {
    if (o != "asc" && o != "desc") throw ApiError(400, "bad_request", "order must be asc or desc, got '" + o + "'", {"asc", "desc"});
    q.ascending = o == "asc";
  } else {
    q.ascending = q.sort != "id" && q.sort != "duration";  // metrics: best (smallest) first
  }
  if (const std::string j = get("joint"); !j.empty() && j != "all") q.joint = static_cast<int>(intParam(ctx.query, "joint", 1, 1, 64)) - 1;
  q.limit = static_cast<int>(intParam(ctx.query, "limit", 50, 1, 500));
  q.offset = static_cast<int>(intParam(ctx.query, "offset", 0, 0, 1'000'000'000));
  long long total = 0;
  const auto ids = db::historyIds(svc.db, q, &total);
  const auto notes = db::annotationsOf(svc.db, ids);
  json out = json::array();
  for (long long id : ids) {
    auto rec = svc.db.getRun(id, true);
    if (!rec) continue;
    if (auto live = svc.runs.find(id)) {
      if (live->deleteRequested()) continue;
      const auto snap = live->snapshot(false);
      if (snap.status == "running" || rec->status == "running") {
        auto params = rec->params;
        rec = snap;
        rec->params = params;
      }
    }
    json row = summaryJson(*rec);
    row["params"] = rec->params;
    row["metrics"] = metricColumns(rec->metrics);
    row["joints"] = rec->joints;
    const auto& a = notes.at(id);
    row["tags"] = a.tags;
    row["notes"] = a.notes;
    out.push_back(std::move(row));
  }
  return jsonResponse(200, {{"total", total}, {"runs", out}});
}

Response getRunAnnotations(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  if (!svc.db.getRun(id, false)) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
  return jsonResponse(200, annotationsJson(db::getAnnotations(svc.db, id)));
}

Response putRunAnnotations(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  if (!svc.db.getRun(id, false)) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"tags", "notes"});
  const auto old = db::getAnnotations(svc.db, id);
  std::vector<std::string> tags = old.tags;
  std::string notes = old.notes;
  if (body.contains("tags")) {
    if (!body["tags"].is_array()) throw ApiError(400, "wrong_type", "'tags' must be a list of strings");
    if (body["tags"].size() > db::kMaxTags)
      throw ApiError(400, "out_of_range", "at most " + std::to_string(db::kMaxTags) + " tags per run, got " + std::to_string(body["tags"].size()));
    static const std::regex ok("[A-Za-z0-9 _.:+-]+");
    tags.clear();
    for (const auto& t : body["tags"]) {
      if (!t.is_string()) throw ApiError(400, "wrong_type", "a tag must be a string, got " + t.dump());
      std::string s = t.get<std::string>();
      s.erase(0, s.find_first_not_of(' '));
      s.erase(s.find_last_not_of(' ') + 1);
      if (s.empty() || s.size() > db::kMaxTagLength || !std::regex_match(s, ok))
        throw ApiError(400, "bad_request", "tag '" + t.get<std::string>() + "' is not allowed; allowed: 1 to " + std::to_string(db::kMaxTagLength) +
                                               " letters, digits, spaces and _ . : + -");
      tags.push_back(s);
    }
  }
  if (body.contains("notes")) {
    if (!body["notes"].is_string()) throw ApiError(400, "wrong_type", "'notes' must be a string");
    notes = body["notes"].get<std::string>();
    if (notes.size() > db::kMaxNotes)
      throw ApiError(400, "too_large", "notes of " + std::to_string(notes.size()) + " bytes; allowed: at most " + std::to_string(db::kMaxNotes));
  }
  return jsonResponse(200, annotationsJson(db::setAnnotations(svc.db, id, tags, notes)));
}

Response getRobot(ApiServices&, RouteContext& ctx) {
  const std::string name = ctx.params.at("name");
  const std::filesystem::path dir = sim::robotsDirectory();
  std::vector<std::string> available;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".urdf") available.push_back(e.path().stem().string());
  std::sort(available.begin(), available.end());
  const std::string stem = name.size() > 5 && name.ends_with(".urdf") ? name.substr(0, name.size() - 5) : name;
  if (std::find(available.begin(), available.end(), stem) == available.end())
    throw ApiError(404, "not_found", "there is no robot '" + name + "'; allowed: " + join(available), available);
  std::ifstream in(dir / (stem + ".urdf"), std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  Response r;
  r.contentType = "application/xml; charset=utf-8";
  r.body = os.str();
  return r;
}

}  // namespace rl::server
