// POST/GET /api/runs; GET/DELETE /api/runs/{id}; PATCH …/params; POST …/stop and …/conditions.
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/server/frames.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/hardware/backend.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/server/access.hpp"
#include "robustlab/server/arm_schedule.hpp"

#include <algorithm>
#include <chrono>
#include <thread>

namespace rl::server {

using nlohmann::json;

namespace {

std::string runClass(ApiServices& svc, long long id) {
  auto r = svc.db.getRun(id, false);
  return r ? r->className : std::string();
}

constexpr double kMinSpeed = 0.01, kMaxSpeed = 100;

// "gain_changes": [{"t": s, "name": gain, "value": number or [per joint]}, …] — gain changes at given
// times (what "Run again" sends to repeat a run's changes); lab::buildExperiment checks names, values and times.
std::vector<lab::GainChangeRequest> parseGainChanges(const json& v) {
  if (!v.is_array()) throw ApiError(400, "wrong_type", "'gain_changes' must be a list of {t, name, value}, got " + dumpJson(v));
  if (v.size() > lab::kMaxGainChanges)
    throw ApiError(400, "out_of_range", "at most " + std::to_string(lab::kMaxGainChanges) + " gain changes can be scheduled; got " +
                                            std::to_string(v.size()));
  std::vector<lab::GainChangeRequest> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const json& x = v[i];
    const std::string where = "gain_changes[" + std::to_string(i) + "]";
    if (!x.is_object() || !x.contains("t") || !x.contains("name") || !x.contains("value"))
      throw ApiError(400, "bad_request", where + " must be {t, name, value}, got " + dumpJson(x), {"t", "name", "value"});
    checkKeys(x, {"t", "name", "value"});
    if (!x["t"].is_number()) throw ApiError(400, "wrong_type", where + ".t must be a number (s), got " + dumpJson(x["t"]));
    if (!x["name"].is_string()) throw ApiError(400, "wrong_type", where + ".name must be a gain's name, got " + dumpJson(x["name"]));
    lab::GainChangeRequest g;
    g.t = x["t"].get<double>();
    g.name = x["name"].get<std::string>();
    const auto values = parseParams(json{{g.name, x["value"]}}, where);
    g.value = values.begin()->second;
    out.push_back(std::move(g));
  }
  return out;
}
}  // namespace

