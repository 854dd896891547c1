// Whole sessions between the real driver (termios SerialPort, Bus, ArmPlant)
// and the emulator over a pseudo-terminal, in real time: scan across baud
// rates, reads, sync writes, closed loops, and the safety deadlines.
#include "robustlab/hardware/arm.hpp"
#include "robustlab/hardware/emulator.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <functional>
#include <thread>

using namespace rl::hw;
using rl::sim::Vec;
using namespace std::chrono_literals;

namespace {
// Generous margins: the emulator thread shares a possibly loaded machine.
BusConfig testBusConfig() {
  BusConfig bc;
  bc.latencyMargin = 30ms;
  bc.retries = 3;
  return bc;
}
ArmConfig testArm() {
  auto c = ArmConfig::coolArm();
  c.commTimeout = 0.5;
  return c;
}
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
}  // namespace

TEST(PtySession, SymlinkAndScanAcrossBaudRates) {
  const std::string link = "/tmp/robustlab_test_pty_" + std::to_string(::getpid());
  EmulatorConfig c;
  c.ids = {1, 2, 3};
  c.baudValue = 1;  // 1 Mbps
  PtyEmulator emu(c, link);
  emu.start();
  char target[256] = {};
  ASSERT_GT(readlink(link.c_str(), target, sizeof target - 1), 0);
  EXPECT_EQ(std::string(target), emu.slavePath());
  EmulatorConfig c2;  // a second bus at the factory rate 57,600
  c2.ids = {7};
  c2.baudValue = 34;
  c2.model = ServoModel::rx64;
  PtyEmulator emu2(c2);
  emu2.start();

  SerialPort port(link, 1'000'000);
  Bus bus(port, testBusConfig());
  const auto found = bus.scan({1'000'000, units::baudFromValue(34)}, 0, 10, 20ms);
  ASSERT_EQ(found.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(found[i].id, i + 1);
    EXPECT_EQ(found[i].modelNumber, 28);
    EXPECT_EQ(found[i].baud, 1'000'000);
  }
  EXPECT_EQ(port.baud(), 1'000'000);  // restored

  SerialPort port2(emu2.path(), 1'000'000);
  Bus bus2(port2);
  const auto found2 = bus2.scan({1'000'000, units::baudFromValue(34)}, 0, 10, 20ms);
  ASSERT_EQ(found2.size(), 1u);
  EXPECT_EQ(found2[0].id, 7);
  EXPECT_EQ(found2[0].modelNumber, 64);
  EXPECT_EQ(found2[0].baudValue, 34);
}

TEST(PtySession, ReadsAndSyncWrites) {
  EmulatorConfig c;
  PtyEmulator emu(c);
  emu.start();
  SerialPort port(emu.path(), 1'000'000);
  Bus bus(port, testBusConfig());
  std::uint8_t t = 0;
  ASSERT_TRUE(bus.read8(1, addr::present_temperature, t).ok());
  EXPECT_EQ(t, 30);
  const std::uint8_t ids[3] = {1, 2, 3};
  for (auto id : ids) ASSERT_TRUE(bus.write8(id, addr::torque_enable, 1).ok());
  const std::uint8_t goals[6] = {0x64, 0x02, 0x9C, 0x01, 0x00, 0x02};  // 612, 412, 512
  ASSERT_TRUE(bus.syncWrite(addr::goal_position, 2, ids, goals).ok());
  std::this_thread::sleep_for(600ms);
  const int expect[3] = {612, 412, 512};
  for (int i = 0; i < 3; ++i) {
    std::uint16_t p = 0;
    ASSERT_TRUE(bus.read16(ids[i], addr::present_position, p).ok());
    EXPECT_NEAR(p, expect[i], 2);
  }
  EXPECT_LE(bus.stats().failures, 1u);  // OS scheduling on a loaded machine
}

