#include "robustlab/server/api.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/hardware/backend.hpp"
#include "robustlab/lab/numbers.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/server/api_error.hpp"
#include "robustlab/server/frames.hpp"
#include "robustlab/server/report.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

namespace rl::server {

using nlohmann::json;

namespace {

constexpr int kMaxCompare = 8;

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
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

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

Response jsonResponse(int status, const json& body) {
  Response r;
  r.status = status;
  r.body = body.dump(-1, ' ', false, json::error_handler_t::replace);
  return r;
}

[[noreturn]] void methodNotAllowed(const std::string& method, const std::vector<std::string>& allowed) {
  throw ApiError(405, "method_not_allowed", "method " + method + " is not allowed here; allowed: " + join(allowed),
                 allowed);
}

long long parseId(const std::string& s) {
  long long v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (res.ec != std::errc() || res.ptr != s.data() + s.size() || v <= 0)
    throw ApiError(404, "not_found", "'" + s + "' is not a run id (a positive integer)");
  return v;
}

// Query numbers through the shared parser (lab/numbers.hpp, as labctl): decimal
// only, the value echoed as sent; out_of_range and wrong_type told apart.
long long intParam(const Query& q, const std::string& name, long long fallback, long long lo, long long hi) {
  auto it = q.find(name);
  if (it == q.end() || it->second.empty()) return fallback;
  try {
    return lab::numparse::toInt(it->second, "query parameter '" + name + "' =", lo, hi);
  } catch (const lab::numparse::NumberError& e) {
    throw ApiError(400, e.kind() == lab::numparse::Error::out_of_range ? "out_of_range" : "wrong_type", e.what());
  }
}

std::optional<double> numberParam(const Query& q, const std::string& name) {
  auto it = q.find(name);
  if (it == q.end() || it->second.empty()) return std::nullopt;
  try {
    return lab::numparse::toDouble(it->second, "query parameter '" + name + "' =");
  } catch (const lab::numparse::NumberError& e) {
    throw ApiError(400, e.kind() == lab::numparse::Error::out_of_range ? "out_of_range" : "wrong_type", e.what());
  }
}

json parseBody(const std::string& body) {
  json j;
  try {
    j = json::parse(body);
  } catch (const json::out_of_range& e) {
    // A number beyond the double range (1e400): out of range, not "not JSON".
    throw ApiError(400, "out_of_range", std::string("the request body holds a number beyond the double range (") +
                                            e.what() + "); allowed: magnitudes up to 1.8e308");
  } catch (const json::exception&) {
    throw ApiError(400, "bad_json", "the request body is not valid JSON; send an object like {\"scenario\": \"ch2-regulation\"}");
  }
  if (!j.is_object())
    throw ApiError(400, "bad_request", std::string("the request body must be a JSON object, got ") + j.type_name());
  return j;
}

void checkKeys(const json& body, const std::vector<std::string>& allowed) {
  for (const auto& [k, v] : body.items())
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
      throw ApiError(400, "bad_request", "unknown field '" + k + "'; allowed: " + join(allowed), allowed);
}

// {name: number | [numbers]} → ParamValues, with types and sizes checked.
ctrl::ParamValues parseParams(const json& j, const std::string& where) {
  if (!j.is_object())
    throw ApiError(400, "wrong_type", where + " must be an object {name: number | [numbers]}, got " + j.type_name());
  ctrl::ParamValues out;
  for (const auto& [name, v] : j.items()) {
    std::vector<double> values;
    if (v.is_number()) {
      values.push_back(v.get<double>());
    } else if (v.is_array()) {
      if (v.empty() || v.size() > static_cast<std::size_t>(lab::kMaxDof))
        throw ApiError(400, "wrong_size",
                       where + "." + name + " has " + std::to_string(v.size()) + " values; allowed: 1 or one per joint");
      for (const auto& x : v) {
        if (!x.is_number())
          throw ApiError(400, "wrong_type", where + "." + name + " must hold numbers, got " + x.type_name());
        values.push_back(x.get<double>());
      }
    } else {
      throw ApiError(400, "wrong_type", where + "." + name + " must be a number or an array of numbers, got " +
                                            std::string(v.type_name()));
    }
    out[name] = std::move(values);
  }
  return out;
}

// Maps a ParamError to the API's error codes.
[[noreturn]] void paramError(const ctrl::ParamError& err, const std::vector<ctrl::ParamSpec>& specs, int dof,
                             const ctrl::ParamValues& values) {
  if (err.name.empty()) throw ApiError(400, "unknown_parameter", err.message, err.allowed);
  const auto* spec = ctrl::findSpec(specs, err.name);
  const auto n = values.at(err.name).size();
  const bool sizeOk = n == 1 || (spec && spec->shape == ctrl::Shape::per_joint && n == static_cast<std::size_t>(dof));
  throw ApiError(400, sizeOk ? "out_of_range" : "wrong_size", err.message);
}

const ctrl::ControllerEntry& controllerOf(const lab::Scenario& s, const json& body) {
  std::string id = s.controllers.empty() ? std::string() : s.controllers.front().id;
  // A preset entry named by its variant key runs that entry's controller.
  if (body.contains("variant") && body["variant"].is_string())
    if (const auto* v = s.findVariant(body["variant"].get<std::string>())) id = v->id;
  if (body.contains("controller")) {
    if (!body["controller"].is_string())
      throw ApiError(400, "wrong_type", std::string("'controller' must be a string, got ") + body["controller"].type_name());
    id = body["controller"].get<std::string>();
  }
  const auto* entry = ctrl::findController(id);
  if (!entry)
    throw ApiError(400, "unknown_controller", "unknown controller '" + id + "'; allowed: " + join(ctrl::controllerIds()),
                   ctrl::controllerIds());
  return *entry;
}

const lab::Scenario& scenarioOf(const lab::ScenarioLibrary& lib, const json& body) {
  if (!body.contains("scenario")) throw ApiError(400, "bad_request", "missing field 'scenario'; allowed: " + join(lib.ids()), lib.ids());
  if (!body["scenario"].is_string())
    throw ApiError(400, "wrong_type", std::string("'scenario' must be a string, got ") + body["scenario"].type_name());
  const auto id = body["scenario"].get<std::string>();
  const auto* s = lib.find(id);
  if (!s) throw ApiError(400, "unknown_scenario", "unknown scenario '" + id + "'; allowed: " + join(lib.ids()), lib.ids());
  return *s;
}

// Scenario, controller and params of a request, validated; then the experiment.
lab::Experiment experimentOf(const lab::ScenarioLibrary& lib, const json& body, lab::RunOptions opt) {
  const auto& s = scenarioOf(lib, body);
  const auto& entry = controllerOf(s, body);
  opt.controller = entry.info.id;
  if (body.contains("params")) opt.params = parseParams(body["params"], "params");
  if (auto err = ctrl::validate(entry.info.params, s.dof, opt.params)) paramError(*err, entry.info.params, s.dof, opt.params);
  try {
    return lab::buildExperiment(s, opt);
  } catch (const lab::ScenarioError& e) {
    throw ApiError(400, "bad_request", e.what(), e.allowed());
  } catch (const std::invalid_argument& e) {
    throw ApiError(400, "bad_request", e.what());
  }
}

// A run's record and samples, live or stored.
struct RunData {
  db::RunRecord record;
  std::shared_ptr<LiveRun> live;                 // keeps a live run's recorder alive
  std::shared_ptr<const lab::Recorder> stored;
  const lab::Recorder& series() const { return live ? live->recorder() : *stored; }
  std::size_t rows() const { return live ? std::min<std::size_t>(series().published(), static_cast<std::size_t>(record.rows)) : series().published(); }
};

// The rows of [from, to] seconds (t is increasing).
std::pair<std::size_t, std::size_t> rowRange(const lab::Recorder& rec, std::size_t rows, std::optional<double> from,
                                             std::optional<double> to) {
  std::size_t a = 0, b = rows;
  auto tAt = [&](std::size_t i) { return rec.at(i, 0); };
  if (from) {
    std::size_t lo = 0, hi = rows;
    while (lo < hi) {
      const std::size_t mid = (lo + hi) / 2;
      if (tAt(mid) < *from) lo = mid + 1;
      else hi = mid;
    }
    a = lo;
  }
  if (to) {
    std::size_t lo = 0, hi = rows;
    while (lo < hi) {
      const std::size_t mid = (lo + hi) / 2;
      if (tAt(mid) <= *to) lo = mid + 1;
      else hi = mid;
    }
    b = lo;
  }
  return {a, std::max(a, b)};
}

std::string builtinPage() {
  return R"(<!doctype html><html><head><meta charset="utf-8"><title>RobustLab</title></head>
<body style="font-family:sans-serif;max-width:40em;margin:3em auto">
<h1>RobustLab</h1><p>The dashboard is not built. Build it with <code>cd web &amp;&amp; npm ci &amp;&amp; npm run build</code>
or start labd with <code>--web DIR</code>.</p>
<p>The API answers under <a href="/api/health">/api/health</a>, <a href="/api/scenarios">/api/scenarios</a>,
<a href="/api/controllers">/api/controllers</a> and <a href="/api/runs">/api/runs</a>.</p></body></html>
)";
}

std::string mimeOf(const std::filesystem::path& p) {
  static const std::map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
      {".json", "application/json"}, {".svg", "image/svg+xml"}, {".png", "image/png"},
      {".ico", "image/x-icon"}, {".woff2", "font/woff2"}, {".woff", "font/woff"},
      {".map", "application/json"}, {".txt", "text/plain; charset=utf-8"}, {".wasm", "application/wasm"}};
  auto it = types.find(p.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

}  // namespace

Response errorResponse(int status, const std::string& code, const std::string& detail,
                       const std::vector<std::string>& allowed) {
  json j = {{"error", code}, {"detail", detail}};
  if (!allowed.empty()) j["allowed"] = allowed;
  return jsonResponse(status, j);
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

Api::Api(const lab::ScenarioLibrary& library, RunManager& runs, db::Database& db, std::filesystem::path webDir,
         hw::HardwareBackend* hardware)
    : lib_(library), runs_(runs), db_(db), webDir_(std::move(webDir)), hw_(hardware) {}

// The hardware lease of a run and its client notifications. The lease's
// errors become API errors: busy → 409, a silent servo or bus → 503.
RunHooks Api::hardwareHooks(const lab::Experiment& experiment) {
  if (!hw_) throw ApiError(409, "no_hardware", "labd was started without --hardware");
  hw::HardwareBackend* hw = hw_;
  const int dof = experiment.plant->dof();
  const double Ts = experiment.plant->controlPeriod();
  const sim::CommandKind command = experiment.controller->info().command;
  const std::string scenario = experiment.scenario ? experiment.scenario->id : std::string("?");
  RunHooks hooks;
  hooks.plant = [=](long long id) {
    std::unique_ptr<sim::Plant> plant;
    try {
      plant = hw->lease(std::to_string(id), command, Ts);
    } catch (const hw::HardwareBusy& e) {
      throw ApiError(409, "conflict", e.what());
    } catch (const std::exception& e) {
      throw ApiError(503, "hardware_error", std::string("the hardware did not respond: ") + e.what());
    }
    if (plant->dof() != dof)
      throw ApiError(400, "bad_request",
                     "scenario '" + scenario + "' has " + std::to_string(dof) + " joints but the hardware arm '" +
                         hw->config().name + "' has " + std::to_string(plant->dof()) +
                         "; allowed: a scenario with " + std::to_string(plant->dof()) + " joints");
    return plant;
  };
  hooks.clients = [hw](bool connected) {
    if (connected) hw->clientReconnected();
    else hw->clientDisconnected();
  };
  return hooks;
}

Response Api::hardwareRoute(const std::string& m, const std::vector<std::string>& parts) {
  if (parts.size() == 2) {
    if (m != "GET") methodNotAllowed(m, {"GET"});
    return jsonResponse(200, hw_ ? hw_->status() : json{{"backend", "none"}});
  }
  if (parts.size() == 3 && parts[2] == "estop") {
    if (m != "POST") methodNotAllowed(m, {"POST"});
    if (!hw_) throw ApiError(409, "no_hardware", "labd was started without --hardware");
    // Torque off first, then end the owning run.
    const std::string owner = hw_->owner();
    hw_->emergencyStop();
    json body = {{"stopped", true}, {"run", nullptr}};
    if (!owner.empty()) {
      long long id = 0;
      const auto [ptr, ec] = std::from_chars(owner.data(), owner.data() + owner.size(), id);
      if (ec == std::errc() && ptr == owner.data() + owner.size() && runs_.requestStop(id)) body["run"] = id;
    }
    return jsonResponse(200, body);
  }
  const std::vector<std::string> endpoints = {"/api/hardware", "/api/hardware/estop"};
  throw ApiError(404, "not_found", "no such endpoint; allowed: " + join(endpoints), endpoints);
}

Response Api::handle(const Request& req) noexcept {
  try {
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
  if (auto live = runs_.find(id); live && !live->deleteRequested()) return id;
  if (db_.getRun(id, false)) return id;
  return std::nullopt;
}

Response Api::route(const Request& req, const std::string& path, const Query& query) {
  const auto parts = splitPath(path);
  const std::string& m = req.method;
  if (parts.empty() || parts[0] != "api") {
    if (m != "GET" && m != "HEAD") methodNotAllowed(m, {"GET", "HEAD"});
    return staticFile(path);
  }
  auto need = [&](std::initializer_list<const char*> allowed) {
    for (const char* a : allowed)
      if (m == a) return;
    methodNotAllowed(m, std::vector<std::string>(allowed.begin(), allowed.end()));
  };

  // Loads a run's record and samples (live first, then stored).
  auto runData = [&](long long id, bool withSeries) {
    RunData d;
    if (auto live = runs_.find(id); live && !live->deleteRequested()) {
      d.live = live;
      d.record = live->snapshot(true);
      return d;
    }
    auto rec = db_.getRun(id, true);
    if (!rec) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
    d.record = std::move(*rec);
    if (withSeries) {
      d.stored = db_.loadSeries(id);
      if (!d.stored) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
    }
    return d;
  };

  const std::size_t n = parts.size();
  if (n == 2 && parts[1] == "health") {
    need({"GET"});
    return jsonResponse(200, {{"status", "ok"}, {"version", "0.1.0"}, {"runs_active", runs_.activeCount()}});
  }
  if (n == 2 && parts[1] == "scenarios") {
    need({"GET"});
    json out = json::array();
    for (const auto& s : lib_.all()) out.push_back(lab::scenarioSummary(s));
    return jsonResponse(200, out);
  }
  if (n == 2 && parts[1] == "controllers") {
    need({"GET"});
    json out = json::array();
    for (const auto& e : ctrl::registry()) {
      json c = lab::controllerJson(e.info);
      // Signals need a built controller; use the first scenario that lists it.
      c["signals"] = json::array();
      for (const auto& s : lib_.all())
        if (s.findController(e.info.id)) {
          try {
            lab::RunOptions opt;
            opt.controller = e.info.id;
            auto ex = lab::buildExperiment(s, opt);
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
  if (n == 2 && parts[1] == "conditions") {
    need({"POST"});
    const json body = parseBody(req.body);
    checkKeys(body, {"scenario", "controller", "params"});
    auto ex = experimentOf(lib_, body, {});
    const auto conds = ex.controller->conditions();
    const bool all = std::all_of(conds.begin(), conds.end(), [](const auto& c) { return c.holds; });
    return jsonResponse(200, {{"conditions", lab::conditionsJson(conds)}, {"all_hold", all}, {"params", ex.controller->params()}});
  }

  if (n >= 2 && parts[1] == "compare") {
    need({"GET"});
    if (n > 3 || (n == 3 && parts[2] != "report.html"))
      throw ApiError(404, "not_found", "no such endpoint " + path + "; allowed: /api/compare, /api/compare/report.html");
    auto it = query.find("ids");
    if (it == query.end() || it->second.empty())
      throw ApiError(400, "bad_request", "query parameter 'ids' is required, e.g. ?ids=3,4");
    const auto idText = splitList(it->second);
    if (idText.size() > static_cast<std::size_t>(kMaxCompare))
      throw ApiError(400, "out_of_range", "at most " + std::to_string(kMaxCompare) + " runs can be compared; got " +
                                             std::to_string(idText.size()));
    std::vector<RunData> data;
    for (const auto& s : idText) {
      long long id = 0;
      const auto res = std::from_chars(s.data(), s.data() + s.size(), id);
      if (res.ec != std::errc() || res.ptr != s.data() + s.size() || id <= 0)
        throw ApiError(400, "wrong_type", "ids: '" + s + "' is not a run id (a positive integer)");
      try {
        data.push_back(runData(id, true));
      } catch (const ApiError& e) {
        throw ApiError(404, "not_found", e.what());
      }
    }
    if (n == 3) {
      std::vector<ReportRun> rr;
      for (const auto& d : data) rr.push_back({detailJson(d.record), &d.series()});
      Response r;
      r.contentType = "text/html; charset=utf-8";
      r.body = compareReportHtml(rr, lib_.find(data.front().record.scenario));
      return r;
    }
    // Series on a common time grid (sample-and-hold at the nearest earlier row).
    const auto points = static_cast<std::size_t>(intParam(query, "max_points", 1000, 2, 20000));
    std::vector<std::string> wanted;
    if (auto c = query.find("channels"); c != query.end() && !c->second.empty()) wanted = splitList(c->second);
    double tMax = 0;
    for (const auto& d : data)
      if (d.rows()) tMax = std::max(tMax, d.series().at(d.rows() - 1, 0));
    json grid = json::array();
    for (std::size_t i = 0; i < points; ++i) grid.push_back(tMax * static_cast<double>(i) / static_cast<double>(points - 1));
    json series = {{"t", grid}};
    json runs = json::array();
    for (const auto& d : data) {
      json s = summaryJson(d.record);
      s["metrics"] = d.record.metrics;
      s["params"] = d.record.params;
      s["events"] = d.record.events;
      runs.push_back(s);
      const auto& rec = d.series();
      json cols = json::object();
      for (std::size_t c = 1; c < rec.channelCount(); ++c) {
        const auto& ch = rec.channels()[c];
        const bool take = wanted.empty() ? (ch.group == "q" || ch.group == "q_d" || ch.group == "e" || ch.group == "tau")
                                         : std::find(wanted.begin(), wanted.end(), ch.name) != wanted.end();
        if (!take) continue;
        json col = json::array();
        const double Ts = d.record.Ts > 0 ? d.record.Ts : 1;
        for (std::size_t i = 0; i < points; ++i) {
          const double t = grid[i].get<double>();
          const auto row = static_cast<std::size_t>(std::floor(t / Ts + 1e-9));
          if (row < d.rows() && std::isfinite(rec.at(row, c))) col.push_back(rec.at(row, c));
          else col.push_back(nullptr);
        }
        cols[ch.name] = std::move(col);
      }
      series[std::to_string(d.record.id)] = std::move(cols);
    }
    return jsonResponse(200, {{"runs", runs}, {"series", series}});
  }

  if (n >= 2 && parts[1] == "hardware") return hardwareRoute(m, parts);
  if (n < 2 || parts[1] != "runs") throw ApiError(404, "not_found", "no such endpoint " + path + "; see docs/api.md");

  if (n == 2) {
    need({"GET", "POST"});
    if (m == "POST") {
      const json body = parseBody(req.body);
      checkKeys(body, {"scenario", "controller", "variant", "params", "duration", "seed", "mode", "speed", "ideal", "backend"});
      lab::RunOptions opt;
      if (body.contains("duration")) {
        if (!body["duration"].is_number())
          throw ApiError(400, "wrong_type", std::string("'duration' must be a number (s), got ") + body["duration"].type_name());
        // The range (at least one control period, whole periods, ≤ 3600 s, the step counts) is the
        // preset's, checked by lab::buildExperiment like labctl's --duration.
        opt.duration = body["duration"].get<double>();
      }
      if (body.contains("variant")) {
        if (!body["variant"].is_string())
          throw ApiError(400, "wrong_type", "'variant' must be a string (a preset entry's variant key)");
        opt.variant = body["variant"].get<std::string>();
      }
      if (body.contains("seed")) {
        if (!body["seed"].is_number_unsigned())
          throw ApiError(400, "wrong_type", "'seed' must be a non-negative integer, got " + body["seed"].dump());
        opt.seed = body["seed"].get<std::uint64_t>();
      }
      if (body.contains("ideal")) {
        if (!body["ideal"].is_boolean()) throw ApiError(400, "wrong_type", "'ideal' must be true or false");
        opt.idealPlant = body["ideal"].get<bool>();
      }
      db::RunRecord meta;
      meta.mode = "realtime";
      if (body.contains("mode")) {
        const std::vector<std::string> modes = {"realtime", "fast"};
        if (!body["mode"].is_string() || std::find(modes.begin(), modes.end(), body["mode"].get<std::string>()) == modes.end())
          throw ApiError(400, "bad_request", "'mode' must be \"realtime\" or \"fast\", got " + body["mode"].dump(), modes);
        meta.mode = body["mode"].get<std::string>();
      }
      meta.speed = 1;
      if (body.contains("speed")) {
        if (!body["speed"].is_number())
          throw ApiError(400, "wrong_type", std::string("'speed' must be a number, got ") + body["speed"].type_name());
        meta.speed = body["speed"].get<double>();
        if (!(meta.speed > 0) || meta.speed > 100)
          throw ApiError(400, "out_of_range", "speed " + lab::formatNumber(meta.speed) + " is out of range; allowed: (0, 100]");
      }
      meta.backend = "sim";
      if (body.contains("backend")) {
        const std::vector<std::string> backends = {"sim", "hardware"};
        if (!body["backend"].is_string() ||
            std::find(backends.begin(), backends.end(), body["backend"].get<std::string>()) == backends.end())
          throw ApiError(400, "bad_request", "'backend' must be \"sim\" or \"hardware\", got " + body["backend"].dump(),
                         backends);
        meta.backend = body["backend"].get<std::string>();
      }
      if (meta.backend == "hardware") {
        if (!hw_) throw ApiError(409, "no_hardware", "labd was started without --hardware");
        if (meta.mode != "realtime")
          throw ApiError(400, "bad_request", "a hardware run runs in real time; 'mode' \"" + meta.mode +
                         "\" is not allowed (allowed: \"realtime\")", {"realtime"});
        if (meta.speed != 1)
          throw ApiError(400, "out_of_range", "a hardware run runs at wall-clock speed; speed " +
                         lab::formatNumber(meta.speed) + " is not allowed (allowed: 1)", {"1"});
      }
      auto ex = experimentOf(lib_, body, opt);
      meta.scenario = ex.scenario->id;
      RunHooks hooks;
      if (meta.backend == "hardware") hooks = hardwareHooks(ex);
      std::shared_ptr<LiveRun> run;
      try {
        run = runs_.start(std::move(ex), std::move(meta), std::move(hooks));
      } catch (const hw::HardwareBusy& e) {
        throw ApiError(409, "conflict", e.what());
      } catch (const hw::HardwareError& e) {
        // The arm failed while the run was being set up (torque on, first reading).
        throw ApiError(503, "hardware_error", std::string("the hardware did not respond: ") + e.what());
      }
      Response r = jsonResponse(201, {{"id", run->meta.id}});
      r.headers.emplace_back("Location", "/api/runs/" + std::to_string(run->meta.id));
      return r;
    }
    db::RunFilter f;
    const std::vector<std::string> statuses = {"running", "completed", "stopped", "diverged", "failed", "aborted"};
    if (auto it = query.find("scenario"); it != query.end()) f.scenario = it->second;
    if (auto it = query.find("controller"); it != query.end()) f.controller = it->second;
    if (auto it = query.find("status"); it != query.end() && !it->second.empty()) {
      if (std::find(statuses.begin(), statuses.end(), it->second) == statuses.end())
        throw ApiError(400, "bad_request", "unknown status '" + it->second + "'; allowed: " + join(statuses), statuses);
      f.status = it->second;
    }
    f.limit = static_cast<int>(intParam(query, "limit", 50, 1, 500));
    f.offset = static_cast<int>(intParam(query, "offset", 0, 0, 1'000'000'000));
    long long total = 0;
    auto rows = db_.listRuns(f, &total);
    json out = json::array();
    for (auto& r : rows) {
      // Live runs: the database row says "running" with t = 0; show where they are.
      if (auto live = runs_.find(r.id)) {
        if (live->deleteRequested()) continue;
        const auto snap = live->snapshot(false);
        if (snap.status == "running" || r.status == "running") r = snap;
      }
      out.push_back(summaryJson(r));
    }
    return jsonResponse(200, {{"total", total}, {"runs", out}});
  }

  const long long id = parseId(parts[2]);
  if (n == 3) {
    need({"GET", "DELETE"});
    if (m == "DELETE") {
      if (!runs_.remove(id)) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
      Response r;
      r.status = 204;
      r.contentType.clear();
      return r;
    }
    auto d = runData(id, false);
    json j = detailJson(d.record);
    j["stored"] = d.live ? d.live->stored() : true;
    j["params_now"] = d.live ? d.live->currentParams() : [&] {
      json p = d.record.params;
      for (const auto& e : d.record.events) p[e.at("name").get<std::string>()] = e.at("new");
      return p;
    }();
    return jsonResponse(200, j);
  }
  if (n != 4) throw ApiError(404, "not_found", "no such endpoint " + path + "; see docs/api.md");
  const std::string& what = parts[3];

  if (what == "params") {
    need({"PATCH"});
    auto live = runs_.find(id);
    if (!live || live->deleteRequested() || live->ended() || live->run->status() != lab::RunStatus::running) {
      if (!live && !db_.getRun(id, false)) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
      throw ApiError(409, "not_running", "run " + std::to_string(id) + " has ended; gains can change only while it runs");
    }
    const json body = parseBody(req.body);
    if (body.empty()) throw ApiError(400, "bad_request", "no parameters given; send {name: value, ...}");
    const auto values = parseParams(body, "body");
    const auto& specs = live->run->experiment().controller->info().params;
    const int dof = live->run->experiment().plant->dof();
    if (auto err = ctrl::validate(specs, dof, values)) paramError(*err, specs, dof, values);
    std::vector<std::string> tunable;
    for (const auto& s : specs)
      if (s.tunable) tunable.push_back(s.name);
    for (const auto& [name, v] : values)
      if (!ctrl::findSpec(specs, name)->tunable)
        throw ApiError(400, "not_tunable",
                       "parameter '" + name + "' cannot change during a run (it sizes or initialises the controller); "
                       "set it when starting the run; tunable: " + join(tunable),
                       tunable);
    json applied = json::object();
    for (const auto& [name, v] : values) {
      const auto& spec = *ctrl::findSpec(specs, name);
      const auto full = ctrl::expand(spec, dof, v);
      if (!live->run->postParamChange(ctrl::indexOf(specs, name), full))
        throw ApiError(409, "conflict", "too many pending gain changes; retry after the next control step");
      applied[name] = full;
    }
    return jsonResponse(200, {{"applied", applied}});
  }
  if (what == "stop") {
    need({"POST"});
    if (auto live = runs_.find(id); live && !live->deleteRequested()) {
      live->run->requestStop();
      // Wait briefly for the loop to see it, so the answer carries the end status.
      for (int i = 0; i < 200 && !live->ended(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      return jsonResponse(200, {{"status", live->ended() ? live->final().status : std::string("stopping")}});
    }
    auto rec = db_.getRun(id, false);
    if (!rec) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
    return jsonResponse(200, {{"status", rec->status}});
  }
  if (what == "conditions") {
    need({"POST"});
    auto d = runData(id, false);
    json body = req.body.empty() ? json::object() : parseBody(req.body);
    checkKeys(body, {"params"});
    json full = {{"scenario", d.record.scenario}, {"controller", d.record.controller}};
    // The run's current gains, with the request's on top.
    json p = d.live ? d.live->currentParams() : d.record.params;
    if (body.contains("params")) {
      if (!body["params"].is_object()) throw ApiError(400, "wrong_type", "'params' must be an object");
      for (const auto& [k, v] : body["params"].items()) p[k] = v;
    }
    full["params"] = p;
    auto ex = experimentOf(lib_, full, {});
    const auto conds = ex.controller->conditions();
    const bool all = std::all_of(conds.begin(), conds.end(), [](const auto& c) { return c.holds; });
    return jsonResponse(200, {{"conditions", lab::conditionsJson(conds)}, {"all_hold", all}, {"params", ex.controller->params()}});
  }

  need({"GET"});
  if (what == "series") {
    auto d = runData(id, true);
    const auto& rec = d.series();
    std::vector<std::size_t> cols;
    std::vector<std::string> names;
    std::vector<std::string> allNames;
    for (const auto& c : rec.channels()) allNames.push_back(c.name);
    if (auto it = query.find("channels"); it != query.end() && !it->second.empty()) {
      for (const auto& name : splitList(it->second)) {
        const int c = rec.channelIndex(name);
        if (c < 0) throw ApiError(400, "unknown_parameter", "unknown channel '" + name + "'; allowed: " + join(allNames), allNames);
        cols.push_back(static_cast<std::size_t>(c));
        names.push_back(name);
      }
    } else {
      for (std::size_t c = 0; c < rec.channelCount(); ++c) cols.push_back(c);
      names = allNames;
    }
    const auto from = numberParam(query, "from"), to = numberParam(query, "to");
    const auto maxPoints = static_cast<std::size_t>(intParam(query, "max_points", 2000, 2, 1'000'000'000));
    const auto [a, b] = rowRange(rec, d.rows(), from, to);
    const std::size_t total = b - a;
    std::string out = "{\"channels\":" + json(names).dump() + ",\"data\":[";
    const bool decimate = total > maxPoints;
    const std::size_t buckets = maxPoints / 2;
    for (std::size_t k = 0; k < cols.size(); ++k) {
      out += k ? ",[" : "[";
      const std::size_t c = cols[k];
      if (!decimate) {
        for (std::size_t r = a; r < b; ++r) {
          if (r > a) out += ',';
          appendNumber(out, rec.at(r, c));
        }
      } else {
        // Per bucket, the channel's minimum and maximum in time order; the time
        // channel gets the bucket's first and last instants.
        bool firstOut = true;
        for (std::size_t i = 0; i < buckets; ++i) {
          const std::size_t lo = a + total * i / buckets, hi = a + total * (i + 1) / buckets;
          if (lo >= hi) continue;
          std::size_t iMin = lo, iMax = lo;
          if (c == 0) {
            iMin = lo;
            iMax = hi - 1;
          } else {
            for (std::size_t r = lo; r < hi; ++r) {
              const double v = rec.at(r, c);
              if (v < rec.at(iMin, c) || std::isnan(rec.at(iMin, c))) iMin = r;
              if (v > rec.at(iMax, c) || std::isnan(rec.at(iMax, c))) iMax = r;
            }
          }
          const std::size_t r1 = std::min(iMin, iMax), r2 = std::max(iMin, iMax);
          if (!firstOut) out += ',';
          firstOut = false;
          appendNumber(out, rec.at(r1, c));
          out += ',';
          appendNumber(out, rec.at(r2, c));
        }
      }
      out += ']';
    }
    out += "],\"decimated\":";
    out += decimate ? "true" : "false";
    out += ",\"total\":" + std::to_string(total) + ",\"first\":" + std::to_string(a) + "}";
    Response r;
    r.body = std::move(out);
    return r;
  }
  if (what == "export.csv") {
    auto d = runData(id, true);
    std::ostringstream os;
    lab::writeCsv(d.series(), os, 0, d.rows());
    Response r;
    r.contentType = "text/csv; charset=utf-8";
    r.body = os.str();
    r.headers.emplace_back("Content-Disposition", "attachment; filename=\"run-" + std::to_string(id) + ".csv\"");
    return r;
  }
  if (what == "export.json") {
    auto d = runData(id, true);
    const auto& rec = d.series();
    std::string out = "{\"run\":" + detailJson(d.record).dump(-1, ' ', false, json::error_handler_t::replace);
    out += ",\"channels\":" + channelsJson(rec.channels()).dump() + ",\"data\":[";
    for (std::size_t c = 0; c < rec.channelCount(); ++c) {
      out += c ? ",[" : "[";
      for (std::size_t r = 0; r < d.rows(); ++r) {
        if (r) out += ',';
        appendNumber(out, rec.at(r, c));
      }
      out += ']';
    }
    out += "]}";
    Response r;
    r.body = std::move(out);
    r.headers.emplace_back("Content-Disposition", "attachment; filename=\"run-" + std::to_string(id) + ".json\"");
    return r;
  }
  if (what == "report.html") {
    auto d = runData(id, true);
    Response r;
    r.contentType = "text/html; charset=utf-8";
    r.body = runReportHtml({detailJson(d.record), &d.series()}, lib_.find(d.record.scenario));
    return r;
  }
  const std::vector<std::string> endpoints = {"params", "stop", "conditions", "series", "export.csv", "export.json", "report.html"};
  throw ApiError(404, "not_found", "no such endpoint " + path + "; allowed under /api/runs/{id}/: " + join(endpoints), endpoints);
}

Response Api::staticFile(const std::string& path) {
  // No traversal: every segment must be a plain name.
  for (const auto& seg : splitPath(path))
    if (seg == ".." || seg == "." || seg.find('\\') != std::string::npos || seg.find('\0') != std::string::npos)
      throw ApiError(400, "bad_request", "path segments '.' and '..' are not allowed");
  Response r;
  std::error_code ec;
  if (webDir_.empty() || !std::filesystem::is_directory(webDir_, ec)) {
    if (path == "/" || path == "/index.html") {
      r.contentType = "text/html; charset=utf-8";
      r.body = builtinPage();
      return r;
    }
    throw ApiError(404, "not_found", "no such file " + path + " (the dashboard is not built)");
  }
  std::filesystem::path file = webDir_ / std::filesystem::path(path).relative_path();
  if (path.empty() || path.back() == '/') file /= "index.html";
  if (!std::filesystem::is_regular_file(file, ec)) {
    // Client-side routes (no extension) get the app's index.html.
    if (std::filesystem::path(path).extension().empty()) file = webDir_ / "index.html";
    else throw ApiError(404, "not_found", "no such file " + path);
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ApiError(404, "not_found", "no such file " + path);
  std::ostringstream os;
  os << in.rdbuf();
  r.body = os.str();
  r.contentType = mimeOf(file);
  if (path.rfind("/assets/", 0) == 0) r.headers.emplace_back("Cache-Control", "public, max-age=31536000, immutable");
  return r;
}

}  // namespace rl::server