Response postRun(ApiServices& svc, RouteContext& ctx) {
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"scenario", "controller", "variant", "params", "duration", "seed", "mode", "speed", "ideal", "backend", "shared",
                   "gain_changes"});
  lab::RunOptions opt;
  if (body.contains("gain_changes")) opt.gainChanges = parseGainChanges(body["gain_changes"]);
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
      throw ApiError(400, "wrong_type", "'seed' must be a non-negative integer, got " + dumpJson(body["seed"]));
    opt.seed = body["seed"].get<std::uint64_t>();
  }
  if (body.contains("ideal")) {
    if (!body["ideal"].is_boolean()) throw ApiError(400, "wrong_type", "'ideal' must be true or false");
    opt.idealPlant = body["ideal"].get<bool>();
  }
  db::RunRecord meta;
  meta.ideal = opt.idealPlant;
  // The run belongs to the asker (and their class); "shared": true shows it to everyone signed in.
  if (ctx.principal.signedIn()) {
    meta.ownerId = ctx.principal.id;
    meta.owner = ctx.principal.name;
    meta.className = ctx.principal.className;
  }
  if (body.contains("shared")) {
    if (!body["shared"].is_boolean()) throw ApiError(400, "wrong_type", "'shared' must be true or false");
    meta.shared = body["shared"].get<bool>();
  }
  meta.mode = "realtime";
  if (body.contains("mode")) {
    const std::vector<std::string> modes = {"realtime", "fast"};
    if (!body["mode"].is_string() || std::find(modes.begin(), modes.end(), body["mode"].get<std::string>()) == modes.end())
      throw ApiError(400, "bad_request", "'mode' must be \"realtime\" or \"fast\", got " + dumpJson(body["mode"]), modes);
    meta.mode = body["mode"].get<std::string>();
  }
  meta.speed = 1;
  if (body.contains("speed")) {
    if (!body["speed"].is_number())
      throw ApiError(400, "wrong_type", std::string("'speed' must be a number, got ") + body["speed"].type_name());
    meta.speed = body["speed"].get<double>();
    // A floor: below it a run would take days per second of simulated time.
    if (!(meta.speed >= kMinSpeed) || meta.speed > kMaxSpeed)
      throw ApiError(400, "out_of_range", "speed " + lab::formatNumber(meta.speed) + " is out of range; allowed: [" +
                                              lab::formatNumber(kMinSpeed) + ", " + lab::formatNumber(kMaxSpeed) + "]");
  }
  meta.backend = "sim";
  if (body.contains("backend")) {
    const std::vector<std::string> backends = {"sim", "hardware"};
    if (!body["backend"].is_string() ||
        std::find(backends.begin(), backends.end(), body["backend"].get<std::string>()) == backends.end())
      throw ApiError(400, "bad_request", "'backend' must be \"sim\" or \"hardware\", got " + dumpJson(body["backend"]),
                     backends);
    meta.backend = body["backend"].get<std::string>();
  }
  if (meta.backend == "hardware") {
    // A run on the one arm is watched by the lab: shared unless the driver says otherwise.
    if (!body.contains("shared")) meta.shared = true;
    ctx.require(Action::start_hardware);
    if (!svc.hw) throw ApiError(409, "no_hardware", "labd was started without --hardware");
    if (meta.mode != "realtime")
      throw ApiError(400, "bad_request", "a hardware run runs in real time; 'mode' \"" + meta.mode +
                     "\" is not allowed (allowed: \"realtime\")", {"realtime"});
    if (meta.speed != 1)
      throw ApiError(400, "out_of_range", "a hardware run runs at wall-clock speed; speed " +
                     lab::formatNumber(meta.speed) + " is not allowed (allowed: 1)", {"1"});
  }
  auto ex = experimentOf(svc.lib, body, opt);
  meta.scenario = ex.scenario->id;
  RunHooks hooks;
  if (meta.backend == "hardware") {
    // The asker's limits on the arm (arm_schedule.hpp): duration, gain ranges, torque and speed.
    if (svc.schedule) {
      svc.schedule->checkStart(ctx.principal, ex.duration, ex.controller->params());
      for (const auto& g : opt.gainChanges) svc.schedule->checkGains(ctx.principal, json{{g.name, g.value}});
    }
    hooks = hardwareHooks(svc, ex);
    if (const HardwareLimits* lim = svc.schedule ? svc.schedule->limitsFor(ctx.principal) : nullptr) {
      const HardwareLimits limits = *lim;
      const sim::CommandKind command = ex.controller->info().command;
      hooks.plant = [lease = std::move(hooks.plant), limits, command](long long id) {
        return limitPlant(lease(id), limits, command);
      };
    }
  }
  std::shared_ptr<LiveRun> run;
  try {
    run = svc.runs.start(std::move(ex), std::move(meta), std::move(hooks));
  } catch (const hw::HardwareBusy& e) {
    throw ApiError(409, "conflict", e.what());
  } catch (const hw::HardwareError& e) {
    // The arm failed while the run was being set up (torque on, first reading).
    throw ApiError(503, "hardware_error", std::string("the hardware did not respond: ") + e.what());
  }
  auditEvent(svc, ctx, "run_start", "run " + std::to_string(run->meta.id),
             {{"scenario", run->meta.scenario}, {"controller", run->meta.controller}, {"backend", run->meta.backend},
              {"duration", run->meta.duration}});
  Response r = jsonResponse(201, {{"id", run->meta.id}});
  r.headers.emplace_back("Location", "/api/runs/" + std::to_string(run->meta.id));
  return r;
}

