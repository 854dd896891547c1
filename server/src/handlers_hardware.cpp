// The arm of `labd --hardware`: GET /api/hardware, POST /api/hardware/estop,
// and the lease a hardware run takes (POST /api/runs with backend "hardware").
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/hardware/backend.hpp"
#include "robustlab/server/access.hpp"
#include "robustlab/server/arm_schedule.hpp"
#include "robustlab/hardware/realtime.hpp"

#include "robustlab/lab/output.hpp"

#include <charconv>
#include <iostream>
#include <mutex>

namespace rl::server {

using nlohmann::json;

namespace {

hw::HardwareBackend& requireHardware(ApiServices& svc) {
  if (!svc.hw) throw ApiError(409, "no_hardware", "labd was started without --hardware");
  return *svc.hw;
}

}  // namespace

namespace {

// The run's lease, shared by its hooks (the plant lives until the run thread releases it).
struct LeaseState {
  hw::HardwarePlant* plant = nullptr;
};

// Who pressed the emergency stop. Single-user mode has no accounts: the
// client's address, "(local user)" on loopback.
// TODO(accounts, issue 11): the signed-in user's name from the session, once it lands.
// Who pressed the emergency stop: the signed-in user (and where from), else the peer.
std::string whoIs(const RouteContext& ctx) {
  const std::string& a = ctx.req.remote;
  if (ctx.principal.signedIn()) return a.empty() ? ctx.principal.name : ctx.principal.name + " (" + a + ")";
  if (a.empty()) return "local user";
  const bool loopback = a == "127.0.0.1" || a == "::1" || a.rfind("127.", 0) == 0 || a == "::ffff:127.0.0.1";
  return loopback ? a + " (local user)" : a;
}

}  // namespace

// The lease's errors become API errors: busy → 409, a silent servo or bus → 503.
RunHooks hardwareHooks(ApiServices& svc, const lab::Experiment& experiment) {
  hw::HardwareBackend* hw = &requireHardware(svc);
  const int dof = experiment.plant->dof();
  const double Ts = experiment.plant->controlPeriod();
  const sim::CommandKind command = experiment.controller->info().command;
  const std::string scenario = experiment.scenario ? experiment.scenario->id : std::string("?");
  const sim::Vec q0 = experiment.q0;
  const hw::ArmConfig config = hw->config();
  auto lease = std::make_shared<LeaseState>();
  RunHooks hooks;
  hooks.plant = [=](long long id) {
    std::unique_ptr<hw::HardwarePlant> plant;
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
                         config.name + "' has " + std::to_string(plant->dof()) +
                         "; allowed: a scenario with " + std::to_string(plant->dof()) + " joints");
    for (int i = 0; i < dof; ++i) {
      const auto& j = config.joints[static_cast<std::size_t>(i)];
      if (!(q0[i] >= j.min && q0[i] <= j.max))
        throw ApiError(400, "out_of_range",
                       "scenario '" + scenario + "' starts joint " + j.name + " at " + lab::formatNumber(q0[i]) +
                           " rad, outside the arm's limits; allowed: [" + lab::formatNumber(j.min) + ", " +
                           lab::formatNumber(j.max) + "] rad");
    }
    lease->plant = plant.get();
    return std::unique_ptr<sim::Plant>(std::move(plant));
  };
  // The run's first phase: the arm moves smoothly to the preset's q(0) (a
  // stop cancels it). If it does not get there the plant is not started and
  // the run's first step fails with the cause; the events say which joint.
  hooks.prepare = [lease, q0](const std::function<bool()>& cancelled, const std::function<void(const char*)>& phase) {
    // This thread steps the arm from here on: real-time priority when allowed.
    if (const std::string rt = hw::requestRealtime(hw::kRunThreadPriority); !rt.empty()) {
      static std::once_flag warned;
      std::call_once(warned, [&] { std::cerr << "labd: hardware runs get " << rt << "\n"; });
    }
    phase("moving_to_start");
    try {
      lease->plant->beginApproach(q0);
      for (;;) {
        if (cancelled()) return;
        const hw::ApproachStatus s = lease->plant->approachStep();
        if (s.done) break;
        if (s.failed) return;
      }
      if (!cancelled()) lease->plant->start();
    } catch (const std::exception& e) {
      std::cerr << "labd: the arm could not be brought to its start position: " << e.what() << "\n";
    }
  };
  hooks.finish = [lease] { lease->plant->finishRun(); };
  hooks.conclude = [lease, config] {
    RunConclusion c;
    const hw::RunStats stats = lease->plant->stats();
    c.hardware = hw::toJson(stats, config);
    if (lease->plant->estopped()) {
      c.status = "estopped";
      return c;
    }
    const hw::Verdict v = hw::verdictOf(stats, config);
    if (v.degraded) {
      c.status = "degraded";
      c.cause = v.reason;
    }
    return c;
  };
  hooks.clients = [hw](bool connected) {
    if (connected) hw->clientReconnected();
    else hw->clientDisconnected();
  };
  return hooks;
}

Response getHardware(ApiServices& svc, RouteContext& ctx) {
  json j = svc.hw ? svc.hw->status() : json{{"backend", "none"}};
  // Who drives, how long is left, who watches, what the asker may do (arm_schedule.hpp).
  if (svc.hw && svc.schedule) j["session"] = svc.schedule->status(ctx);
  return jsonResponse(200, j);
}

Response postHardwareEstop(ApiServices& svc, RouteContext& ctx) {
  auto& hw = requireHardware(svc);
  const std::string who = whoIs(ctx);
  // Torque off first, then end the owning run (it ends "estopped", with who).
  const std::string owner = hw.owner();
  hw.emergencyStop(who);
  json body = {{"stopped", true}, {"run", nullptr}, {"by", who}};
  if (!owner.empty()) {
    long long id = 0;
    const auto [ptr, ec] = std::from_chars(owner.data(), owner.data() + owner.size(), id);
    if (ec == std::errc() && ptr == owner.data() + owner.size() && svc.runs.emergencyStopped(id, who)) body["run"] = id;
  }
  body["torque_off"] = hw.status().value("torque_off", false);  // read back, never assumed
  // Who pressed it: ctx.principal (the audit row names them).
  auditEvent(svc, ctx, "estop", body["run"].is_null() ? "arm" : "run " + std::to_string(body["run"].get<long long>()),
             {{"run", body["run"]}});
  return jsonResponse(200, body);
}

}  // namespace rl::server
