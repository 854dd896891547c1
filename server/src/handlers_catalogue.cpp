// GET /api/health, /api/scenarios, /api/controllers; POST /api/conditions.
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/output.hpp"

namespace rl::server {

using nlohmann::json;

// Cheap (a stat and a statvfs): answered on the I/O thread, so it stays fast
// while the workers are busy.
Response getHealth(ApiServices& svc, RouteContext&) {
  const auto fileProblem = svc.db.fileProblem();
  const auto free = svc.db.freeBytes();
  const auto minFree = svc.runs.limits().minFreeDisk;
  const bool diskOk = !free || *free >= minFree;
  json problems = json::array();
  if (fileProblem) problems.push_back(*fileProblem);
  if (!diskOk)
    problems.push_back("the disk of the database has " + std::to_string(*free >> 20) + " MiB free, below " +
                       std::to_string(minFree >> 20) + " MiB: new runs are refused");
  json disk = {{"path", svc.db.path().string()}, {"min_free_bytes", minFree}, {"ok", diskOk}};
  disk["free_bytes"] = free ? json(*free) : json();
  const auto& mem = svc.runs.memory();
  return jsonResponse(200, {{"status", problems.empty() ? "ok" : "degraded"},
                            {"version", "0.1.0"},
                            {"runs_active", svc.runs.activeCount()},
                            {"database", {{"path", svc.db.path().string()}, {"ok", !fileProblem}}},
                            {"disk", disk},
                            {"memory", {{"used_bytes", mem.used()}, {"budget_bytes", mem.limit()}}},
                            {"problems", problems}});
}

Response getScenarios(ApiServices& svc, RouteContext&) {
  json out = json::array();
  for (const auto& sc : svc.lib.all()) out.push_back(lab::scenarioSummary(sc));
  return jsonResponse(200, out);
}

Response getControllers(ApiServices& svc, RouteContext&) {
  json out = json::array();
  for (const auto& e : ctrl::registry()) {
    json c = lab::controllerJson(e.info);
    // Signals need a built controller; use the first scenario that lists it.
    c["signals"] = json::array();
    for (const auto& sc : svc.lib.all())
      if (sc.findController(e.info.id)) {
        try {
          lab::RunOptions opt;
          opt.controller = e.info.id;
          auto ex = lab::buildExperiment(sc, opt);
          for (const auto& sig : ex.controller->signals())
            c["signals"].push_back({{"name", sig.name}, {"unit", sig.unit}, {"description", sig.description}});
        } catch (const std::exception&) {
        }
        break;
      }
    out.push_back(c);
  }
  return jsonResponse(200, out);
}

Response postConditions(ApiServices& svc, RouteContext& ctx) {
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"scenario", "controller", "params"});
  return jsonResponse(200, conditionsAnswer(experimentOf(svc.lib, body, {})));
}

}  // namespace rl::server
