// The thesis's Chapter 5 presets closed-loop through the real driver: each
// compared controller of ch5-cool-absmc and ch5-cool-abftsmc runs in the lab's
// run loop on the arm backend (ArmPlant → termios → pty) against the emulated
// COOL 3-DoF arm on RX-28 servos (100 g payload, joint friction).
#include "robustlab/controllers/registry.hpp"
#include "robustlab/hardware/arm.hpp"
#include "robustlab/hardware/emulator.hpp"
#include "robustlab/lab/run.hpp"
#include "robustlab/lab/scenario.hpp"

#include <gtest/gtest.h>

using namespace rl;
namespace units = rl::hw::units;

namespace {
// Runs the listed controllers (default: the preset's compared ones).
void runPresetThroughDriver(const std::string& id, double duration, std::vector<std::string> controllers = {},
                            ctrl::ParamValues params = {}) {
  const lab::ScenarioLibrary lib(lab::defaultScenarioDir());
  const auto& s = lib.get(id);
  if (controllers.empty())
    for (const auto& c : s.controllers) controllers.push_back(c.id);
  ASSERT_FALSE(controllers.empty());
  for (const auto& cid : controllers) {
    struct { std::string id; } c{cid};
    const bool tracksWell = cid == "servo_direct" || cid == "ctc";
    SCOPED_TRACE(id + " / " + c.id);
    lab::RunOptions opt;
    opt.controller = c.id;
    opt.params = params;
    opt.duration = duration;
    auto exp = lab::buildExperiment(s, opt);
    const auto* entry = ctrl::findController(c.id);
    ASSERT_NE(entry, nullptr);

    hw::EmulatorConfig ec;
    ec.arm = sim::makeModel("cool3", {{"payload", 0.1}});
    ec.viscous = sim::Vec::Constant(3, 0.04);
    ec.coulomb = sim::Vec::Constant(3, 0.007);
    hw::PtyEmulator emu(ec);
    emu.start();
    hw::SerialPort port(emu.path(), 1'000'000);
    // Generous margins: the emulator shares a possibly loaded machine.
    hw::BusConfig bc;
    bc.latencyMargin = std::chrono::milliseconds(30);
    bc.retries = 3;
    hw::Bus bus(port, bc);
    auto cfg = hw::ArmConfig::coolArm();
    cfg.commTimeout = 0.5;
    cfg.speedLimitMode = "servo";  // the presets start with a 1 rad step for servo_direct
    hw::ArmPlantOptions o;
    o.command = entry->info.command;
    o.controlPeriod = exp.plant->controlPeriod();
    auto arm = std::make_unique<hw::ArmPlant>(bus, cfg, o);
    hw::ArmPlant* armp = arm.get();
    exp.plant = std::move(arm);
    lab::Run run(std::move(exp));
    const auto& end = run.runToEnd();
    EXPECT_EQ(end.status, lab::RunStatus::completed) << end.cause;
    std::printf("%s %s: t=%.3f steps=%lld mean cycle %.3f ms\n", id.c_str(), c.id.c_str(), end.t, end.steps, armp->health().meanCycle * 1e3);
    const auto h = armp->health();
    // Under a loaded machine a few transactions may time out after all retries
    // (OS scheduling on the pty); the run must still complete.
    EXPECT_LE(h.bus.failures, h.bus.transactions / 100);
    // Not a wall-clock bound (that is bench_hardware's, on a quiet machine: this
    // one failed at 15.5 ms on a loaded one): what a broken bus would show is
    // transactions that time out, which load alone does not cause with these margins.
    EXPECT_LE(h.bus.timeouts, h.bus.transactions / 50) << h.bus.timeouts << " of " << h.bus.transactions;
    const auto m = lab::runMetrics(run);
    ASSERT_EQ(m.size(), 3u);
    const double finalErr = (armp->q() - sim::Vec::Constant(3, 1.0)).cwiseAbs().maxCoeff();
    std::printf("  final max |q - 1| %.3f rad, rmse %.3f %.3f %.3f rad, refused commands %zu\n", finalErr,
                m[0].rmse.value.value_or(-1), m[1].rmse.value.value_or(-1), m[2].rmse.value.value_or(-1),
                armp->eventCount());
    // Readings stay inside the joint limits whatever the controller does.
    EXPECT_LE(armp->q().cwiseAbs().maxCoeff(), 2.5 + units::kRadPerTick);
    // Tracking is checked for the baselines whose quality through the driver is
    // known (the robust controllers' own quality is the presets' business:
    // in simulation too absmc_* chatter at the torque limit in the first 3 s).
    if (tracksWell) {
      for (const auto& jm : m) {
        ASSERT_TRUE(jm.rmse.value.has_value());
        EXPECT_LT(*jm.rmse.value, 0.6);
      }
      EXPECT_LT(finalErr, 0.35);
    }
  }
}
}  // namespace

TEST(Ch5ThroughDriver, AbsmcPreset) { runPresetThroughDriver("ch5-cool-absmc", 3.0); }
TEST(Ch5ThroughDriver, AbftsmcPreset) { runPresetThroughDriver("ch5-cool-abftsmc", 3.0); }
// A torque controller through the (5.4) converter on the 5 ms variant.
TEST(Ch5ThroughDriver, TorqueControllerThroughConverter) {
  runPresetThroughDriver("ch5-cool-absmc-5ms", 3.0, {"ctc"}, {{"Kp", {1000.0}}, {"Kd", {45.0}}});
}
