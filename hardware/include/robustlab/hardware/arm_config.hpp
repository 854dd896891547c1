// The arm configuration (JSON, hardware/config/cool_arm.json): per joint the
// servo ID, model, direction (±1), zero offset (rad, servo angle at joint
// angle 0), position limits (rad), speed limit (rad/s), torque limit (N·m),
// k_p (N·m/rad, from calibration) and compliance; the bus rate and return
// delay; the safety deadlines and supervision thresholds; the move to the
// start position; when a run counts as degraded.
//
// Joint angle q = direction · (servo angle − zero offset), servo angle =
// (tick − 512) · 300°/1023.
#pragma once

#include "robustlab/hardware/control_table.hpp"
#include "robustlab/hardware/protocol.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rl::hw {

class HardwareError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct JointConfig {
  std::string name;
  std::uint8_t id = 1;
  ServoModel model = ServoModel::rx28;
  int direction = 1;          // +1 or −1
  double zeroOffset = 0.0;    // rad (servo angle at joint zero)
  double min = -2.5, max = 2.5;  // rad (joint angle); written to the servo's CW/CCW angle limits
  double maxSpeed = 6.0;      // rad/s
  double torqueLimit = 0;     // N·m; 0 = the servo's maximum (3.6 RX-28, 5.1 RX-64); written to the servo
  double kp = 23.0;           // N·m/rad (converter gain, identified by calibration)
  int complianceSlope = 32;   // 1..254
  int complianceMargin = 0;   // ticks (0 = "P gain only")

  // The servo's stall torque (N·m) and the effective torque limit.
  double stallTorque() const { return model == ServoModel::rx28 ? 3.6 : 5.1; }
  double effectiveTorqueLimit() const { return torqueLimit > 0 ? torqueLimit : stallTorque(); }
};

struct ArmConfig {
  std::string name = "COOL arm (right), 3-DoF: 1R, 4R, 7R";
  std::string notes;          // kept as it is when the file is rewritten (calibration)
  double baud = 1'000'000;
  int returnDelayUs = 0;      // written to every servo's EEPROM, only when it differs (even, 0..508 µs)
  double commTimeout = 0.1;   // s without a valid reading → fault
  double holdDeadline = 0.1;  // s
  double torqueOffDeadline = 2.0;  // s
  // After the host (labd) is lost, the driver holds this long, then torques off (≤ 2 s).
  double hostLostHold = 0.3;  // s
  // How max_speed is enforced: "saturate" — goals are slew-limited to
  // max_speed · Ts (position commands), torque that would accelerate a joint
  // already at max_speed is cut (torque commands); each episode is an event;
  // "servo" — as "saturate", and the servos' moving-speed register is set to
  // max_speed too. Position limits always saturate (goal clamped to [min, max]).
  std::string speedLimitMode = "saturate";
  // Measured-state supervision (every cycle).
  double positionMargin = 0.1;     // rad beyond [min, max] → hold and stop the run
  double speedMargin = 1.0;        // rad/s beyond max_speed → hold and stop the run
  double temperatureWarn = 70;     // °C → an event
  double temperatureStop = 78;     // °C → torque off, the run fails
  double voltageMin = 11.0, voltageMax = 19.0;  // V; outside → torque off, the run fails
  // The move to the preset's q(0) before a run.
  double approachSpeed = 0.5;      // rad/s (peak)
  double approachTolerance = 0.05; // rad
  double approachTimeout = 5.0;    // s beyond the planned duration
  // A run ends "degraded" when any joint's commands saturated in more than
  // this share of its steps, or overruns exceed overrunShare of the cycles.
  double saturationShare = 0.5;
  double overrunShare = 0.05;
  std::vector<JointConfig> joints;

  // The shipped default: COOL arm joints 1R, 4R, 7R on RX-28 IDs 1, 2, 3.
  static ArmConfig coolArm();
  // Throws HardwareError naming the field and what is allowed.
  static ArmConfig fromJson(const nlohmann::json& j);
  static ArmConfig load(const std::string& path);
  nlohmann::json toJson() const;
  void save(const std::string& path) const;
  void validate() const;  // throws HardwareError

  int dof() const { return static_cast<int>(joints.size()); }
  // Joint angle ↔ tick for joint i (tick may be out of 0..1023: check).
  int jointToTick(int i, double q) const;
  double tickToJoint(int i, int tick) const;
  // The servo's CW / CCW angle-limit registers for joint i (ticks, CW ≤ CCW).
  std::pair<int, int> angleLimitTicks(int i) const;
  // The torque-limit register for joint i (0..1023).
  int torqueLimitRegister(int i) const;
};

// The default arm config file shipped with the sources.
std::string defaultArmConfigPath();

}  // namespace rl::hw
