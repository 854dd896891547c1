#include "robustlab/hardware/arm_config.hpp"

#include "robustlab/sim/model.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

namespace rl::hw {

ArmConfig ArmConfig::coolArm() {
  ArmConfig c;
  const char* names[3] = {"1R", "4R", "7R"};
  for (int i = 0; i < 3; ++i) {
    JointConfig j;
    j.name = names[i];
    j.id = static_cast<std::uint8_t>(i + 1);
    c.joints.push_back(j);
  }
  return c;
}

std::string defaultArmConfigPath() {
#ifdef ROBUSTLAB_HARDWARE_CONFIG_DIR
  return std::string(ROBUSTLAB_HARDWARE_CONFIG_DIR) + "/cool_arm.json";
#else
  return "hardware/config/cool_arm.json";
#endif
}

namespace {
template <class T>
T field(const nlohmann::json& j, const char* key, const std::string& where, T fallback) {
  if (!j.contains(key)) return fallback;
  try {
    return j.at(key).get<T>();
  } catch (const std::exception&) {
    throw HardwareError(where + "." + key + ": wrong type (" + j.at(key).dump() + ")");
  }
}

const std::vector<std::string>& armKeys() {
  static const std::vector<std::string> k = {
      "name", "notes", "baud", "return_delay_us", "comm_timeout", "hold_deadline", "torque_off_deadline",
      "host_lost_hold", "speed_limit_mode", "position_margin", "speed_margin", "temperature_warn",
      "temperature_stop", "voltage_min", "voltage_max", "approach_speed", "approach_tolerance",
      "approach_timeout", "saturation_share", "overrun_share", "joints"};
  return k;
}
const std::vector<std::string>& jointKeys() {
  static const std::vector<std::string> k = {"name", "id", "model", "direction", "zero_offset", "min", "max",
                                             "max_speed", "torque_limit", "kp", "compliance_slope",
                                             "compliance_margin"};
  return k;
}
void checkKeys(const nlohmann::json& j, const std::vector<std::string>& allowed, const std::string& where) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (std::find(allowed.begin(), allowed.end(), it.key()) != allowed.end()) continue;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw HardwareError(where + ": unknown field '" + it.key() + "' (allowed: " + list + ")");
  }
}
}  // namespace

ArmConfig ArmConfig::fromJson(const nlohmann::json& j) {
  if (!j.is_object()) throw HardwareError("arm config: expected a JSON object");
  checkKeys(j, armKeys(), "arm config");
  ArmConfig c;
  c.joints.clear();
  c.name = field<std::string>(j, "name", "arm", c.name);
  c.notes = field<std::string>(j, "notes", "arm", c.notes);
  c.baud = field<double>(j, "baud", "arm", c.baud);
  c.returnDelayUs = field<int>(j, "return_delay_us", "arm", c.returnDelayUs);
  c.commTimeout = field<double>(j, "comm_timeout", "arm", c.commTimeout);
  c.holdDeadline = field<double>(j, "hold_deadline", "arm", c.holdDeadline);
  c.torqueOffDeadline = field<double>(j, "torque_off_deadline", "arm", c.torqueOffDeadline);
  c.hostLostHold = field<double>(j, "host_lost_hold", "arm", c.hostLostHold);
  c.speedLimitMode = field<std::string>(j, "speed_limit_mode", "arm", c.speedLimitMode);
  c.positionMargin = field<double>(j, "position_margin", "arm", c.positionMargin);
  c.speedMargin = field<double>(j, "speed_margin", "arm", c.speedMargin);
  c.temperatureWarn = field<double>(j, "temperature_warn", "arm", c.temperatureWarn);
  c.temperatureStop = field<double>(j, "temperature_stop", "arm", c.temperatureStop);
  c.voltageMin = field<double>(j, "voltage_min", "arm", c.voltageMin);
  c.voltageMax = field<double>(j, "voltage_max", "arm", c.voltageMax);
  c.approachSpeed = field<double>(j, "approach_speed", "arm", c.approachSpeed);
  c.approachTolerance = field<double>(j, "approach_tolerance", "arm", c.approachTolerance);
  c.approachTimeout = field<double>(j, "approach_timeout", "arm", c.approachTimeout);
  c.saturationShare = field<double>(j, "saturation_share", "arm", c.saturationShare);
  c.overrunShare = field<double>(j, "overrun_share", "arm", c.overrunShare);
  if (!j.contains("joints") || !j.at("joints").is_array())
    throw HardwareError("arm config: 'joints' must be an array of joint objects");
  int k = 0;
  for (const auto& jj : j.at("joints")) {
    const std::string where = "joints[" + std::to_string(k++) + "]";
    if (!jj.is_object()) throw HardwareError(where + ": expected a joint object");
    checkKeys(jj, jointKeys(), where);
    JointConfig q;
    q.name = field<std::string>(jj, "name", where, sim::indexedName("q", k));
    const int id = field<int>(jj, "id", where, -1);
    if (id < 0 || id > proto::kMaxId) throw HardwareError(where + ".id: " + std::to_string(id) + " is not a servo ID (0..253)");
    q.id = static_cast<std::uint8_t>(id);
    const auto model = field<std::string>(jj, "model", where, "rx28");
    const auto m = modelFromName(model);
    if (!m) throw HardwareError(where + ".model: '" + model + "' is not known (allowed: rx28, rx64)");
    q.model = *m;
    q.direction = field<int>(jj, "direction", where, 1);
    q.zeroOffset = field<double>(jj, "zero_offset", where, 0.0);
    q.min = field<double>(jj, "min", where, q.min);
    q.max = field<double>(jj, "max", where, q.max);
    q.maxSpeed = field<double>(jj, "max_speed", where, q.maxSpeed);
    q.torqueLimit = field<double>(jj, "torque_limit", where, q.torqueLimit);
    q.kp = field<double>(jj, "kp", where, q.kp);
    q.complianceSlope = field<int>(jj, "compliance_slope", where, q.complianceSlope);
    q.complianceMargin = field<int>(jj, "compliance_margin", where, q.complianceMargin);
    c.joints.push_back(q);
  }
  c.validate();
  return c;
}