namespace {
// A bus with bad checksums, garbage before replies and dropped replies.
EmulatorConfig faultyBus() {
  EmulatorConfig c;
  c.faults.badChecksum = 0.2;
  c.faults.garbageBefore = 0.2;
  c.faults.dropReply = 0.05;
  c.faults.seed = 5;
  return c;
}

// 300 position reads over it: none may be wrong, retries must recover nearly all.
void expectFaultsRecovered(Bus& bus) {
  int ok = 0, wrong = 0;
  for (int k = 0; k < 300; ++k) {
    std::uint16_t p = 0;
    if (bus.read16(static_cast<std::uint8_t>(1 + k % 3), addr::present_position, p).ok()) {
      ++ok;
      if (p != 512) ++wrong;
    }
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(ok, 280);  // retries recover
  EXPECT_GT(bus.stats().checksumErrors, 10u);
}
}  // namespace

TEST(PtySession, FaultInjectionOverThePty) {
  PtyEmulator emu(faultyBus());
  emu.start();
  SerialPort port(emu.path(), 1'000'000);
  BusConfig bc;
  bc.latencyMargin = 3ms;
  Bus bus(port, bc);
  expectFaultsRecovered(bus);
}

// Low-latency waiting (BusConfig::spinWait, what labd uses at 1 Mbps): asleep through most of an
// exchange, watching the line near its expected end. Replies read the same through faults and
// retries, and a servo that does not answer still times out at the deadline, not at the busy window's end.
TEST(PtySession, LowLatencyWaitingReadsTheSameAndStillTimesOut) {
  EXPECT_EQ(defaultSpinWait(1'000'000), 60us);
  EXPECT_EQ(defaultSpinWait(57'600), 0us);
  PtyEmulator emu(faultyBus());
  emu.start();
  SerialPort port(emu.path(), 1'000'000);
  BusConfig bc;
  bc.latencyMargin = 3ms;
  bc.spinWait = defaultSpinWait(1'000'000);
  Bus bus(port, bc);
  expectFaultsRecovered(bus);
  bus.config().retries = 0;
  const auto t0 = Clock::now();
  std::uint16_t p = 0;
  EXPECT_EQ(bus.read16(9, addr::present_position, p).status, BusStatus::timeout);
  EXPECT_GE(secondsSince(t0), 0.003);  // the 3 ms margin, not the 240 µs busy window
}

TEST(PtySession, ClosedLoopDirectPositionThroughTheDriver) {
  EmulatorConfig c;
  PtyEmulator emu(c);
  emu.start();
  SerialPort port(emu.path(), 1'000'000);
  Bus bus(port, testBusConfig());
  ArmPlantOptions o;
  o.command = rl::sim::CommandKind::position;
  o.controlPeriod = 0.01;
  ArmPlant arm(bus, testArm(), o);
  arm.reset(Vec::Zero(3), Vec::Zero(3));
  Vec cmd(3);
  double maxErr = 0;
  for (int k = 0; k < 200; ++k) {  // 2 s
    const double t = (k + 1) * 0.01;
    cmd << 0.4 * std::sin(2 * t), -0.3 * std::sin(2 * t), 0.3 * std::sin(t);
    const auto r = arm.step(cmd);
    ASSERT_EQ(r.status, rl::sim::PlantStatus::ok) << r.cause;
    if (k > 30) maxErr = std::max(maxErr, (arm.q() - cmd).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(maxErr, 0.08);
  const auto h = arm.health();
  EXPECT_LE(h.bus.failures, h.bus.transactions / 100);  // OS scheduling on a loaded machine
  EXPECT_GT(h.cycles, 190);  // the cycle time itself is bench_hardware's business (docs/benchmarks.md)
  arm.stop();
  emu.withCore([](ServoBusEmulator& e) {
    for (std::uint8_t id : {1, 2, 3}) EXPECT_EQ(e.reg8(id, addr::torque_enable), 0);
  });
}

TEST(PtySession, ClosedLoopTorqueThroughTheConverter) {
  EmulatorConfig c;
  PtyEmulator emu(c);
  emu.start();
  SerialPort port(emu.path(), 1'000'000);
  Bus bus(port, testBusConfig());
  ArmPlantOptions o;
  o.command = rl::sim::CommandKind::torque;
  o.controlPeriod = 0.01;
  ArmPlant arm(bus, testArm(), o);
  arm.reset(Vec::Zero(3), Vec::Zero(3));
  Vec target(3), tau(3);
  target << 0.3, -0.3, 0.2;
  for (int k = 0; k < 200; ++k) {
    const double ramp = std::min(1.0, (k + 1) * 0.01 / 1.0);
    tau = 40.0 * (ramp * target - arm.q());
    const auto r = arm.step(tau);
    ASSERT_EQ(r.status, rl::sim::PlantStatus::ok) << r.cause;
  }
  EXPECT_LT((arm.q() - target).cwiseAbs().maxCoeff(), 0.03);
}

TEST(SafetyTiming, StartupTorqueOffOverThePty) {
  EmulatorConfig c;
  c.torqueEnabled = true;
  PtyEmulator emu(c);
  emu.start();
  SerialPort port(emu.path(), 1'000'000);
  Bus bus(port, testBusConfig());
  const auto t0 = Clock::now();
  ArmPlant arm(bus, testArm());
  EXPECT_LT(secondsSince(t0), 0.5);
  emu.withCore([](ServoBusEmulator& e) {
    for (std::uint8_t id : {1, 2, 3}) EXPECT_EQ(e.reg8(id, addr::torque_enable), 0);
  });
}

TEST(SafetyTiming, DisconnectHoldWithin100msTorqueOffWithin2s) {
  EmulatorConfig c;
  PtyEmulator emu(c);
  emu.start();
  SerialPort port(emu.path(), 1'000'000);
  Bus bus(port, testBusConfig());
  ArmPlantOptions o;
  o.command = rl::sim::CommandKind::position;
  o.controlPeriod = 0.01;
  ArmPlant arm(bus, testArm(), o);
  arm.reset(Vec::Zero(3), Vec::Zero(3));
  Watchdog dog(arm);
  std::atomic<bool> running{true};
  // The run keeps commanding a motion (0.8 rad/s) while the client is gone.
  std::thread run([&] {
    Vec cmd(3);
    for (int k = 0; running.load() && k < 1000; ++k) {
      cmd.setConstant(std::min(2.0, 0.008 * (k + 1)));
      if (arm.step(cmd).status != rl::sim::PlantStatus::ok) break;
    }
  });
  std::this_thread::sleep_for(500ms);
  auto goalsMatchPresent = [&] {
    bool match = true;
    std::uint16_t g1 = 0;
    emu.withCore([&](ServoBusEmulator& e) {
      g1 = e.reg16(1, addr::goal_position);
      for (std::uint8_t id : {1, 2, 3})
        match = match && std::abs(e.reg16(id, addr::goal_position) - e.reg16(id, addr::present_position)) <= 3;
    });
    return std::make_pair(match, g1);
  };
  auto torqueOff = [&] {
    bool off = true;
    emu.withCore([&](ServoBusEmulator& e) {
      for (std::uint8_t id : {1, 2, 3}) off = off && e.reg8(id, addr::torque_enable) == 0;
    });
    return off;
  };
  const auto t0 = Clock::now();
  arm.clientDisconnected();
  // Hold: the goal stops advancing and equals the present position.
  double tHold = -1;
  std::uint16_t lastGoal = 0;
  int stable = 0;
  while (secondsSince(t0) < 1.0) {
    const auto [match, g] = goalsMatchPresent();
    stable = (g == lastGoal && match) ? stable + 1 : 0;
    lastGoal = g;
    if (arm.holding() && tHold < 0) tHold = secondsSince(t0);
    if (stable >= 5) break;
    std::this_thread::sleep_for(2ms);
  }
  const double tHoldSeen = tHold;
  const int stableSeen = stable;
  // Torque off after 2 s (not before 1.9 s; at most 2.2 s).
  double tOff = -1;
  while (secondsSince(t0) < 3.0) {
    if (torqueOff()) {
      tOff = secondsSince(t0);
      break;
    }
    std::this_thread::sleep_for(5ms);
  }
  running.store(false);
  run.join();
  ASSERT_GE(tHoldSeen, 0.0) << "never held";
  EXPECT_LE(tHoldSeen, 0.1);
  EXPECT_GE(stableSeen, 5);
  ASSERT_GE(tOff, 0.0) << "never torqued off";
  EXPECT_GE(tOff, 1.9);
  EXPECT_LE(tOff, 2.2);
}

TEST(SafetyTiming, ReconnectWithin2sKeepsTorqueOn) {
  EmulatorConfig c;
  PtyEmulator emu(c);
  emu.start();
  SerialPort port(emu.path(), 1'000'000);
  Bus bus(port, testBusConfig());
  ArmPlant arm(bus, testArm());
  arm.reset(Vec::Zero(3), Vec::Zero(3));
  Watchdog dog(arm);
  arm.clientDisconnected();
  std::this_thread::sleep_for(300ms);
  EXPECT_TRUE(arm.holding());
  arm.clientReconnected();
  std::this_thread::sleep_for(2200ms);
  EXPECT_FALSE(arm.holding());
  EXPECT_FALSE(arm.torqueIsOff());
  emu.withCore([](ServoBusEmulator& e) { EXPECT_EQ(e.reg8(1, addr::torque_enable), 1); });
}

namespace {
// Forks a driver process that switches torque on and then dies by `how`;
// returns whether every servo ended with torque off.
bool torqueOffAfterChildDies(const std::function<void()>& how) {
  EmulatorConfig c;
  PtyEmulator emu(c);
  emu.start();
  const std::string path = emu.path();
  const pid_t pid = ::fork();
  if (pid == 0) {
    try {
      SerialPort port(path, 1'000'000);
      Bus bus(port, testBusConfig());
      ArmPlant arm(bus, testArm());
      installSignalTorqueOff();
      arm.reset(Vec::Zero(3), Vec::Zero(3));  // torque on
      how();
    } catch (...) {
    }
    ::_exit(3);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::this_thread::sleep_for(50ms);  // let the emulator handle the last bytes
  bool off = true;
  emu.withCore([&](ServoBusEmulator& e) {
    for (std::uint8_t id : {1, 2, 3}) off = off && e.reg8(id, addr::torque_enable) == 0;
  });
  return off;
}
}  // namespace

TEST(SafetyTiming, SignalsTorqueOff) {
  EXPECT_TRUE(torqueOffAfterChildDies([] { std::raise(SIGTERM); }));
  EXPECT_TRUE(torqueOffAfterChildDies([] { std::raise(SIGINT); }));
}

TEST(SafetyTiming, ExitWithoutDestructorsTorquesOff) {
  // std::exit skips the destructors of automatic objects: the atexit handler
  // still switches torque off.
  EXPECT_TRUE(torqueOffAfterChildDies([] { std::exit(0); }));
}

TEST(SafetyTiming, SigkillCannotBeCaughtSoTorqueStaysOn) {
  // The check can fail: SIGKILL cannot be caught, so torque stays on (the RX
  // servos have no watchdog, SPEC 6) — which is why start-up torques off.
  EXPECT_FALSE(torqueOffAfterChildDies([] { std::raise(SIGKILL); }));
}
