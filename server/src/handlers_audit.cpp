// GET /api/audit (JSON, newest first) and /api/audit.csv (every matching row,
// oldest first): admins see every row, instructors their class's.
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/server/access.hpp"

#include <strings.h>

namespace rl::server {

using nlohmann::json;

namespace {

db::AuditFilter filterOf(const RouteContext& ctx) {
  db::AuditFilter f;
  auto q = [&](const char* k) {
    auto it = ctx.query.find(k);
    return it == ctx.query.end() ? std::string() : it->second;
  };
  f.user = q("user");
  f.action = q("action");
  f.className = q("class");
  for (const char* k : {"from", "to"}) {
    const std::string v = q(k);
    if (!v.empty() && !db::unixFromIso(v))
      throw ApiError(400, "bad_request", std::string("'") + k + "'='" + v +
                                             "' is not a time; use ISO 8601 UTC like 2026-12-14T18:00:00Z");
  }
  f.from = q("from");
  f.to = q("to");
  if (ctx.principal.signedIn() && ctx.principal.role == db::Role::instructor) {
    if (!f.className.empty() && strcasecmp(f.className.c_str(), ctx.principal.className.c_str()) != 0)
      throw ApiError(403, "forbidden", "an instructor reads only their class's rows ('" + ctx.principal.className + "')");
    // An instructor without a class sees their own rows only.
    f.className = ctx.principal.className.empty() ? std::string("\x01none") : ctx.principal.className;
  }
  return f;
}

json entryJson(const db::AuditEntry& e) {
  return {{"id", e.id},
          {"at", e.at},
          {"user", e.user.empty() ? json() : json(e.user)},
          {"class", e.className.empty() ? json() : json(e.className)},
          {"remote", e.remote},
          {"action", e.action},
          {"target", e.target},
          {"ok", e.ok},
          {"detail", e.detail}};
}

}  // namespace

Response getAudit(ApiServices& svc, RouteContext& ctx) {
  db::AuditFilter f = filterOf(ctx);
  f.limit = static_cast<int>(intParam(ctx.query, "limit", 100, 1, 1000));
  f.offset = static_cast<int>(intParam(ctx.query, "offset", 0, 0, 1'000'000'000));
  long long total = 0;
  json rows = json::array();
  for (const auto& e : db::AuditLog(svc.db).list(f, &total)) rows.push_back(entryJson(e));
  return jsonResponse(200, {{"total", total}, {"rows", rows}});
}

Response getAuditCsv(ApiServices& svc, RouteContext& ctx) {
  db::AuditFilter f = filterOf(ctx);
  db::AuditLog log(svc.db);
  // Pages of 1000 rows, newest first, then written oldest first.
  std::vector<db::AuditEntry> all;
  for (f.offset = 0, f.limit = 1000;; f.offset += f.limit) {
    auto page = log.list(f);
    for (auto& e : page) all.push_back(std::move(e));
    if (static_cast<int>(page.size()) < f.limit || all.size() >= 1'000'000) break;
  }
  std::string out = db::AuditLog::csvHeader();
  for (auto it = all.rbegin(); it != all.rend(); ++it) out += db::AuditLog::csvRow(*it);
  auditEvent(svc, ctx, "audit_export", "audit", {{"rows", all.size()}});
  Response r;
  r.contentType = "text/csv; charset=utf-8";
  r.body = std::move(out);
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"robustlab-audit.csv\"");
  return r;
}

}  // namespace rl::server
