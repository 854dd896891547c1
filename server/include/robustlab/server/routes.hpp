// The route table of labd: every endpoint declared once — method, path pattern,
// the permission it needs, its handler and its one-line doc. The router, the
// permission guard, the tests and docs/api.md all read this table.
#pragma once

#include "robustlab/server/http_types.hpp"
#include "robustlab/server/permissions.hpp"

#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace rl::server {

struct ApiServices;
struct Route;

// What a handler gets: the request, its decoded path and query, the path's
// {parameters} and the matched route.
struct RouteContext {
  const Request& req;
  std::string path;
  Query query;
  std::map<std::string, std::string> params;  // {id} → "17"
  const Route* route = nullptr;
  // Whether this request may also do `action` (a handler asks, e.g. a run on
  // the arm needs start_hardware besides start_run). Set by the guard; unset
  // means everything is allowed (single-user mode).
  std::function<bool(Action)> may;

  // The path parameter `name` as a positive integer; ApiError 404 otherwise.
  long long idParam(const std::string& name = "id") const;
  // ApiError 403 "forbidden" unless may(action).
  void require(Action action) const;
};

using Handler = Response (*)(ApiServices&, RouteContext&);

// What a route's {id} names, so that the guard can check ownership.
enum class Resource { none, run };

// Where the handler runs: on a worker (the default: anything that may read the
// database or files, or take long) or on the I/O thread itself (cheap answers
// that never block, such as the health check, which must answer while the
// workers are busy).
enum class Exec { worker, io };

struct Route {
  std::string_view method;   // "GET", "POST", "PATCH", "DELETE"
  std::string_view pattern;  // "/api/runs/{id}/params"; a last segment "{*path}" takes the rest
  Action action;
  Resource resource;
  Handler handler;
  std::string_view doc;      // one line for docs/api.md
  Exec exec = Exec::worker;
};

std::span<const Route> routes();

// The routes whose pattern matches `path` (any method), with their parameters.
struct RouteMatch {
  const Route* route;
  std::map<std::string, std::string> params;
};
std::vector<RouteMatch> matchRoutes(const std::string& path);

// The table as Markdown (the block between the route markers of docs/api.md).
std::string routesMarkdown();

}  // namespace rl::server
