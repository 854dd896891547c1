// The arm of `labd --hardware`: GET /api/hardware, POST /api/hardware/estop,
// and the lease a hardware run takes (POST /api/runs with backend "hardware").
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/hardware/backend.hpp"

#include <charconv>

namespace rl::server {

using nlohmann::json;

namespace {

hw::HardwareBackend& requireHardware(ApiServices& svc) {
  if (!svc.hw) throw ApiError(409, "no_hardware", "labd was started without --hardware");
  return *svc.hw;
}

}  // namespace

// The lease's errors become API errors: busy → 409, a silent servo or bus → 503.
RunHooks hardwareHooks(ApiServices& svc, const lab::Experiment& experiment) {
  hw::HardwareBackend* hw = &requireHardware(svc);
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

Response getHardware(ApiServices& svc, RouteContext&) {
  return jsonResponse(200, svc.hw ? svc.hw->status() : json{{"backend", "none"}});
}

Response postHardwareEstop(ApiServices& svc, RouteContext&) {
  auto& hw = requireHardware(svc);
  // Torque off first, then end the owning run.
  const std::string owner = hw.owner();
  hw.emergencyStop();
  json body = {{"stopped", true}, {"run", nullptr}};
  if (!owner.empty()) {
    long long id = 0;
    const auto [ptr, ec] = std::from_chars(owner.data(), owner.data() + owner.size(), id);
    if (ec == std::errc() && ptr == owner.data() + owner.size() && svc.runs.requestStop(id)) body["run"] = id;
  }
  return jsonResponse(200, body);
}

}  // namespace rl::server
