#include "robustlab/server/api.hpp"
#include "robustlab/server/study_manager.hpp"

#include "handler_util.hpp"

#include "robustlab/server/access.hpp"

#include "robustlab/lab/scenario.hpp"

#include <algorithm>
#include <charconv>
#include <iostream>

namespace rl::server {

using nlohmann::json;

Response errorResponse(int status, const std::string& code, const std::string& detail,
                       const std::vector<std::string>& allowed) {
  json j = {{"error", code}, {"detail", detail}};
  if (!allowed.empty()) j["allowed"] = allowed;
  return jsonResponse(status, j);
}

std::vector<std::string> splitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : path) {
    if (c == '/') {
      if (!cur.empty()) parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) parts.push_back(cur);
  return parts;
}

std::optional<std::pair<std::string, Query>> splitTarget(const std::string& target) {
  auto decode = [](const std::string& s, bool plusIsSpace) -> std::optional<std::string> {
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s[i] == '%') {
        if (i + 2 >= s.size()) return std::nullopt;
        int v = 0;
        const auto res = std::from_chars(s.data() + i + 1, s.data() + i + 3, v, 16);
        if (res.ec != std::errc() || res.ptr != s.data() + i + 3) return std::nullopt;
        if (v == 0) return std::nullopt;
        out += static_cast<char>(v);
        i += 2;
      } else if (plusIsSpace && s[i] == '+') {
        out += ' ';
      } else {
        out += s[i];
      }
    }
    return out;
  };
  const auto q = target.find('?');
  auto path = decode(target.substr(0, q), false);
  if (!path) return std::nullopt;
  Query query;
  if (q != std::string::npos) {
    std::string rest = target.substr(q + 1);
    std::size_t pos = 0;
    while (pos <= rest.size()) {
      auto amp = rest.find('&', pos);
      if (amp == std::string::npos) amp = rest.size();
      const std::string item = rest.substr(pos, amp - pos);
      if (!item.empty()) {
        const auto eq = item.find('=');
        auto k = decode(item.substr(0, eq), true);
        auto v = decode(eq == std::string::npos ? "" : item.substr(eq + 1), true);
        if (!k || !v) return std::nullopt;
        query[*k] = *v;
      }
      pos = amp + 1;
    }
  }
  return std::make_pair(*path, query);
}

long long RouteContext::idParam(const std::string& name) const {
  auto it = params.find(name);
  if (it == params.end()) throw ApiError(500, "internal", "route " + std::string(route ? route->pattern : "?") + " has no {" + name + "}");
  return parseId(it->second);
}

void RouteContext::require(Action action) const {
  if (authz) {
    const Decision d = authz->decide(principal, action, nullptr);
    if (!d.allowed) throw ApiError(d.status, d.status == 401 ? "unauthorized" : "forbidden", d.reason);
    return;
  }
  if (may && !may(action))
    throw ApiError(403, "forbidden", "you may not " + std::string(actionVerb(action)));
}

Decision RouteContext::decide(Action action, const ResourceOwner* owner) const {
  if (!authz) return {};
  return authz->decide(principal, action, owner);
}

void RouteContext::requireOn(Action action, const ResourceOwner& owner) const {
  const Decision d = decide(action, &owner);
  if (!d.allowed) throw ApiError(d.status, d.status == 401 ? "unauthorized" : "forbidden", d.reason);
}

Api::Api(const lab::ScenarioLibrary& library, RunManager& runs, db::Database& db, std::filesystem::path webDir,
         hw::HardwareBackend* hardware)
    : studies_(std::make_unique<StudyManager>(library, db)),
      s_{library, runs, db, std::move(webDir), hardware} {
  s_.studies = studies_.get();
}

Api::~Api() = default;

Response Api::handle(const Request& req) noexcept {
  try {
    // Cross-site protection first, whatever the route (Host, Origin, content type).
    if (auto refused = checkRequest(req, policy_)) return std::move(*refused);
    auto split = splitTarget(req.target);
    if (!split) return errorResponse(400, "bad_request", "the request target has a malformed %-escape");
    return route(req, split->first, split->second);
  } catch (const ApiError& e) {
    return errorResponse(e.status(), e.code(), e.what(), e.allowed());
  } catch (const lab::ScenarioError& e) {
    return errorResponse(400, "bad_request", e.what(), e.allowed());
  } catch (const std::exception& e) {
    std::cerr << "labd: internal error on " << req.method << " " << req.target << ": " << e.what() << "\n";
    return errorResponse(500, "internal", std::string("internal error: ") + e.what());
  } catch (...) {
    return errorResponse(500, "internal", "internal error");
  }
}

