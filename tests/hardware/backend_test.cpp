// The server-facing hardware backend over the pty emulator: one run owns the
// arm at a time, emergency stop, status JSON with the bus health.
#include "robustlab/hardware/local_backend.hpp"
#include "robustlab/hardware/emulator.hpp"

#include <gtest/gtest.h>

using namespace rl::hw;
using rl::sim::Vec;

namespace {
// Generous margins: the emulator thread shares a possibly loaded machine.
LocalBackendOptions testBus() {
  LocalBackendOptions o;
  o.bus.latencyMargin = std::chrono::milliseconds(30);
  o.bus.retries = 3;
  return o;
}
ArmConfig testArm() {
  auto c = ArmConfig::coolArm();
  c.commTimeout = 0.5;
  return c;
}
}  // namespace

TEST(HardwareBackend, OneRunOwnsTheArmAtATime) {
  EmulatorConfig c;
  c.torqueEnabled = true;
  PtyEmulator emu(c);
  emu.start();
  LocalHardwareBackend hw(emu.path(), testArm(), testBus());
  emu.withCore([](ServoBusEmulator& e) { EXPECT_EQ(e.reg8(1, addr::torque_enable), 0); });  // start-up
  EXPECT_FALSE(hw.busy());
  {
    auto plant = hw.lease("run-1", rl::sim::CommandKind::position, 0.01);
    EXPECT_TRUE(hw.busy());
    EXPECT_EQ(hw.owner(), "run-1");
    try {
      hw.lease("run-2", rl::sim::CommandKind::position, 0.01);
      FAIL() << "a second lease must be refused";
    } catch (const HardwareBusy& e) {
      EXPECT_NE(std::string(e.what()).find("run-1"), std::string::npos);
    }
    plant->reset(Vec::Zero(3), Vec::Zero(3));
    for (int k = 0; k < 20; ++k) ASSERT_EQ(plant->step(Vec::Constant(3, 0.002 * k)).status, rl::sim::PlantStatus::ok);
    const auto s = hw.status();
    EXPECT_EQ(s["backend"], "hardware");
    EXPECT_EQ(s["owner"], "run-1");
    EXPECT_EQ(s["health"]["cycles"], 20);
    EXPECT_GT(s["health"]["mean_cycle_ms"].get<double>(), 0.0);
    EXPECT_FALSE(s["torque_off"].get<bool>());
  }
  EXPECT_FALSE(hw.busy());
  emu.withCore([](ServoBusEmulator& e) { EXPECT_EQ(e.reg8(2, addr::torque_enable), 0); });
  EXPECT_EQ(hw.status()["health"]["cycles"], 20);  // the last run's health stays visible
  auto again = hw.lease("run-3", rl::sim::CommandKind::torque, 0.01);
  EXPECT_EQ(hw.owner(), "run-3");
}

TEST(HardwareBackend, EmergencyStopTorquesOffTheRunningArm) {
  EmulatorConfig c;
  PtyEmulator emu(c);
  emu.start();
  LocalHardwareBackend hw(emu.path(), testArm(), testBus());
  auto plant = hw.lease("run", rl::sim::CommandKind::position, 0.01);
  plant->reset(Vec::Zero(3), Vec::Zero(3));
  ASSERT_EQ(plant->step(Vec::Zero(3)).status, rl::sim::PlantStatus::ok);
  hw.emergencyStop("test");
  emu.withCore([](ServoBusEmulator& e) {
    for (std::uint8_t id : {1, 2, 3}) EXPECT_EQ(e.reg8(id, addr::torque_enable), 0);
  });
  const auto r = plant->step(Vec::Zero(3));
  EXPECT_EQ(r.status, rl::sim::PlantStatus::fault);
  const auto s = hw.status();
  EXPECT_TRUE(s["torque_off"].get<bool>());
  bool seen = false;
  for (const auto& e : s["events"]) seen = seen || e["kind"] == "emergency_stop";
  EXPECT_TRUE(seen);
}

TEST(HardwareBackend, BadPortIsAClearError) {
  try {
    LocalHardwareBackend hw("/nonexistent/ttyUSB9", ArmConfig::coolArm());
    FAIL();
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ttyUSB9"), std::string::npos);
  }
}
