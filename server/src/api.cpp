#include "robustlab/server/api.hpp"

#include "handler_util.hpp"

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
  if (may && !may(action))
    throw ApiError(403, "forbidden", "you may not " + std::string(actionName(action)) + " here");
}

Api::Api(const lab::ScenarioLibrary& library, RunManager& runs, db::Database& db, std::filesystem::path webDir,
         hw::HardwareBackend* hardware)
    : s_{library, runs, db, std::move(webDir), hardware} {}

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

std::optional<long long> Api::streamTarget(const std::string& target) {
  auto split = splitTarget(target);
  if (!split) return std::nullopt;
  const auto parts = splitPath(split->first);
  if (parts.size() != 3 || parts[0] != "ws" || parts[1] != "runs") return std::nullopt;
  long long id = 0;
  try {
    id = parseId(parts[2]);
  } catch (const ApiError&) {
    return std::nullopt;
  }
  if (auto live = s_.runs.find(id); live && !live->deleteRequested()) return id;
  if (s_.db.getRun(id, false)) return id;
  return std::nullopt;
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
  RouteContext ctx{req, path, query, match->params, match->route, {}};
  if (guard_)
    if (auto refused = guard_(s_, ctx)) return std::move(*refused);
  return match->route->handler(s_, ctx);
}

}  // namespace rl::server