void ArmConfig::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (joints.empty() || joints.size() > 8)
    throw HardwareError("arm config: needs 1..8 joints, has " + std::to_string(joints.size()));
  if (!units::baudValueFor(baud))
    throw HardwareError("arm config: baud " + std::to_string(baud) +
                        " is not a Dynamixel rate (2,000,000 / (v + 1), e.g. 1000000, 57600)");
  if (returnDelayUs < 0 || returnDelayUs > 508 || returnDelayUs % 2)
    throw HardwareError("arm config: return_delay_us must be even and in 0..508");
  if (!positive(commTimeout) || !positive(holdDeadline) || !(torqueOffDeadline > holdDeadline))
    throw HardwareError("arm config: comm_timeout and hold_deadline must be > 0 and "
                        "torque_off_deadline > hold_deadline");
  if (!(hostLostHold >= 0 && hostLostHold <= 1.5))
    throw HardwareError("arm config: host_lost_hold must be in [0, 1.5] s (torque is off within 2 s of losing labd)");
  if (speedLimitMode == "refuse")
    throw HardwareError("arm config: speed_limit_mode \"refuse\" is no longer supported: limits saturate "
                        "(allowed: saturate, servo)");
  if (speedLimitMode != "saturate" && speedLimitMode != "servo")
    throw HardwareError("arm config: speed_limit_mode '" + speedLimitMode + "' is not known (allowed: saturate, servo)");
  if (!(positionMargin >= 0 && positionMargin <= 0.5))
    throw HardwareError("arm config: position_margin must be in [0, 0.5] rad");
  if (!(speedMargin >= 0 && speedMargin <= 10)) throw HardwareError("arm config: speed_margin must be in [0, 10] rad/s");
  if (!(temperatureWarn > 0 && temperatureWarn <= temperatureStop && temperatureStop <= 99))
    throw HardwareError("arm config: need 0 < temperature_warn <= temperature_stop <= 99 °C");
  if (!(voltageMin >= 5 && voltageMin < voltageMax && voltageMax <= 25))
    throw HardwareError("arm config: need 5 <= voltage_min < voltage_max <= 25 V");
  if (!(approachSpeed > 0 && approachSpeed <= 3)) throw HardwareError("arm config: approach_speed must be in (0, 3] rad/s");
  if (!(approachTolerance > 0 && approachTolerance <= 0.5))
    throw HardwareError("arm config: approach_tolerance must be in (0, 0.5] rad");
  if (!(approachTimeout > 0 && approachTimeout <= 60))
    throw HardwareError("arm config: approach_timeout must be in (0, 60] s");
  if (!(saturationShare > 0 && saturationShare <= 1)) throw HardwareError("arm config: saturation_share must be in (0, 1]");
  if (!(overrunShare >= 0 && overrunShare <= 1)) throw HardwareError("arm config: overrun_share must be in [0, 1]");
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const auto& j = joints[i];
    const std::string w = "joints[" + std::to_string(i) + "] (" + j.name + ")";
    for (std::size_t k = 0; k < i; ++k)
      if (joints[k].id == j.id) throw HardwareError(w + ": servo ID " + std::to_string(j.id) + " is used twice");
    if (j.id == proto::kBroadcastId) throw HardwareError(w + ".id 254 is the broadcast ID");
    if (j.direction != 1 && j.direction != -1) throw HardwareError(w + ".direction must be 1 or -1");
    if (!(j.min < j.max)) throw HardwareError(w + ": min must be below max");
    if (!(j.maxSpeed > 0 && j.maxSpeed <= 11.8)) throw HardwareError(w + ".max_speed must be in (0, 11.8] rad/s");
    if (!(j.torqueLimit >= 0 && j.torqueLimit <= j.stallTorque()))
      throw HardwareError(w + ".torque_limit must be in [0, " + std::to_string(j.stallTorque()).substr(0, 3) +
                          "] N·m (0: the servo's maximum)");
    if (!positive(j.kp)) throw HardwareError(w + ".kp must be finite and > 0 N·m/rad");
    if (j.complianceSlope < 1 || j.complianceSlope > 254) throw HardwareError(w + ".compliance_slope must be in 1..254");
    if (j.complianceMargin < 0 || j.complianceMargin > 254) throw HardwareError(w + ".compliance_margin must be in 0..254");
    for (double q : {j.min, j.max}) {
      const int t = units::radToTicks(j.direction * q + j.zeroOffset);
      if (!units::inTickRange(t))
        throw HardwareError(w + ": limit " + std::to_string(q) + " rad maps to tick " + std::to_string(t) +
                            ", outside the servo's 0..1023");
    }
  }
}

