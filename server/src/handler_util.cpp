#include "handler_util.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/numbers.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/server/frames.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace rl::server {

using nlohmann::json;

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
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
  r.body = dumpJson(body);
  return r;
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

namespace {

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

}  // namespace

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

json conditionsAnswer(const lab::Experiment& ex) {
  const auto conds = ex.controller->conditions();
  const bool all = std::all_of(conds.begin(), conds.end(), [](const auto& c) { return c.holds; });
  return {{"conditions", lab::conditionsJson(conds)}, {"all_hold", all}, {"params", ex.controller->params()}};
}

RunData runData(ApiServices& svc, long long id, bool withSeries) {
  RunData d;
  if (auto live = svc.runs.find(id); live && !live->deleteRequested()) {
    d.live = live;
    d.record = live->snapshot(true);
    return d;
  }
  auto rec = svc.db.getRun(id, true);
  if (!rec) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
  d.record = std::move(*rec);
  if (withSeries) {
    d.stored = svc.runs.storedSeries(id);  // shared with other readers of the run
    if (!d.stored) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
  }
  return d;
}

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

}  // namespace rl::server
