// Every shipped preset parses, builds for every compared controller and names
// its fields; malformed presets give errors naming the field.
#include "robustlab/lab/run.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

using namespace rl;

namespace {

TEST(Scenarios, EveryPresetBuildsForEveryComparedController) {
  const lab::ScenarioLibrary lib;
  ASSERT_NE(lib.find("ch2-regulation"), nullptr);
  for (const auto& s : lib.all()) {
    EXPECT_FALSE(s.claims.empty()) << s.id << " states no thesis claim";
    EXPECT_FALSE(s.thesis.empty()) << s.id;
    for (const auto& c : s.controllers) {
      lab::RunOptions opt;
      opt.controller = c.id;
      EXPECT_NO_THROW(lab::buildExperiment(s, opt)) << s.id << " / " << c.id;
    }
    const auto summary = lab::scenarioSummary(s);
    EXPECT_EQ(summary.at("id"), s.id);
  }
}

TEST(Scenarios, MalformedPresetsNameTheFieldAtFault) {
  const lab::ScenarioLibrary lib;
  const auto good = lib.get("ch2-regulation").raw;
  auto expectError = [&](nlohmann::json j, const std::string& needle) {
    try {
      auto s = lab::parseScenario(j);
      lab::buildExperiment(s, {});
      ADD_FAILURE() << "no error for " << needle;
    } catch (const lab::ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  auto j = good;
  j.erase("Ts");
  expectError(j, "missing field 'Ts'");
  j = good;
  j["plant"]["model"] = "three_link";
  expectError(j, "unknown model 'three_link'");
  j = good;
  j["plant"]["dt"] = 0.0003;
  expectError(j, "divide");
  j = good;
  j["controllers"][0]["params"]["k"] = "big";
  expectError(j, "controllers[0].params.k");
  j = good;
  j["reference"]["joints"][0][0]["type"] = "triangle";
  expectError(j, "allowed: constant, step");
  j = good;
  j["plant"]["params"]["m1"] = -2;
  expectError(j, "not physical");
  j = good;
  j["sensing"]["velocity"] = "magic";
  expectError(j, "allowed: exact, pseudo_differentiator");
}

}  // namespace

namespace {

std::string errorOf(const nlohmann::json& j, const lab::RunOptions& opt = {}) {
  try {
    auto s = lab::parseScenario(j);
    lab::buildExperiment(s, opt);
  } catch (const lab::ScenarioError& e) {
    return e.what();
  }
  return "";
}

// Issue 17 #5: dt = 1e-12 asked for 5e12 RK4 steps (a hang); bounds at load
// with the allowed range in the message.
TEST(ScenarioBounds, TimingIsBoundedAtLoadWithTheAllowedRange) {
  const lab::ScenarioLibrary lib;
  const auto good = lib.get("ch2-regulation").raw;
  auto j = good;
  j["plant"]["dt"] = 1e-12;
  std::string e = errorOf(j);
  EXPECT_NE(e.find("plant.dt = 1e-12 s is out of range; allowed: [1e-06, Ts = 0.0005] s"), std::string::npos) << e;
  j = good;
  j["Ts"] = 1e-9;
  j["plant"]["dt"] = 1e-9;
  e = errorOf(j);
  EXPECT_NE(e.find("Ts = 1e-09 s is out of range; allowed: [1e-05, 1] s"), std::string::npos) << e;
  j = good;
  j["duration"] = 1e6;
  e = errorOf(j);
  EXPECT_NE(e.find("duration 1000000 s is out of range; allowed: [Ts = 0.0005, 3600] s"), std::string::npos) << e;
  j = good;
  j["duration"] = 3000;  // 6e6 control periods of 0.5 ms
  e = errorOf(j);
  EXPECT_NE(e.find("allowed: at most 2000000 periods (duration ≤ 1000 s at this Ts)"), std::string::npos) << e;
  j = good;
  j["Ts"] = 0.01;
  j["plant"]["dt"] = 1e-6;
  j["duration"] = 200;  // 2e8 integration steps
  e = errorOf(j);
  EXPECT_NE(e.find("integration steps of dt = 1e-06 s; allowed: at most 100000000"), std::string::npos) << e;
}

// Issue 17 #5: every JSON error of a preset file is bad input (ScenarioError,
// labctl exit 2), including a number that overflows a double.
TEST(ScenarioBounds, OverflowingNumbersAndWrongTypesAreScenarioErrors) {
  const auto dir = std::filesystem::temp_directory_path() / ("rl-bounds-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const lab::ScenarioLibrary lib;
  std::string text = lib.get("ch2-regulation").raw.dump();
  const auto at = text.find("\"duration\":");
  ASSERT_NE(at, std::string::npos);
  const auto end = text.find_first_of(",}", at);
  text = text.substr(0, at) + "\"duration\":1e999" + text.substr(end);
  std::ofstream(dir / "x.json") << text;
  try {
    lab::ScenarioLibrary bad(dir);
    ADD_FAILURE() << "1e999 accepted";
  } catch (const lab::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("invalid JSON"), std::string::npos) << e.what();
  }
  auto j = lib.get("ch2-regulation").raw;
  j["claims"] = {1, 2};
  std::ofstream(dir / "x.json") << j.dump();
  EXPECT_THROW(lab::ScenarioLibrary{dir}, lab::ScenarioError);
  std::filesystem::remove_all(dir);
}

// Issue 17 #6: a duration shorter than one control period is refused; one
// between two whole periods is rounded and the run says so.
TEST(ScenarioBounds, DurationsAreWholeControlPeriods) {
  const lab::ScenarioLibrary lib;
  const auto& s = lib.get("ch2-regulation");
  lab::RunOptions opt;
  opt.duration = 1e-9;
  try {
    lab::buildExperiment(s, opt);
    ADD_FAILURE() << "1e-9 s accepted";
  } catch (const lab::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("shorter than one control period"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("allowed: [0.0005, 3600] s"), std::string::npos) << e.what();
  }
  opt.duration = 0.00075;
  auto e = lab::buildExperiment(s, opt);
  EXPECT_DOUBLE_EQ(e.duration, 0.001);
  ASSERT_EQ(e.notes.size(), 1u);
  EXPECT_NE(e.notes[0].find("running 0.001 s (2 periods)"), std::string::npos) << e.notes[0];
  opt.duration = 0.5;
  EXPECT_TRUE(lab::buildExperiment(s, opt).notes.empty());
}

// Issue 17 #1: the reference declares its space; task references take 'axes'.
TEST(ScenarioReference, SpaceIsDeclaredAndControllersMatchIt) {
  const lab::ScenarioLibrary lib;
  const auto& imp = lib.get("ch3-impedance");
  EXPECT_EQ(imp.referenceSpace, ctrl::ReferenceSpace::task);
  EXPECT_EQ(imp.axisNames, (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_EQ(lib.get("ch2-regulation").referenceSpace, ctrl::ReferenceSpace::joint);
  auto j = imp.raw;
  j["reference"]["joints"] = j["reference"]["axes"];
  j["reference"].erase("axes");
  EXPECT_NE(errorOf(j).find("under 'axes'"), std::string::npos) << errorOf(j);
  j = imp.raw;
  j["reference"]["space"] = "polar";
  EXPECT_NE(errorOf(j).find("allowed: joint, task"), std::string::npos);
  // A joint-space controller on a task preset, and the other way round.
  lab::RunOptions opt;
  opt.controller = "smc";
  EXPECT_NE(errorOf(imp.raw, opt).find("tracks joint references, but scenario 'ch3-impedance' gives a task-space"),
            std::string::npos)
      << errorOf(imp.raw, opt);
  EXPECT_NE(errorOf(imp.raw, opt).find("allowed: absmc_impedance"), std::string::npos);
  opt.controller = "absmc_impedance";
  EXPECT_NE(errorOf(lib.get("ch2-cool-tracking").raw, opt).find("tracks task-space references"), std::string::npos);
}

// Issue 17 #8: one preset lists both impedance variants, told apart by 'variant'.
TEST(ScenarioReference, ImpedancePresetListsBothC2Variants) {
  const lab::ScenarioLibrary lib;
  const auto& imp = lib.get("ch3-impedance");
  ASSERT_EQ(imp.controllers.size(), 2u);
  ASSERT_NE(imp.findVariant("variable_c2"), nullptr);
  ASSERT_NE(imp.findVariant("constant_c2"), nullptr);
  EXPECT_EQ(imp.findVariant("variable_c2")->params.at("variable_c2"), std::vector<double>{1});
  EXPECT_EQ(imp.findVariant("constant_c2")->params.at("variable_c2"), std::vector<double>{0});
  lab::RunOptions opt;
  opt.variant = "constant_c2";
  opt.duration = 0.01;
  auto e = lab::buildExperiment(imp, opt);
  EXPECT_EQ(e.variant, "constant_c2");
  EXPECT_EQ(e.controller->params().at("variable_c2"), std::vector<double>{0});
  opt.variant = "nope";
  EXPECT_NE(errorOf(imp.raw, opt).find("allowed: variable_c2, constant_c2"), std::string::npos);
  auto j = imp.raw;
  j["controllers"][1]["variant"] = "variable_c2";
  EXPECT_NE(errorOf(j).find("listed twice"), std::string::npos);
}

}  // namespace
