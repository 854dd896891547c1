// The arm backend (Plant over the bus) against the emulator on the
// loopback wire with a virtual clock, the arm config, and the safety
// supervisor with an injected clock.
#include "arm_rig.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace rl::hw;
using namespace arm_rig;
using rl::sim::Vec;


TEST(ArmConfig, ShippedDefaultIsTheCoolArm) {
  const auto c = ArmConfig::load(defaultArmConfigPath());
  ASSERT_EQ(c.dof(), 3);
  EXPECT_EQ(c.joints[0].name, "1R");
  EXPECT_EQ(c.joints[1].name, "4R");
  EXPECT_EQ(c.joints[2].name, "7R");
  EXPECT_EQ(c.joints[2].id, 3);
  EXPECT_EQ(c.baud, 1'000'000);
  const auto d = ArmConfig::fromJson(c.toJson());
  EXPECT_EQ(d.joints[1].kp, c.joints[1].kp);
}

TEST(ArmConfig, ErrorsNameTheFieldAndWhatIsAllowed) {
  auto j = ArmConfig::coolArm().toJson();
  j["joints"][1]["model"] = "ax12";
  try {
    ArmConfig::fromJson(j);
    FAIL();
  } catch (const HardwareError& e) {
    EXPECT_NE(std::string(e.what()).find("joints[1].model"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rx28"), std::string::npos);
  }
  j = ArmConfig::coolArm().toJson();
  j["joints"][0]["max"] = 3.0;  // beyond tick 1023
  EXPECT_THROW(ArmConfig::fromJson(j), HardwareError);
  j = ArmConfig::coolArm().toJson();
  j["joints"][2]["id"] = 1;
  EXPECT_THROW(ArmConfig::fromJson(j), HardwareError);
  j = ArmConfig::coolArm().toJson();
  j["speed"] = 1;
  EXPECT_THROW(ArmConfig::fromJson(j), HardwareError);
  j = ArmConfig::coolArm().toJson();
  j["baud"] = 300000;
  EXPECT_THROW(ArmConfig::fromJson(j), HardwareError);
}

TEST(ArmConfig, DirectionAndZeroOffsetMapping) {
  auto c = ArmConfig::coolArm();
  c.joints[1].direction = -1;
  c.joints[1].zeroOffset = 0.3;
  const int t = c.jointToTick(1, 0.5);
  EXPECT_EQ(t, units::radToTicks(-0.5 + 0.3));
  EXPECT_NEAR(c.tickToJoint(1, t), 0.5, units::kRadPerTick);
  EXPECT_EQ(c.jointToTick(0, 0.0), 512);
}

TEST(ArmSafety, StartupTorqueOff) {
  // Servos left with torque on and a far goal by a host that died.
  EmulatorConfig c;
  c.torqueEnabled = true;
  ArmRig r(c);
  for (std::uint8_t id : {1, 2, 3}) EXPECT_FALSE(r.torqueOn(id));
  EXPECT_TRUE(r.arm.torqueIsOff());
  // Goal = present position before any torque on.
  for (std::uint8_t id : {1, 2, 3})
    EXPECT_EQ(r.emu.reg16(id, addr::goal_position), r.emu.reg16(id, addr::present_position));
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  for (std::uint8_t id : {1, 2, 3}) EXPECT_TRUE(r.torqueOn(id));
  r.arm.stop();
  for (std::uint8_t id : {1, 2, 3}) EXPECT_FALSE(r.torqueOn(id));
}

TEST(ArmSafety, DestructorTorquesOff) {
  EmulatorConfig c;
  ServoBusEmulator emu(c);
  LoopbackTransport wire(emu, 1e6);
  Bus bus(wire);
  VirtualPacer pacer(wire);
  {
    ArmPlant arm(bus, ArmConfig::coolArm(), {}, &pacer);
    arm.reset(Vec::Zero(3), Vec::Zero(3));
    EXPECT_EQ(emu.reg8(2, addr::torque_enable), 1);
  }
  EXPECT_EQ(emu.reg8(2, addr::torque_enable), 0);
}

TEST(ArmPlant, ConfiguresServosAndChecksModels) {
  ArmRig r;
  EXPECT_EQ(r.emu.reg8(1, addr::return_delay), 0);
  EXPECT_EQ(r.emu.reg8(3, addr::cw_compliance_slope), 32);
  EXPECT_EQ(r.arm.dof(), 3);
  EXPECT_TRUE(r.arm.measuresItself());
  auto a = ArmConfig::coolArm();
  a.joints[2].model = ServoModel::rx64;
  ServoBusEmulator emu{EmulatorConfig{}};
  LoopbackTransport wire(emu, 1e6);
  Bus bus(wire);
  VirtualPacer pacer(wire);
  EXPECT_THROW(ArmPlant(bus, a, {}, &pacer), HardwareError);
  a = ArmConfig::coolArm();
  a.joints[2].id = 9;  // absent
  EXPECT_THROW(ArmPlant(bus, a, {}, &pacer), HardwareError);
}

TEST(ArmPlant, DirectPositionBaselineTracks) {
  ArmRig r({}, ArmConfig::coolArm(), positionMode(0.01));
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  double maxErr = 0;
  Vec cmd(3);
  for (int k = 0; k < 300; ++k) {
    const double t = (k + 1) * 0.01;
    cmd << 0.5 * std::sin(t), -0.3 * std::sin(t), 0.2 * std::sin(2 * t);
    auto res = r.arm.step(cmd);
    ASSERT_EQ(res.status, rl::sim::PlantStatus::ok) << res.cause;
    if (k > 50) maxErr = std::max(maxErr, (r.arm.q() - cmd).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(maxErr, 0.05);
  EXPECT_EQ(countEvents(r.arm, EventKind::saturation), 0);
  EXPECT_EQ(countEvents(r.arm, EventKind::approach_done), 1);
  EXPECT_NEAR(r.arm.time(), 3.0, 1e-9);
  const auto h = r.arm.health();
  EXPECT_EQ(h.cycles, 300);
  EXPECT_GT(h.meanCycle, 0.0);
  EXPECT_LT(h.meanCycle, 0.002);  // virtual wire time at 1 Mbps, 3 servos
}

TEST(ArmPlant, TorqueModeUsesTheConverter) {
  ArmPlantOptions o;
  o.controlPeriod = 0.01;
  ArmRig r({}, ArmConfig::coolArm(), o);
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  // A torque of k_p · 0.2 rad asks for a goal 0.2 rad ahead of q (5.4).
  Vec tau = Vec::Constant(3, 23.0 * 0.02);
  ASSERT_EQ(r.arm.step(tau).status, rl::sim::PlantStatus::ok);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.arm.lastGoal()[i], 0.02, 1e-3);
  // P control in torque through (5.4) regulates to the target.
  Vec target(3);
  target << 0.4, -0.4, 0.2;
  for (int k = 0; k < 300; ++k) {
    // A ramped target: a step would ask for goals faster than max_speed.
    const double ramp = std::min(1.0, (k + 1) * 0.01 / 1.5);
    tau = 40.0 * (ramp * target - r.arm.q());
    auto res = r.arm.step(tau);
    ASSERT_EQ(res.status, rl::sim::PlantStatus::ok) << res.cause;
  }
  EXPECT_LT((r.arm.q() - target).cwiseAbs().maxCoeff(), 0.03);
  EXPECT_EQ(countEvents(r.arm, EventKind::saturation), 0);
}

// Issue 10.2: limits saturate (clamp + slew limit) instead of refusing; each
// saturation episode is one event with its duration; the run counts the steps.
TEST(ArmSafety, LimitsSaturateAndEachEpisodeIsAnEvent) {
  ArmRig r({}, ArmConfig::coolArm(), positionMode(0.01));
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  Vec cmd = Vec::Zero(3);
  cmd[0] = 2.6;  // beyond max 2.5, and 260 rad/s from 0: clamped, then slew-limited
  ASSERT_EQ(r.arm.step(cmd).status, rl::sim::PlantStatus::ok);
  EXPECT_NEAR(r.arm.lastGoal()[0], 6.0 * 0.01, 1e-12);  // max_speed · Ts towards the goal
  for (int k = 0; k < 60; ++k) ASSERT_EQ(r.arm.step(cmd).status, rl::sim::PlantStatus::ok);
  EXPECT_NEAR(r.arm.lastGoal()[0], 2.5, 1e-12);  // clamped to the limit, never beyond
  EXPECT_EQ(countEvents(r.arm, EventKind::saturation), 0);  // the episode is still open
  cmd[0] = 2.45;  // inside the limits, within the speed limit: no saturation
  ASSERT_EQ(r.arm.step(cmd).status, rl::sim::PlantStatus::ok);
  EXPECT_EQ(r.arm.lastGoal()[0], 2.45);
  ASSERT_EQ(countEvents(r.arm, EventKind::saturation), 1);
  ArmEvent ep{};
  for (const auto& e : r.arm.events())
    if (e.kind == EventKind::saturation) ep = e;
  EXPECT_EQ(ep.joint, 0);
  EXPECT_NEAR(ep.t, 0.0, 1e-12);
  EXPECT_NEAR(ep.duration, 0.61, 1e-9);  // 61 steps of 10 ms
  EXPECT_EQ(ep.value, 61);
  EXPECT_EQ(ep.what, saturated::position | saturated::speed);
  const RunStats st = r.arm.stats();
  EXPECT_EQ(st.steps, 62);
  EXPECT_EQ(st.joints[0].saturated, 61);
  EXPECT_EQ(st.joints[0].positionClamped, 61);  // 2.6 commanded every step
  EXPECT_EQ(st.joints[0].speedLimited, 41);     // 0.06 rad a step until 2.46, then 0.04 to the limit
  EXPECT_EQ(st.joints[1].saturated, 0);
  // A non-finite command keeps the goal and is counted.
  cmd[1] = std::nan("");
  ASSERT_EQ(r.arm.step(cmd).status, rl::sim::PlantStatus::ok);
  EXPECT_EQ(countEvents(r.arm, EventKind::command_refused_invalid), 1);
  EXPECT_EQ(r.arm.stats().joints[1].invalid, 1);
}

// Issue 10.2: τ is clipped to the torque limit before (5.4), so a wound-up
// controller asks for goals within k_p⁻¹ τ_max of q, never 15 rad away.
TEST(ArmSafety, TorqueIsClippedBeforeTheConverter) {
  ArmPlantOptions o;
  o.controlPeriod = 0.005;
  ArmRig r({}, ArmConfig::coolArm(), o);
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  Vec tau = Vec::Constant(3, 361.0);  // what absmc_pid asked for in the report
  ASSERT_EQ(r.arm.step(tau).status, rl::sim::PlantStatus::ok);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.arm.lastGoal()[i] - 0.0, 3.6 / 23.0, 2 * units::kRadPerTick) << i;
    EXPECT_NEAR(r.arm.appliedTorque()[i], 3.6, 0.1) << i;
  }
  EXPECT_EQ(r.arm.stats().joints[0].torqueClipped, 1);
  // The arm moves (it was refused and frozen before).
  for (int k = 0; k < 100; ++k) r.arm.step(tau);
  EXPECT_GT(r.arm.q().minCoeff(), 0.3);
}

TEST(ArmSafety, OverloadAndOverheatingStopAndTorqueOff) {
  for (std::uint8_t bit : {proto::err::overload, proto::err::overheating}) {
    ArmRig r({}, ArmConfig::coolArm(), positionMode(0.01));
    r.arm.reset(Vec::Zero(3), Vec::Zero(3));
    ASSERT_EQ(r.arm.step(Vec::Zero(3)).status, rl::sim::PlantStatus::ok);
    r.emu.forceErrorBits(2, bit);
    auto res = r.arm.step(Vec::Zero(3));
    EXPECT_EQ(res.status, rl::sim::PlantStatus::fault);
    for (std::uint8_t id : {1, 2, 3}) EXPECT_FALSE(r.torqueOn(id));
    EXPECT_EQ(countEvents(r.arm, EventKind::shutdown_overload), 1);
    EXPECT_EQ(r.arm.step(Vec::Zero(3)).status, rl::sim::PlantStatus::fault);
  }
}

TEST(ArmSafety, OtherErrorBitsAreLoggedNotFatal) {
  for (std::uint8_t bit : {proto::err::input_voltage, proto::err::angle_limit, proto::err::range,
                           proto::err::checksum, proto::err::instruction}) {
    ArmRig r({}, ArmConfig::coolArm(), positionMode(0.01));
    r.arm.reset(Vec::Zero(3), Vec::Zero(3));
    r.emu.forceErrorBits(1, bit);
    EXPECT_EQ(r.arm.step(Vec::Zero(3)).status, rl::sim::PlantStatus::ok);
    EXPECT_EQ(r.arm.health().errorBits[0], bit);
    EXPECT_EQ(countEvents(r.arm, EventKind::servo_error), 1);
  }
}

TEST(ArmSafety, CommunicationTimeoutStopsTheRun) {
  ArmRig r({}, ArmConfig::coolArm(), positionMode(0.01));
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  ASSERT_EQ(r.arm.step(Vec::Zero(3)).status, rl::sim::PlantStatus::ok);
  r.emu.faults().dropReply = 1.0;  // the bus goes silent
  int k = 0;
  rl::sim::PlantStepResult res;
  for (; k < 100; ++k) {
    res = r.arm.step(Vec::Zero(3));
    if (res.status != rl::sim::PlantStatus::ok) break;
  }
  EXPECT_EQ(res.status, rl::sim::PlantStatus::fault);
  EXPECT_LE(k, 12);  // 0.1 s at 10 ms (+ the retries' timeouts)
  for (std::uint8_t id : {1, 2, 3}) EXPECT_FALSE(r.torqueOn(id));  // the broadcast got through
}

// An overrun episode says why: a cycle that started late (the driver woken
// after the sampling instant) or one whose bus time passed the period; too
// many make the run degraded.
TEST(ArmOverruns, ALateWakeUpIsOneOverrunThatSaysItStartedLate) {
  ArmRig r({}, ArmConfig::coolArm(), positionMode(0.005));
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  r.pacer.lateAt = 100;
  r.pacer.lateBy = 0.002;  // 2 ms late: more than 0.2·Ts
  for (int k = 0; k < 300; ++k) ASSERT_EQ(r.arm.step(Vec::Zero(3)).status, rl::sim::PlantStatus::ok);
  r.arm.finishRun();
  EXPECT_EQ(r.arm.stats().overruns, 1);
  std::vector<ArmEvent> overruns;
  for (const auto& e : r.arm.events())
    if (e.kind == EventKind::overrun) overruns.push_back(e);
  ASSERT_EQ(overruns.size(), 1u);
  EXPECT_EQ(overruns[0].value, 1.0) << "one cycle";
  EXPECT_EQ(overruns[0].what, overran::late_start);
  EXPECT_EQ(toJson(overruns[0], nullptr).value("what", ""), "started late");
  EXPECT_STREQ(toPlantEvent(overruns[0]).detail, "started late");
  EXPECT_FALSE(verdictOf(r.arm.stats(), ArmConfig::coolArm()).degraded);
}

TEST(ArmOverruns, ABusSlowerThanThePeriodOverrunsAndTheRunIsDegraded) {
  // 0.5 ms: less than one bus cycle of three servos at 1 Mbps.
  ArmRig r({}, ArmConfig::coolArm(), positionMode(0.0005));
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  for (int k = 0; k < 100; ++k) ASSERT_EQ(r.arm.step(Vec::Zero(3)).status, rl::sim::PlantStatus::ok);
  r.arm.finishRun();
  EXPECT_GE(r.arm.stats().overruns, 99);
  bool longCycle = false;
  for (const auto& e : r.arm.events())
    if (e.kind == EventKind::overrun) longCycle = longCycle || (e.what & overran::long_cycle);
  EXPECT_TRUE(longCycle);
  const auto v = verdictOf(r.arm.stats(), ArmConfig::coolArm());
  EXPECT_TRUE(v.degraded);
  EXPECT_NE(v.reason.find("cycles overran their period"), std::string::npos) << v.reason;
}

TEST(ArmSafety, EmergencyStop) {
  ArmRig r({}, ArmConfig::coolArm(), positionMode(0.01));
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  r.arm.emergencyStop();
  for (std::uint8_t id : {1, 2, 3}) EXPECT_FALSE(r.torqueOn(id));
  EXPECT_EQ(r.arm.step(Vec::Zero(3)).status, rl::sim::PlantStatus::fault);
}

TEST(SafetySupervisor, DisconnectHoldThenTorqueOffDeadlines) {
  SafetySupervisor s({0.1, 2.0});
  EXPECT_EQ(s.poll(0.0), SafetyAction::none);
  s.clientDisconnected(10.0);
  EXPECT_EQ(s.poll(10.01), SafetyAction::hold);  // first poll after the disconnect
  EXPECT_TRUE(s.holding());
  EXPECT_EQ(s.poll(11.0), SafetyAction::none);
  EXPECT_EQ(s.poll(11.999), SafetyAction::none);
  EXPECT_EQ(s.poll(12.0), SafetyAction::torque_off);
  EXPECT_TRUE(s.torquedOff());
  EXPECT_EQ(s.poll(13.0), SafetyAction::none);
  s.clientReconnected(13.0);  // too late: stays off
  EXPECT_EQ(s.poll(13.1), SafetyAction::none);
}

TEST(SafetySupervisor, ReconnectInTimeResumes) {
  SafetySupervisor s({0.1, 2.0});
  s.clientDisconnected(0.0);
  EXPECT_EQ(s.poll(0.05), SafetyAction::hold);
  s.clientReconnected(1.5);
  EXPECT_EQ(s.poll(1.51), SafetyAction::resume);
  EXPECT_EQ(s.poll(5.0), SafetyAction::none);
  EXPECT_FALSE(s.torquedOff());
}

TEST(ArmSafety, DisconnectHoldsThenTorquesOffOnTheVirtualClock) {
  ArmRig r({}, ArmConfig::coolArm(), positionMode(0.01));
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  Vec cmd = Vec::Constant(3, 0.0);
  for (int k = 0; k < 20; ++k) {
    cmd.setConstant(0.04 * (k + 1));
    r.arm.step(cmd);
  }
  r.arm.clientDisconnected();
  r.arm.serviceSafety();  // a run is stepping: its next step holds
  const Vec held = r.arm.q();
  cmd.setConstant(0.9);
  ASSERT_EQ(r.arm.step(cmd).status, rl::sim::PlantStatus::ok);
  EXPECT_TRUE(r.arm.holding());
  // Holding: the goals are the last reading, whatever is commanded.
  EXPECT_EQ(r.arm.lastGoal(), held);
  ASSERT_EQ(r.arm.step(cmd).status, rl::sim::PlantStatus::ok);
  EXPECT_EQ(r.arm.lastGoal(), held);
  r.wire.wait(1.0);
  r.arm.serviceSafety();
  EXPECT_TRUE(r.torqueOn(1));
  r.wire.wait(1.0);
  r.arm.serviceSafety();
  for (std::uint8_t id : {1, 2, 3}) EXPECT_FALSE(r.torqueOn(id));
  EXPECT_EQ(r.arm.step(cmd).status, rl::sim::PlantStatus::fault);
}

TEST(ArmSafety, ReconnectBeforeTheDeadlineResumes) {
  ArmRig r({}, ArmConfig::coolArm(), positionMode(0.01));
  r.arm.reset(Vec::Zero(3), Vec::Zero(3));
  r.arm.clientDisconnected();
  r.arm.serviceSafety();  // no run stepping: the watchdog holds itself
  EXPECT_TRUE(r.arm.holding());
  r.wire.wait(1.0);
  r.arm.clientReconnected();
  r.arm.serviceSafety();
  EXPECT_FALSE(r.arm.holding());
  r.wire.wait(2.0);
  r.arm.serviceSafety();
  EXPECT_TRUE(r.torqueOn(1));
  Vec cmd = Vec::Constant(3, 0.03);
  ASSERT_EQ(r.arm.step(cmd).status, rl::sim::PlantStatus::ok);
  EXPECT_EQ(r.arm.lastGoal()[0], 0.03);
}
