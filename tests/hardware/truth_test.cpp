// Issue 10, finding 1: the state the backend reports is read back from the
// servos, the port is exclusive, and an unplugged adapter is noticed and
// reconnected — over a pseudo-terminal against the emulator, in real time.
#include "robustlab/hardware/local_backend.hpp"
#include "robustlab/hardware/emulator.hpp"
#include "robustlab/hardware/port_lock.hpp"
#include "../support/run_command.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <thread>

using namespace rl::hw;
using rl::sim::Vec;
using namespace std::chrono_literals;

namespace {

LocalBackendOptions testOptions() {
  LocalBackendOptions o;
  o.bus.latencyMargin = 30ms;  // generous: the emulator thread shares a loaded machine
  o.bus.retries = 3;
  o.verifyPeriod = 0.2;
  o.reconnectMin = 0.1;
  o.reconnectMax = 0.5;
  o.serial.owner = "labd (pid " + std::to_string(getpid()) + ")";
  return o;
}

ArmConfig testArm() {
  auto c = ArmConfig::coolArm();
  c.commTimeout = 0.5;
  return c;
}

std::filesystem::path tempDir() {
  char tmpl[] = "/tmp/robustlab-truth-XXXXXX";
  const char* d = mkdtemp(tmpl);
  if (!d) throw std::runtime_error("mkdtemp failed");
  return d;
}

// Polls until pred() or the deadline (generous: the machine is shared).
bool eventually(const std::function<bool()>& pred, std::chrono::milliseconds deadline = 10s) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return pred();
}

bool torqueOn(PtyEmulator& emu, std::uint8_t id) {
  bool on = false;
  emu.withCore([&](ServoBusEmulator& e) { on = e.reg8(id, addr::torque_enable) != 0; });
  return on;
}

// Runs `labctl args…` and returns {exit code, stderr + stdout}.
std::pair<int, std::string> labctl(const std::vector<std::string>& args) {
  return rl::test::runCommand(LABCTL_PATH, args);
}

}  // namespace

// 1a. A servo that acknowledges torque off but keeps its torque: the old code
// said torque_off: true; the read-back says which servo is still on.
TEST(TruthfulState, TorqueOffIsReadBackAndTheUnconfirmedServoIsNamed) {
  EmulatorConfig c;
  c.torqueEnabled = true;          // a host died mid-run
  c.faults.stuckTorqueIds = {2};   // and servo 2 ignores torque off
  c.faults.silentIds = {3};        // and servo 3 does not answer at all
  PtyEmulator emu(c);
  emu.start();
  LocalHardwareBackend hw(emu.path(), testArm(), testOptions());
  const auto s = hw.status();
  EXPECT_FALSE(s["torque_off"].get<bool>()) << s.dump();
  ASSERT_EQ(s["torque"].size(), 3u);
  EXPECT_EQ(s["torque"][0], "off");
  EXPECT_EQ(s["torque"][1], "on");
  EXPECT_EQ(s["torque"][2], "unknown");
  EXPECT_EQ(s["state"], "torque_unconfirmed");
  EXPECT_FALSE(torqueOn(emu, 1));
  EXPECT_TRUE(torqueOn(emu, 2));
  // No run starts on an arm whose torque state is not known to be off.
  try {
    hw.lease("run-1", rl::sim::CommandKind::position, 0.01);
    FAIL() << "the lease must be refused";
  } catch (const HardwareError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("servo ID 2 (joint 4R: still on)"), std::string::npos) << m;
    EXPECT_NE(m.find("servo ID 3 (joint 7R: no answer)"), std::string::npos) << m;
  }
  EXPECT_FALSE(hw.busy());
}

