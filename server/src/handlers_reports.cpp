// Self-contained HTML reports of a run and of several runs (server/src/report.cpp).
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/server/report.hpp"

namespace rl::server {

Response getRunReport(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  auto d = runData(svc, id, true);
  Response r;
  r.contentType = "text/html; charset=utf-8";
  r.body = runReportHtml({detailJson(d.record), &d.series()}, svc.lib.find(d.record.scenario));
  return r;
}

Response getCompareReport(ApiServices& svc, RouteContext& ctx) {
  const auto data = compareRuns(svc, ctx);
  std::vector<ReportRun> rr;
  for (const auto& d : data) rr.push_back({detailJson(d.record), &d.series()});
  Response r;
  r.contentType = "text/html; charset=utf-8";
  r.body = compareReportHtml(rr, svc.lib.find(data.front().record.scenario));
  return r;
}

}  // namespace rl::server
