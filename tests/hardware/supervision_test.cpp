// Issue 10, finding 3: limits are checked on what the servos measure, not
// only on commands, and the servos' own angle and torque limits are written
// at lease time (EEPROM only when it differs). Emulator on the loopback wire
// with a virtual clock: deterministic.
#include "arm_rig.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace rl::hw;
using namespace arm_rig;
using rl::sim::PlantStatus;
using rl::sim::Vec;

namespace {

// Steps `cmd` until the plant stops (at most `steps`); returns the last result.
rl::sim::PlantStepResult stepUntilStopped(ArmPlant& arm, const Vec& cmd, int steps, int* taken = nullptr) {
  rl::sim::PlantStepResult res;
  int k = 0;
  for (; k < steps; ++k) {
    res = arm.step(cmd);
    if (res.status != PlantStatus::ok) break;
  }
  if (taken) *taken = k;
  return res;
}

ArmEvent lastEvent(const ArmPlant& arm, EventKind kind) {
  ArmEvent out{};
  for (const auto& e : arm.events())
    if (e.kind == kind) out = e;
  return out;
}

}  // namespace

// Before: the servos kept their factory angle limits (0..1023, the whole
// range) and max torque, and the return delay was rewritten on every lease.
TEST(Supervision, ServoLimitsAreWrittenAtLeaseAndEepromOnlyWhenItDiffers) {
  EmulatorConfig e;
  e.returnDelayValue = 250;  // 500 µs, as from the factory; the config wants 0
  ServoBusEmulator emu(e);
  LoopbackTransport wire(emu, 1'000'000);
  Bus bus(wire);
  VirtualPacer pacer(wire);
  ArmConfig cfg = ArmConfig::coolArm();
  cfg.joints[1].min = -2.0;
  cfg.joints[1].max = 1.5;
  cfg.joints[1].torqueLimit = 3.0;
  std::array<std::uint64_t, 3> written{};
  {
    ArmPlant arm(bus, cfg, positionMode(), &pacer);
    for (int i = 0; i < 3; ++i) {
      const std::uint8_t id = cfg.joints[static_cast<std::size_t>(i)].id;
      const auto [cw, ccw] = cfg.angleLimitTicks(i);
      EXPECT_EQ(emu.reg16(id, addr::cw_angle_limit), cw) << "servo " << int(id);
      EXPECT_EQ(emu.reg16(id, addr::ccw_angle_limit), ccw) << "servo " << int(id);
      EXPECT_EQ(emu.reg16(id, addr::max_torque), cfg.torqueLimitRegister(i)) << "servo " << int(id);
      EXPECT_EQ(emu.reg16(id, addr::torque_limit), cfg.torqueLimitRegister(i)) << "servo " << int(id);
      EXPECT_EQ(emu.reg8(id, addr::return_delay), cfg.returnDelayUs / 2) << "servo " << int(id);
      written[static_cast<std::size_t>(i)] = emu.eepromWrites(id);
      EXPECT_GT(written[static_cast<std::size_t>(i)], 0u);
    }
    EXPECT_LT(emu.reg16(2, addr::ccw_angle_limit), 1023);  // not the whole range any more
    EXPECT_NEAR(cfg.torqueLimitRegister(1), 3.0 / 3.6 * 1023, 1.0);
  }
  // A second lease finds the EEPROM as wanted and writes none of it.
  ArmPlant again(bus, cfg, positionMode(), &pacer);
  for (int i = 0; i < 3; ++i) {
    const std::uint8_t id = cfg.joints[static_cast<std::size_t>(i)].id;
    EXPECT_EQ(emu.eepromWrites(id), written[static_cast<std::size_t>(i)]) << "servo " << int(id) << " EEPROM rewritten";
  }
}

// Before: a joint pushed beyond its limit (a 5 kg payload on 4R) sat there
// for seconds with no event. Now: position beyond limit + margin → hold,
// the run stops, one event with the value and the bound.
TEST(Supervision, MeasuredPositionBeyondItsLimitHoldsAndStops) {
  const ArmConfig cfg = ArmConfig::coolArm();
  EmulatorConfig e;
  e.loadInertia = Vec::Constant(3, 1.0);  // slow: the position limit comes before the speed limit
  e.q0 = Vec::Zero(3);
  e.q0[1] = cfg.joints[1].max - 0.1;
  ArmRig r(e, cfg, positionMode(0.01));
  r.arm.reset(e.q0, Vec::Zero(3));
  r.emu.joints().setExternalTorque(1, 6.0);  // a load pulling harder than the servo's 3.6 N·m
  int k = 0;
  const auto res = stepUntilStopped(r.arm, e.q0, 1000, &k);
  ASSERT_EQ(res.status, PlantStatus::fault) << "never stopped";
  EXPECT_NE(std::string(res.cause).find("position limit"), std::string::npos) << res.cause;
  ASSERT_EQ(countEvents(r.arm, EventKind::position_limit), 1);
  const ArmEvent ev = lastEvent(r.arm, EventKind::position_limit);
  EXPECT_EQ(ev.joint, 1);
  EXPECT_GT(ev.value, cfg.joints[1].max + cfg.positionMargin);
  EXPECT_DOUBLE_EQ(ev.limit, cfg.joints[1].max + cfg.positionMargin);
  EXPECT_EQ(countEvents(r.arm, EventKind::speed_limit), 0);
  EXPECT_TRUE(r.arm.holding());
  EXPECT_EQ(r.arm.step(e.q0).status, PlantStatus::fault);  // stays stopped
}

