// Names, verdicts and JSON of the arm backend's events and run statistics.
#include "robustlab/hardware/arm.hpp"

#include <cstdio>
#include <cstring>

namespace rl::hw {

namespace {
const char* const kCauses[] = {
    "hardware stopped",
    "client disconnected: torque off after the deadline",
    "emergency stop: torque off",
    "torque is off (stop or emergency stop)",
    "servo overload: torque off",
    "servo overheating: torque off",
    "servo bus communication timeout: torque off",
    "servo bus communication timeout: torque off is NOT confirmed (see the events)",
    "a joint went beyond its position limit: holding, run stopped (see the events)",
    "a joint moved faster than its speed limit: holding, run stopped (see the events)",
    "a servo is too hot: torque off, run stopped (see the events)",
    "servo supply voltage out of range: torque off, run stopped (see the events)",
    "the driver lost labd: hold, then torque off",
    "the hardware driver stopped answering: the run is stopped (the driver switches torque off)",
    "the plant was released",
    "the arm did not reach its start position: the run did not start (see the events)",
};
constexpr int kCauseCount = static_cast<int>(sizeof kCauses / sizeof kCauses[0]);
}  // namespace

int faultCauseIndex(const char* cause) noexcept {
  if (!cause) return 0;
  for (int i = 0; i < kCauseCount; ++i)
    if (cause == kCauses[i] || std::strcmp(cause, kCauses[i]) == 0) return i;
  return 0;
}

const char* faultCause(int index) noexcept { return index >= 0 && index < kCauseCount ? kCauses[index] : kCauses[0]; }

const char* toString(EventKind k) {
  switch (k) {
    case EventKind::saturation: return "saturation";
    case EventKind::command_refused_invalid: return "command_refused_invalid";
    case EventKind::servo_error: return "servo_error";
    case EventKind::communication_failure: return "communication_failure";
    case EventKind::communication_timeout: return "communication_timeout";
    case EventKind::shutdown_overload: return "shutdown_overload";
    case EventKind::overrun: return "overrun";
    case EventKind::position_limit: return "position_limit";
    case EventKind::speed_limit: return "speed_limit";
    case EventKind::temperature_warning: return "temperature_warning";
    case EventKind::temperature_stop: return "temperature_stop";
    case EventKind::voltage_out_of_range: return "voltage_out_of_range";
    case EventKind::hold: return "hold";
    case EventKind::resume: return "resume";
    case EventKind::torque_off: return "torque_off";
    case EventKind::torque_off_unconfirmed: return "torque_off_unconfirmed";
    case EventKind::emergency_stop: return "emergency_stop";
    case EventKind::host_lost: return "host_lost";
    case EventKind::approach_started: return "approach_started";
    case EventKind::approach_done: return "approach_done";
    case EventKind::approach_failed: return "approach_failed";
  }
  return "?";
}

bool isSafetyEvent(EventKind k) {
  switch (k) {
    case EventKind::approach_started:
    case EventKind::approach_done:
    case EventKind::resume:
      return false;
    default:
      return true;
  }
}

const char* saturationText(std::uint8_t m) {
  static const char* const texts[8] = {"",       "torque",          "position",          "torque, position",
                                       "speed",  "torque, speed",   "position, speed",   "torque, position, speed"};
  return texts[m & 7];
}

const char* overrunText(std::uint8_t m) {
  static const char* const texts[4] = {"", "started late", "bus cycle longer than the period",
                                       "started late, bus cycle longer than the period"};
  return texts[m & 3];
}

sim::PlantEvent toPlantEvent(const ArmEvent& e) noexcept {
  sim::PlantEvent p;
  p.t = e.t;
  p.safety = isSafetyEvent(e.kind);
  p.type = toString(e.kind);
  p.joint = e.joint;
  p.value = e.value;
  p.limit = e.limit;
  p.duration = e.duration;
  p.detail = e.kind == EventKind::saturation ? saturationText(e.what) : e.kind == EventKind::overrun ? overrunText(e.what) : "";
  return p;
}

const char* toString(ArmPhase p) {
  switch (p) {
    case ArmPhase::idle: return "idle";
    case ArmPhase::approaching: return "moving_to_start";
    case ArmPhase::running: return "running";
    case ArmPhase::holding: return "holding";
    case ArmPhase::stopped: return "stopped";
  }
  return "?";
}

namespace {
std::string percent(double f) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f %%", 100.0 * f);
  return b;
}
}  // namespace