// 1b. Emergency stop during a run reports what the servos read back.
TEST(TruthfulState, EmergencyStopDuringARunIsReadBack) {
  EmulatorConfig c;
  PtyEmulator emu(c);
  emu.start();
  LocalHardwareBackend hw(emu.path(), testArm(), testOptions());
  EXPECT_TRUE(hw.status()["torque_off"].get<bool>());
  EXPECT_EQ(hw.status()["state"], "ready");
  auto plant = hw.lease("run-1", rl::sim::CommandKind::position, 0.01);
  plant->reset(Vec::Zero(3), Vec::Zero(3));
  for (int k = 0; k < 10; ++k) ASSERT_EQ(plant->step(Vec::Constant(3, 0.002 * k)).status, rl::sim::PlantStatus::ok);
  auto s = hw.status();
  EXPECT_FALSE(s["torque_off"].get<bool>());
  EXPECT_EQ(s["torque"][0], "on");
  emu.withCore([](ServoBusEmulator& e) { e.setStuckTorque(1, true); });
  hw.emergencyStop("127.0.0.1 (local user)");
  s = hw.status();
  EXPECT_FALSE(s["torque_off"].get<bool>()) << s.dump();
  EXPECT_EQ(s["torque"][0], "on");
  EXPECT_EQ(s["torque"][1], "off");
  EXPECT_EQ(s["last_estop"]["by"], "127.0.0.1 (local user)");
  bool named = false;
  for (const auto& e : s["events"]) named = named || (e["kind"] == "torque_off_unconfirmed" && e["joint"] == 0);
  EXPECT_TRUE(named) << s["events"].dump();
  EXPECT_EQ(plant->step(Vec::Zero(3)).status, rl::sim::PlantStatus::fault);
  EXPECT_TRUE(plant->estopped());
  emu.withCore([](ServoBusEmulator& e) { e.setStuckTorque(1, false); });
  plant.reset();  // the lease ends: torque off again, read back
  EXPECT_TRUE(eventually([&] { return hw.status()["torque_off"].get<bool>(); }));
}