TEST(Supervision, MeasuredSpeedBeyondItsLimitHoldsAndStops) {
  ArmConfig cfg = ArmConfig::coolArm();
  cfg.joints[2].maxSpeed = 2.0;  // below what the emulated servo can reach when knocked (its no-load speed)
  EmulatorConfig e;
  e.loadInertia = Vec::Constant(3, 0.1);  // fast enough to pass 7 rad/s well inside the position limits
  ArmRig r(e, cfg, positionMode(0.01));
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  ASSERT_EQ(r.arm.step(Vec::Zero(3)).status, PlantStatus::ok);
  r.emu.joints().setExternalTorque(2, -8.0);  // knocked: faster than any goal could make it
  const auto res = stepUntilStopped(r.arm, Vec::Zero(3), 200);
  ASSERT_EQ(res.status, PlantStatus::fault);
  EXPECT_NE(std::string(res.cause).find("speed limit"), std::string::npos) << res.cause;
  ASSERT_EQ(countEvents(r.arm, EventKind::speed_limit), 1);
  const ArmEvent ev = lastEvent(r.arm, EventKind::speed_limit);
  EXPECT_EQ(ev.joint, 2);
  EXPECT_GT(std::abs(ev.value), cfg.joints[2].maxSpeed + cfg.speedMargin);
}

// Temperature: a warning event above the warning threshold (the run goes
// on), torque off and the run stopped above the stop threshold.
TEST(Supervision, TemperatureWarnsThenStops) {
  const ArmConfig cfg = ArmConfig::coolArm();
  ArmRig r({}, cfg, positionMode(0.01));
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  r.emu.setTemperature(2, static_cast<std::uint8_t>(cfg.temperatureWarn + 2));
  for (int k = 0; k < 20; ++k) ASSERT_EQ(r.arm.step(Vec::Zero(3)).status, PlantStatus::ok) << k;
  EXPECT_EQ(countEvents(r.arm, EventKind::temperature_warning), 1);  // once, not every cycle
  EXPECT_EQ(lastEvent(r.arm, EventKind::temperature_warning).joint, 1);
  EXPECT_TRUE(r.torqueOn(2));
  r.emu.setTemperature(2, static_cast<std::uint8_t>(cfg.temperatureStop + 1));
  const auto res = stepUntilStopped(r.arm, Vec::Zero(3), 20);
  ASSERT_EQ(res.status, PlantStatus::fault);
  EXPECT_NE(std::string(res.cause).find("too hot"), std::string::npos) << res.cause;
  EXPECT_EQ(countEvents(r.arm, EventKind::temperature_stop), 1);
  for (std::uint8_t id : {1, 2, 3}) EXPECT_FALSE(r.torqueOn(id)) << "servo " << int(id);
}

TEST(Supervision, SupplyVoltageOutOfRangeStops) {
  for (const std::uint8_t decivolts : {95, 200}) {  // 9.5 V (a sagging supply), 20 V
    ArmRig r({}, ArmConfig::coolArm(), positionMode(0.01));
    r.arm.reset(Vec::Zero(3), Vec::Zero(3));
    ASSERT_EQ(r.arm.step(Vec::Zero(3)).status, PlantStatus::ok);
    r.emu.setVoltage(3, decivolts);
    const auto res = stepUntilStopped(r.arm, Vec::Zero(3), 20);
    ASSERT_EQ(res.status, PlantStatus::fault) << decivolts;
    EXPECT_NE(std::string(res.cause).find("voltage"), std::string::npos) << res.cause;
    ASSERT_EQ(countEvents(r.arm, EventKind::voltage_out_of_range), 1);
    EXPECT_NEAR(lastEvent(r.arm, EventKind::voltage_out_of_range).value, decivolts * 0.1, 1e-9);
    for (std::uint8_t id : {1, 2, 3}) EXPECT_FALSE(r.torqueOn(id)) << "servo " << int(id);
  }
}