Verdict verdictOf(const RunStats& s, const ArmConfig& c) {
  Verdict v;
  if (s.steps <= 0) return v;
  const double steps = static_cast<double>(s.steps);
  int worst = -1;
  double worstShare = 0;
  for (int i = 0; i < s.dof && i < c.dof(); ++i) {
    const double share = static_cast<double>(s.joints[static_cast<std::size_t>(i)].saturated) / steps;
    if (share > worstShare) {
      worstShare = share;
      worst = i;
    }
  }
  if (worst >= 0 && worstShare > c.saturationShare) {
    const auto& js = s.joints[static_cast<std::size_t>(worst)];
    std::string what;
    if (js.torqueClipped) what += "torque";
    if (js.positionClamped) what += std::string(what.empty() ? "" : ", ") + "position";
    if (js.speedLimited) what += std::string(what.empty() ? "" : ", ") + "speed";
    v.degraded = true;
    v.reason = "joint " + c.joints[static_cast<std::size_t>(worst)].name + "'s commands saturated (" + what + ") in " +
               percent(worstShare) + " of the steps (more than " + percent(c.saturationShare) + ")";
  }
  const double overrunShare = static_cast<double>(s.overruns) / steps;
  if (overrunShare > c.overrunShare) {
    v.reason += std::string(v.degraded ? "; " : "") + std::to_string(s.overruns) + " of " + std::to_string(s.steps) +
                " cycles overran their period (" + percent(overrunShare) + ", more than " + percent(c.overrunShare) + ")";
    v.degraded = true;
  }
  return v;
}

nlohmann::json toJson(const RunStats& s, const ArmConfig& c) {
  const double steps = s.steps > 0 ? static_cast<double>(s.steps) : 1.0;
  nlohmann::json joints = nlohmann::json::array();
  for (int i = 0; i < s.dof && i < c.dof(); ++i) {
    const auto& j = s.joints[static_cast<std::size_t>(i)];
    joints.push_back({{"name", c.joints[static_cast<std::size_t>(i)].name},
                      {"saturated_fraction", static_cast<double>(j.saturated) / steps},
                      {"saturated_steps", j.saturated},
                      {"torque_clipped", j.torqueClipped},
                      {"position_clamped", j.positionClamped},
                      {"speed_limited", j.speedLimited},
                      {"invalid_commands", j.invalid},
                      {"read_failures", j.readFailures},
                      {"retries", j.retries}});
  }
  const Verdict v = verdictOf(s, c);
  return {{"steps", s.steps},
          {"overruns", s.overruns},
          {"overrun_fraction", static_cast<double>(s.overruns) / steps},
          {"saturation_share", c.saturationShare},
          {"overrun_share", c.overrunShare},
          {"degraded", v.degraded},
          {"degraded_reason", v.reason},
          {"joints", joints}};
}

nlohmann::json toJson(const ArmEvent& e, const ArmConfig* c) {
  nlohmann::json j = {{"t", e.t}, {"kind", toString(e.kind)}, {"safety", isSafetyEvent(e.kind)}, {"joint", e.joint},
                      {"value", e.value}, {"limit", e.limit}};
  if (e.duration > 0 || e.kind == EventKind::saturation || e.kind == EventKind::overrun) j["duration"] = e.duration;
  if (e.kind == EventKind::saturation) j["what"] = saturationText(e.what);
  if (e.kind == EventKind::overrun) j["what"] = overrunText(e.what);
  if (c && e.joint >= 0 && e.joint < c->dof()) j["joint_name"] = c->joints[static_cast<std::size_t>(e.joint)].name;
  return j;
}

}  // namespace rl::hw
