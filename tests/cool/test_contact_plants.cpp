// The contact plants as scenarios build them: Bullet against the analytic
// spring walls on the ch3-impedance impact, and the errors for bad plant JSON.
#include "robustlab/lab/plants.hpp"
#include "robustlab/lab/run.hpp"
#include "robustlab/lab/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace {

double peakFz(const rl::lab::Scenario& s, double variableC2) {
  rl::lab::RunOptions opt;
  opt.duration = 0.5;  // the tool meets the z wall at t ≈ 0.17 s
  opt.params["variable_c2"] = {variableC2};
  rl::lab::Run run(rl::lab::buildExperiment(s, opt));
  run.runToEnd();
  EXPECT_EQ(run.end().status, rl::lab::RunStatus::completed) << run.end().cause;
  const auto& rec = run.recorder();
  double peak = 0;
  // The contact force along z (the channel was once called "Fe_z"; asking for a
  // name the run does not have read a neighbouring channel instead).
  const int fz = rec.channelIndex("f3");
  EXPECT_GE(fz, 0) << "no channel f3";
  if (fz < 0) return 0.0;
  for (double f : rec.column(static_cast<std::size_t>(fz))) peak = std::max(peak, std::abs(f));
  return peak;
}

TEST(ContactPlants, BulletImpactMatchesSpringWalls) {
  const rl::lab::ScenarioLibrary lib;
  const rl::lab::Scenario& bullet = lib.get("ch3-impedance");
  nlohmann::json raw = bullet.raw;
  raw["plant"]["type"] = "rigid_body_walls";
  const rl::lab::Scenario springs = rl::lab::parseScenario(raw);
  for (double v : {1.0, 0.0}) {
    const double fb = peakFz(bullet, v), fs = peakFz(springs, v);
    EXPECT_GT(fs, 10.0);
    EXPECT_NEAR(fb, fs, 0.02 * fs) << "variable_c2 = " << v;
  }
}

TEST(ContactPlants, BadPlantJsonIsNamed) {
  const rl::lab::ScenarioLibrary lib;
  nlohmann::json raw = lib.get("ch3-impedance").raw;
  auto expectError = [&](nlohmann::json r, const std::string& needle) {
    try {
      rl::lab::buildPlant(rl::lab::parseScenario(r));
      ADD_FAILURE() << "no error for " << needle;
    } catch (const rl::lab::ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  nlohmann::json r = raw;
  r["plant"]["walls"] = "floor";
  expectError(r, "walls");
  r = raw;
  r["plant"]["walls"] = nlohmann::json::array({{{"normal", {0, 0, 1}}, {"point", {0, 0, 0.3}}, {"stiffness", -1}}});
  expectError(r, "stiffness");
  r = raw;
  r["plant"]["model"] = "two_link_point_mass";
  r["nominal"]["model"] = "two_link_point_mass";
  r["controllers"] = nlohmann::json::array({{{"id", "smc"}}});
  r["initial"] = {{"q", {0, 0}}, {"qd", {0, 0}}};
  r["reference"] = {{"joints", {{0.0}, {0.0}}}};
  expectError(r, "URDF model");
  r = raw;
  r["plant"]["dt"] = 0.00003;
  expectError(r, "divide");
}

}  // namespace