bool Api::answersInline(const Request& req) const {
  auto split = splitTarget(req.target);
  if (!split) return true;  // answered at once with 400
  for (const auto& m : matchRoutes(split->first))
    if (m.route->method == req.method) return m.route->exec == Exec::io;
  return false;
}

std::optional<StreamTarget> Api::streamTarget(const std::string& target) {
  auto split = splitTarget(target);
  if (!split) return std::nullopt;
  const auto parts = splitPath(split->first);
  if (parts.size() != 3 || parts[0] != "ws" || (parts[1] != "runs" && parts[1] != "studies")) return std::nullopt;
  long long id = 0;
  try {
    id = parseId(parts[2]);
  } catch (const ApiError&) {
    return std::nullopt;
  }
  if (parts[1] == "studies") {
    if (s_.studies && s_.studies->exists(id)) return StreamTarget{StreamTarget::Kind::study, id};
    return std::nullopt;
  }
  if (auto live = s_.runs.find(id); live && !live->deleteRequested()) return StreamTarget{StreamTarget::Kind::run, id};
  if (s_.db.getRun(id, false)) return StreamTarget{StreamTarget::Kind::run, id};
  return std::nullopt;
}

Api::StreamGrant Api::authorizeStream(const Request& req) noexcept {
  StreamGrant g;
  try {
    auto split = splitTarget(req.target);
    std::optional<StreamTarget> id = split ? streamTarget(req.target) : std::nullopt;
    if (!id) {
      g.refused = errorResponse(404, "not_found",
                                "no such stream " + req.target + "; use /ws/runs/{id} of an existing run or /ws/studies/{id} of an existing study");
      return g;
    }
    const Route* row = nullptr;
    std::map<std::string, std::string> params;
    for (auto& m : matchRoutes(split->first))
      if (m.route->method == "GET") {
        row = m.route;
        params = m.params;
      }
    if (!row) {
      g.refused = errorResponse(404, "not_found", "no such stream " + req.target);
      return g;
    }
    RouteContext ctx{req, split->first, split->second, params, row, {}, {}, nullptr};
    if (guard_)
      if (auto refused = guard_(s_, ctx)) {
        g.refused = std::move(*refused);
        return g;
      }
    g.target = *id;
    if (s_.access && id->kind == StreamTarget::Kind::run) {
      Presence::Watcher w;
      w.userId = ctx.principal.id;
      w.name = ctx.principal.signedIn() ? ctx.principal.name : "";
      w.displayName = ctx.principal.signedIn() ? ctx.principal.displayName : ctx.principal.label();
      w.role = ctx.principal.signedIn() ? std::string(db::roleName(ctx.principal.role)) : ctx.principal.label();
      g.ticket = s_.access->presence.enter(id->id, std::move(w));
    }
  } catch (const ApiError& e) {
    g.refused = errorResponse(e.status(), e.code(), e.what(), e.allowed());
  } catch (const std::exception& e) {
    g.refused = errorResponse(500, "internal", std::string("internal error: ") + e.what());
  } catch (...) {
    g.refused = errorResponse(500, "internal", "internal error");
  }
  return g;
}

bool Api::subscribe(const StreamTarget& target, std::shared_ptr<Subscriber> sub) {
  if (target.kind == StreamTarget::Kind::study) return s_.studies && s_.studies->subscribe(target.id, std::move(sub));
  return s_.runs.subscribe(target.id, std::move(sub));
}

Response Api::route(const Request& req, const std::string& path, const Query& query) {
  auto found = matchRoutes(path);
  if (found.empty()) throw ApiError(404, "not_found", "no such endpoint " + path + "; see docs/api.md");
  const RouteMatch* match = nullptr;
  std::vector<std::string> methods;
  for (const auto& m : found) {
    if (m.route->method == req.method) match = &m;
    if (std::find(methods.begin(), methods.end(), m.route->method) == methods.end()) methods.emplace_back(m.route->method);
  }
  if (!match) {
    // The dashboard's files also answer HEAD (the transport sends HEAD as GET).
    throw ApiError(405, "method_not_allowed", "method " + req.method + " is not allowed here; allowed: " + join(methods),
                   methods);
  }
  RouteContext ctx{req, path, query, match->params, match->route, {}, {}, nullptr};
  if (guard_)
    if (auto refused = guard_(s_, ctx)) return std::move(*refused);
  return match->route->handler(s_, ctx);
}

}  // namespace rl::server
