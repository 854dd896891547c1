// Issue 10, finding 4: the driver process brings the arm to a safe state
// when the process that holds the lease dies by any signal. A forked child
// plays labd: it starts the driver (`labctl hw driver`), leases the arm, moves
// it and steps it; the test kills the child with SIGKILL, SIGSEGV or SIGABRT
// and watches the emulated servos until every TORQUE_ENABLE reads 0.
//
// ROBUSTLAB_KILL_TRIALS sets the trials per signal (CI: 3; the issue's
// "10 of 10" is scripts/hw_kill_trials.sh).
#include "robustlab/hardware/driver.hpp"
#include "robustlab/hardware/emulator.hpp"
#include "robustlab/hardware/port_lock.hpp"

#include <gtest/gtest.h>

#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <thread>

using namespace rl::hw;
using rl::sim::Vec;
using namespace std::chrono_literals;

namespace {

DriverOptions driverOptions() {
  DriverOptions o;
  o.executable = LABCTL_PATH;
  o.args = {"hw", "driver"};
  o.latencyMarginMs = 30;  // generous: the machine is shared
  o.retries = 3;
  return o;
}

ArmConfig testArm() {
  auto c = ArmConfig::coolArm();
  c.commTimeout = 0.5;
  return c;
}

int trials() {
  const char* v = std::getenv("ROBUSTLAB_KILL_TRIALS");
  const int n = v ? std::atoi(v) : 3;
  return n > 0 ? n : 3;
}

int torqueOnCount(PtyEmulator& emu) {
  int n = 0;
  emu.withCore([&](ServoBusEmulator& e) {
    for (std::uint8_t id : {1, 2, 3}) n += e.reg8(id, addr::torque_enable) != 0;
  });
  return n;
}

struct TrialResult {
  bool ready = false;
  bool torqueWasOn = false;
  double torqueOffAfter = -1;  // s from the kill until every servo read torque off (−1: never)
  double portFreeAfter = -1;   // s until the driver released the port
};

TrialResult killTrial(int sig) {
  TrialResult res;
  char tmpl[] = "/tmp/robustlab-kill-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string link = dir + "/arm";
  PtyEmulator emu(EmulatorConfig{}, link);
  emu.start();
  int ready[2];
  if (pipe(ready) != 0) return res;
  const pid_t child = fork();
  if (child == 0) {
    // "labd": no core files from the signals below.
    struct rlimit none {0, 0};
    setrlimit(RLIMIT_CORE, &none);
    close(ready[0]);
    try {
      DriverHardwareBackend hw(link, testArm(), driverOptions());
      auto plant = hw.lease("trial", rl::sim::CommandKind::position, 0.01);
      plant->reset(Vec::Zero(3), Vec::Zero(3));
      Vec cmd = Vec::Zero(3);
      for (long k = 0;; ++k) {
        cmd.setConstant(0.2 * std::sin(0.02 * static_cast<double>(k)));
        plant->step(cmd);
        if (k == 10) [[maybe_unused]] auto w = write(ready[1], "r", 1);
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "trial child: %s\n", e.what());
    }
    _exit(3);
  }
  close(ready[1]);
  struct pollfd p {ready[0], POLLIN, 0};
  char c = 0;
  res.ready = poll(&p, 1, 30000) == 1 && read(ready[0], &c, 1) == 1;
  close(ready[0]);
  if (res.ready) {
    std::this_thread::sleep_for(200ms);
    res.torqueWasOn = torqueOnCount(emu) == 3;
    const auto t0 = std::chrono::steady_clock::now();
    ::kill(child, sig);
    waitpid(child, nullptr, 0);
    auto since = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    while (since() < 10.0) {
      if (res.torqueOffAfter < 0 && torqueOnCount(emu) == 0) res.torqueOffAfter = since();
      if (res.portFreeAfter < 0 && !PortLock::owner(link).has_value()) res.portFreeAfter = since();
      if (res.torqueOffAfter >= 0 && res.portFreeAfter >= 0) break;
      std::this_thread::sleep_for(2ms);
    }
  } else {
    ::kill(child, SIGKILL);
    waitpid(child, nullptr, 0);
  }
  std::filesystem::remove_all(dir);
  return res;
}

void killTrials(int sig, const char* name) {
  const int n = trials();
  int ok = 0;
  double worst = 0;
  for (int k = 0; k < n; ++k) {
    SCOPED_TRACE(std::string(name) + " trial " + std::to_string(k + 1));
    const TrialResult r = killTrial(sig);
    ASSERT_TRUE(r.ready) << "the child never ran the arm";
    EXPECT_TRUE(r.torqueWasOn);
    EXPECT_GE(r.torqueOffAfter, 0.0) << "torque stayed on after " << name;
    EXPECT_LE(r.torqueOffAfter, 2.0) << "torque off took " << r.torqueOffAfter << " s";
    EXPECT_GE(r.portFreeAfter, 0.0) << "the driver did not exit";
    if (r.torqueOffAfter >= 0 && r.torqueOffAfter <= 2.0) ++ok;
    worst = std::max(worst, r.torqueOffAfter);
  }
  std::printf("%s: torque confirmed off in %d of %d trials, slowest %.3f s after the signal\n", name, ok, n, worst);
}

}  // namespace