ArmConfig ArmConfig::load(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw HardwareError("cannot read arm config '" + path + "'");
  nlohmann::json j;
  try {
    f >> j;
  } catch (const std::exception& e) {
    throw HardwareError("arm config '" + path + "' is not valid JSON: " + e.what());
  }
  try {
    return fromJson(j);
  } catch (const HardwareError& e) {
    throw HardwareError("arm config '" + path + "': " + e.what());
  }
}

nlohmann::json ArmConfig::toJson() const {
  nlohmann::json j;
  j["name"] = name;
  if (!notes.empty()) j["notes"] = notes;
  j["baud"] = baud;
  j["return_delay_us"] = returnDelayUs;
  j["comm_timeout"] = commTimeout;
  j["hold_deadline"] = holdDeadline;
  j["torque_off_deadline"] = torqueOffDeadline;
  j["host_lost_hold"] = hostLostHold;
  j["speed_limit_mode"] = speedLimitMode;
  j["position_margin"] = positionMargin;
  j["speed_margin"] = speedMargin;
  j["temperature_warn"] = temperatureWarn;
  j["temperature_stop"] = temperatureStop;
  j["voltage_min"] = voltageMin;
  j["voltage_max"] = voltageMax;
  j["approach_speed"] = approachSpeed;
  j["approach_tolerance"] = approachTolerance;
  j["approach_timeout"] = approachTimeout;
  j["saturation_share"] = saturationShare;
  j["overrun_share"] = overrunShare;
  j["joints"] = nlohmann::json::array();
  for (const auto& q : joints) {
    j["joints"].push_back({{"name", q.name}, {"id", q.id}, {"model", std::string(rl::hw::toString(q.model))},
                           {"direction", q.direction}, {"zero_offset", q.zeroOffset}, {"min", q.min},
                           {"max", q.max}, {"max_speed", q.maxSpeed}, {"torque_limit", q.torqueLimit},
                           {"kp", q.kp}, {"compliance_slope", q.complianceSlope},
                           {"compliance_margin", q.complianceMargin}});
  }
  return j;
}

void ArmConfig::save(const std::string& path) const {
  std::ofstream f(path);
  if (!f) throw HardwareError("cannot write arm config '" + path + "'");
  f << toJson().dump(2) << "\n";
  if (!f) throw HardwareError("cannot write arm config '" + path + "'");
}

int ArmConfig::jointToTick(int i, double q) const {
  const auto& j = joints[static_cast<std::size_t>(i)];
  return units::radToTicks(j.direction * q + j.zeroOffset);
}

double ArmConfig::tickToJoint(int i, int tick) const {
  const auto& j = joints[static_cast<std::size_t>(i)];
  return j.direction * (units::ticksToRad(tick) - j.zeroOffset);
}

std::pair<int, int> ArmConfig::angleLimitTicks(int i) const {
  const auto& j = joints[static_cast<std::size_t>(i)];
  const int a = jointToTick(i, j.min), b = jointToTick(i, j.max);
  // One tick of slack outwards: a goal clamped to [min, max] is never refused for rounding.
  return {std::clamp(std::min(a, b) - 1, 0, units::kMaxTick), std::clamp(std::max(a, b) + 1, 0, units::kMaxTick)};
}

int ArmConfig::torqueLimitRegister(int i) const {
  const auto& j = joints[static_cast<std::size_t>(i)];
  return std::clamp(static_cast<int>(std::lround(j.effectiveTorqueLimit() / j.stallTorque() * 1023.0)), 0, 1023);
}

}  // namespace rl::hw