Response listRuns(ApiServices& svc, RouteContext& ctx) {
  db::RunFilter f;
  // Every status a run can end with (lab::runStatusNames(): degraded, estopped…), and a run
  // that a labd crash interrupted.
  std::vector<std::string> statuses = lab::runStatusNames();
  if (std::find(statuses.begin(), statuses.end(), "interrupted") == statuses.end()) statuses.push_back("interrupted");
  if (auto it = ctx.query.find("scenario"); it != ctx.query.end()) f.scenario = it->second;
  if (auto it = ctx.query.find("controller"); it != ctx.query.end()) f.controller = it->second;
  if (auto it = ctx.query.find("status"); it != ctx.query.end() && !it->second.empty()) {
    if (std::find(statuses.begin(), statuses.end(), it->second) == statuses.end())
      throw ApiError(400, "bad_request", "unknown status '" + it->second + "'; allowed: " + join(statuses), statuses);
    f.status = it->second;
  }
  if (auto it = ctx.query.find("owner"); it != ctx.query.end()) f.owner = it->second;
  f.visible = runVisibility(ctx);
  f.limit = static_cast<int>(intParam(ctx.query, "limit", 50, 1, 500));
  f.offset = static_cast<int>(intParam(ctx.query, "offset", 0, 0, 1'000'000'000));
  long long total = 0;
  auto rows = svc.db.listRuns(f, &total);
  json out = json::array();
  for (auto& r : rows) {
    // Live runs: the database row says "running" with t = 0; show where they are.
    if (auto live = svc.runs.find(r.id)) {
      if (live->deleteRequested()) continue;
      const auto snap = live->snapshot(false);
      if (snap.status == "running" || r.status == "running") r = snap;
    }
    json j = summaryJson(r);
    // What the asker may do with each run (the dashboard disables the rest, with the reason).
    if (ctx.authz) j["you_may"] = youMay(ctx, r);
    out.push_back(std::move(j));
  }
  return jsonResponse(200, {{"total", total}, {"runs", out}});
}

Response getRun(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  auto d = runData(svc, id, false);
  json j = detailJson(d.record);
  j["stored"] = d.live ? d.live->stored() : true;
  j["params_now"] = d.live ? d.live->currentParams() : [&] {
    json p = d.record.params;
    for (const auto& e : d.record.events)
      if (e.value("kind", "gain") == "gain") p[e.at("name").get<std::string>()] = e.at("new");
    return p;
  }();
  // What the asker may do with it (the dashboard disables the rest, with the reason).
  if (auto stored = svc.db.getRun(id, false)) {
    j["shared"] = stored->shared;
    if (ctx.authz) j["you_may"] = youMay(ctx, *stored);
  }
  return jsonResponse(200, j);
}

Response deleteRun(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  const std::string cls = runClass(svc, id);
  if (!svc.runs.remove(id)) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
  auditEvent(svc, ctx, "run_delete", "run " + std::to_string(id), json::object(), true, cls);
  Response r;
  r.status = 204;
  r.contentType.clear();
  return r;
}

Response patchRunParams(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  auto live = svc.runs.find(id);
  if (!live || live->deleteRequested() || live->ended() || live->run->status() != lab::RunStatus::running) {
    if (!live && !svc.db.getRun(id, false)) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
    throw ApiError(409, "not_running", "run " + std::to_string(id) + " has ended; gains can change only while it runs");
  }
  const json body = parseBody(ctx.req.body);
  if (body.empty()) throw ApiError(400, "bad_request", "no parameters given; send {name: value, ...}");
  const auto values = parseParams(body, "body");
  const auto& specs = live->run->experiment().controller->info().params;
  const int dof = live->run->experiment().plant->dof();
  if (auto err = ctrl::validate(specs, dof, values)) paramError(*err, specs, dof, values);
  std::vector<std::string> tunable;
  for (const auto& spec : specs)
    if (spec.tunable) tunable.push_back(spec.name);
  for (const auto& [name, v] : values)
    if (!ctrl::findSpec(specs, name)->tunable)
      throw ApiError(400, "not_tunable",
                     "parameter '" + name + "' cannot change during a run (it sizes or initialises the controller); "
                     "set it when starting the run; tunable: " + join(tunable),
                     tunable);
  if (live->meta.backend == "hardware" && svc.schedule) {
    json asked = json::object();
    for (const auto& [name, v] : values) asked[name] = v;
    svc.schedule->checkGains(ctx.principal, asked);
  }
  json applied = json::object();
  for (const auto& [name, v] : values) {
    const auto& spec = *ctrl::findSpec(specs, name);
    const auto full = ctrl::expand(spec, dof, v);
    if (!live->run->postParamChange(ctrl::indexOf(specs, name), full))
      throw ApiError(409, "conflict", "too many pending gain changes; retry after the next control step");
    applied[name] = full;
  }
  auditEvent(svc, ctx, "gain_change", "run " + std::to_string(id), {{"applied", applied}, {"t", live->snapshot(false).tEnd}},
             true, live->meta.className);
  return jsonResponse(200, {{"applied", applied}});
}

Response postRunStop(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  if (auto live = svc.runs.find(id); live && !live->deleteRequested()) {
    live->stop();
    auditEvent(svc, ctx, "run_stop", "run " + std::to_string(id), {{"backend", live->meta.backend}}, true,
               live->meta.className);
    // Wait briefly for the loop to see it, so the answer carries the end status.
    for (int i = 0; i < 200 && !live->ended(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return jsonResponse(200, {{"status", live->ended() ? live->final().status : std::string("stopping")}});
  }
  auto rec = svc.db.getRun(id, false);
  if (!rec) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
  return jsonResponse(200, {{"status", rec->status}});
}

Response postRunStore(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  if (auto live = svc.runs.find(id); live && live->storeFailed()) {
    if (auto problem = svc.runs.storageProblem()) throw ApiError(503, "storage_error", *problem);
    const int before = live->storeAttempts();
    svc.runs.retryStore(id);
    // Wait briefly (this holds a worker) for the outcome, so that the answer usually carries it;
    // otherwise 202: GET /api/runs/{id} says "stored" once it is.
    for (int i = 0; i < 50 && live->storeAttempts() == before; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (live->storeAttempts() != before && !live->stored())
      throw ApiError(503, "storage_error", "storing run " + std::to_string(id) + " failed again: " + live->final().cause);
    return jsonResponse(live->stored() ? 200 : 202,
                        {{"stored", live->stored()}, {"status", live->final().status}, {"cause", live->final().cause}});
  }
  if (!svc.runs.find(id) && !svc.db.getRun(id, false)) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
  throw ApiError(409, "conflict", "run " + std::to_string(id) + " is not waiting to be stored (it is stored, or still running)");
}

Response postRunConditions(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  auto d = runData(svc, id, false);
  json body = ctx.req.body.empty() ? json::object() : parseBody(ctx.req.body);
  checkKeys(body, {"params"});
  json full = {{"scenario", d.record.scenario}, {"controller", d.record.controller}};
  // The run's current gains, with the request's on top.
  json p = d.live ? d.live->currentParams() : d.record.params;
  if (body.contains("params")) {
    if (!body["params"].is_object()) throw ApiError(400, "wrong_type", "'params' must be an object");
    for (const auto& [k, v] : body["params"].items()) p[k] = v;
  }
  full["params"] = p;
  auto ex = experimentOf(svc.lib, full, {});
  return jsonResponse(200, conditionsAnswer(ex));
}

Response getRunStream(ApiServices&, RouteContext& ctx) {
  Response r = errorResponse(426, "upgrade_required",
                             "/ws/runs/" + ctx.params.at("id") + " is a WebSocket stream; connect with a WebSocket client");
  r.headers.emplace_back("Upgrade", "websocket");
  return r;
}

Response patchRun(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  const json body = parseBody(ctx.req.body);
  checkKeys(body, {"shared"});
  if (!body.contains("shared") || !body["shared"].is_boolean())
    throw ApiError(400, "bad_request", "send {\"shared\": true} or {\"shared\": false}");
  const bool shared = body["shared"].get<bool>();
  if (!svc.db.setShared(id, shared)) throw ApiError(404, "not_found", "there is no run " + std::to_string(id));
  auditEvent(svc, ctx, shared ? "run_share" : "run_unshare", "run " + std::to_string(id), json::object(), true,
             runClass(svc, id));
  return jsonResponse(200, {{"id", id}, {"shared", shared}});
}

}  // namespace rl::server