TEST(DriverProcess, SigkillOfTheLeaseHolderTorquesOff) { killTrials(SIGKILL, "SIGKILL"); }
TEST(DriverProcess, SigsegvOfTheLeaseHolderTorquesOff) { killTrials(SIGSEGV, "SIGSEGV"); }
TEST(DriverProcess, SigabrtOfTheLeaseHolderTorquesOff) { killTrials(SIGABRT, "SIGABRT"); }

// The client side: lease, move, run, estop, release through the driver, and
// a driver that dies mid-run ends the run (and is restarted for the next).
TEST(DriverProcess, RunsThroughTheDriverAndSurvivesItsDeath) {
  char tmpl[] = "/tmp/robustlab-driver-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string link = dir + "/arm";
  PtyEmulator emu(EmulatorConfig{}, link);
  emu.start();
  DriverHardwareBackend hw(link, testArm(), driverOptions());
  const auto s = hw.status();
  EXPECT_EQ(s["state"], "ready") << s.dump();
  EXPECT_TRUE(s["torque_off"].get<bool>());
  EXPECT_EQ(s["driver"]["pid"].get<int>(), hw.driverPid());
  {
    auto plant = hw.lease("r1", rl::sim::CommandKind::position, 0.01);
    EXPECT_TRUE(hw.busy());
    EXPECT_THROW(hw.lease("r2", rl::sim::CommandKind::position, 0.01), HardwareBusy);
    plant->reset(Vec::Zero(3), Vec::Zero(3));
    for (int k = 0; k < 30; ++k) ASSERT_EQ(plant->step(Vec::Constant(3, 0.005 * k)).status, rl::sim::PlantStatus::ok);
    EXPECT_NEAR(plant->q()[0], 0.15, 0.05);
    std::array<rl::sim::PlantEvent, 16> ev{};
    std::size_t n = 0, got = 0;
    while ((n = plant->pollEvents(ev)) > 0) got += n;
    EXPECT_GE(got, 2u);  // approach started and done
    hw.emergencyStop("test");
    const auto r = plant->step(Vec::Zero(3));
    EXPECT_EQ(r.status, rl::sim::PlantStatus::fault);
    EXPECT_STREQ(r.cause, "emergency stop: torque off");
    plant->finishRun();
    EXPECT_TRUE(plant->estopped());
    EXPECT_EQ(plant->stats().steps, 30);
  }
  EXPECT_FALSE(hw.busy());
  EXPECT_EQ(torqueOnCount(emu), 0);
  // The driver dies (SIGKILL: the one case software cannot cover) mid-run.
  {
    auto plant = hw.lease("r3", rl::sim::CommandKind::position, 0.01);
    plant->reset(Vec::Zero(3), Vec::Zero(3));
    ASSERT_EQ(plant->step(Vec::Zero(3)).status, rl::sim::PlantStatus::ok);
    const pid_t old = hw.driverPid();
    ::kill(old, SIGKILL);
    rl::sim::PlantStepResult r;
    for (int k = 0; k < 100 && r.status == rl::sim::PlantStatus::ok; ++k) r = plant->step(Vec::Zero(3));
    EXPECT_EQ(r.status, rl::sim::PlantStatus::fault);
    EXPECT_NE(std::string(r.cause).find("driver"), std::string::npos) << r.cause;
    EXPECT_EQ(hw.status()["state"], "driver_down");
    EXPECT_FALSE(hw.status()["torque_off"].get<bool>());  // nobody can know
    EXPECT_EQ(torqueOnCount(emu), 3);  // and indeed: RX servos have no watchdog (power-cut e-stop)
  }
  // A new driver is started for the next run (after its back-off) and torques off first.
  bool ready = false;
  for (int k = 0; k < 300 && !ready; ++k) {
    ready = hw.status()["state"] == "ready";
    if (!ready) std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(ready) << hw.status().dump();
  EXPECT_EQ(torqueOnCount(emu), 0);
  std::filesystem::remove_all(dir);
}