// 1c. The port is exclusive: a second opener (labctl hw scan included) is
// told who has it, and cannot touch the line rate under a run.
TEST(ExclusivePort, SecondOpenerIsToldWhoHasTheDevice) {
  const auto dir = tempDir();
  EmulatorConfig c;
  PtyEmulator emu(c, (dir / "arm").string());
  emu.start();
  LocalHardwareBackend hw(emu.path(), testArm(), testOptions());
  const std::string who = "labd (pid " + std::to_string(getpid()) + ")";
  try {
    SerialPort second(emu.path(), 57'600);
    FAIL() << "a second open must be refused";
  } catch (const PortInUse& e) {
    EXPECT_NE(std::string(e.what()).find("is in use by " + who), std::string::npos) << e.what();
    EXPECT_EQ(e.pid(), getpid());
  }
  // Through the link or the device itself: the same lock.
  EXPECT_THROW(SerialPort(emu.slavePath(), 57'600), PortInUse);
  const auto owner = PortLock::owner(emu.path());
  ASSERT_TRUE(owner.has_value());
  EXPECT_EQ(owner->label, who);
  // labctl hw scan on the same port: refused, exit 1, names labd and its pid.
  const auto [code, out] = labctl({"hw", "scan", "--port", emu.path(), "--baud", "57600", "--ids", "0-3"});
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("in use by " + who), std::string::npos) << out;
  // The tty is in exclusive mode too (TIOCEXCL; root bypasses it, the lock holds).
  const int fd = ::open(emu.slavePath().c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (fd >= 0) {
    int excl = 0;
    ASSERT_EQ(ioctl(fd, TIOCGEXCL, &excl), 0);
    EXPECT_EQ(excl, 1);
    ::close(fd);
  }
  // And the run still works at its rate.
  auto plant = hw.lease("run-1", rl::sim::CommandKind::position, 0.01);
  plant->reset(Vec::Zero(3), Vec::Zero(3));
  for (int k = 0; k < 5; ++k) EXPECT_EQ(plant->step(Vec::Zero(3)).status, rl::sim::PlantStatus::ok);
  plant.reset();
  std::filesystem::remove_all(dir);
}

TEST(ExclusivePort, ALockLeftByADeadOwnerIsTakenOver) {
  EmulatorConfig c;
  PtyEmulator emu(c);
  emu.start();
  {
    std::ofstream f(PortLock::lockFileFor(emu.path()));
    f << "     99999\nlabd (pid 99999)\n";  // no flock behind it: its owner died
  }
  EXPECT_FALSE(PortLock::owner(emu.path()).has_value());
  SerialPort port(emu.path(), 1'000'000);
  EXPECT_EQ(PortLock::owner(emu.path())->pid, getpid());
}

TEST(ExclusivePort, ScanOfAMissingPortIsBadInput) {
  const auto [code, out] = labctl({"hw", "scan", "--port", "/nonexistent"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("/nonexistent"), std::string::npos) << out;
  EXPECT_NE(out.find("no such device"), std::string::npos) << out;
}

// 1d. An unplugged adapter (the emulator exits mid-run): torque is unknown,
// never "off"; the backend shows disconnected, reconnects when the device is
// back, and verifies torque off before it is ready for a run again.
TEST(Reconnect, UnpluggedAdapterIsDisconnectedThenReconnectedAndReverified) {
  const auto dir = tempDir();
  const std::string link = (dir / "arm").string();
  auto emu = std::make_unique<PtyEmulator>(EmulatorConfig{}, link);
  emu->start();
  LocalHardwareBackend hw(link, testArm(), testOptions());
  {
    auto plant = hw.lease("run-1", rl::sim::CommandKind::position, 0.01);
    plant->reset(Vec::Zero(3), Vec::Zero(3));
    for (int k = 0; k < 5; ++k) ASSERT_EQ(plant->step(Vec::Zero(3)).status, rl::sim::PlantStatus::ok);
    emu.reset();  // unplugged
    rl::sim::PlantStepResult r;
    for (int k = 0; k < 200 && r.status == rl::sim::PlantStatus::ok; ++k) r = plant->step(Vec::Zero(3));
    EXPECT_EQ(r.status, rl::sim::PlantStatus::fault);
    EXPECT_NE(std::string(r.cause).find("NOT confirmed"), std::string::npos) << r.cause;
    const auto s = hw.status();
    EXPECT_FALSE(s["torque_off"].get<bool>()) << s.dump();
    for (const auto& t : s["torque"]) EXPECT_EQ(t, "unknown");
  }
  EXPECT_TRUE(eventually([&] { return hw.status()["state"] == "disconnected"; })) << hw.status().dump();
  auto s = hw.status();
  EXPECT_FALSE(s["torque_off"].get<bool>());
  try {
    hw.lease("run-2", rl::sim::CommandKind::position, 0.01);
    FAIL() << "no lease while disconnected";
  } catch (const HardwareError& e) {
    EXPECT_NE(std::string(e.what()).find("disconnected"), std::string::npos) << e.what();
  }
  // Replugged: the servos come back with torque on (powered all along).
  EmulatorConfig again;
  again.torqueEnabled = true;
  emu = std::make_unique<PtyEmulator>(again, link);
  emu->start();
  EXPECT_TRUE(eventually([&] { return hw.status()["state"] == "ready"; }, 15s)) << hw.status().dump();
  s = hw.status();
  EXPECT_TRUE(s["torque_off"].get<bool>()) << s.dump();
  for (std::uint8_t id : {1, 2, 3}) EXPECT_FALSE(torqueOn(*emu, id));
  auto plant = hw.lease("run-3", rl::sim::CommandKind::position, 0.01);
  plant->reset(Vec::Zero(3), Vec::Zero(3));
  EXPECT_EQ(plant->step(Vec::Zero(3)).status, rl::sim::PlantStatus::ok);
  plant.reset();
  emu.reset();
  std::filesystem::remove_all(dir);
}
