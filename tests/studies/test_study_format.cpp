// The study format: what parses, and that every mistake gets an error naming
// what was wrong and what is allowed.
#include "study_test_support.hpp"

#include <fstream>

namespace rl::studies {
namespace {

using test::errorOf;
using test::library;
using nlohmann::json;

json base() {
  return json::parse(R"({"id": "s", "scenario": "ch2-regulation", "controller": "smc",
    "design": {"sampling": "grid", "gains": {"k": {"min": 2, "max": 20, "steps": 4}, "W": [50, 100]}}})");
}

TEST(StudyFormat, TheShippedExamplesParse) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(ROBUSTLAB_SOURCE_DIR "/studies")) {
    if (e.path().extension() != ".json") continue;
    EXPECT_NO_THROW((void)loadStudy(e.path(), library())) << e.path();
    ++n;
  }
  EXPECT_GE(n, 3) << "one example per kind: grid, Monte Carlo, tuning";
}

TEST(StudyFormat, AGridParses) {
  const auto st = parseStudy(base(), library());
  EXPECT_EQ(st.sampling, Sampling::grid);
  ASSERT_EQ(st.gains.size(), 2u);
  EXPECT_EQ(st.gains[1].name, "k");
  EXPECT_EQ(st.gains[1].dim.levels(), (std::vector<double>{2, 8, 14, 20}));
  EXPECT_EQ(st.hash.size(), 16u);
}

TEST(StudyFormat, TheHashIgnoresTitlesButNotWhatChangesResults) {
  auto a = base();
  auto b = base();
  b["title"] = "another title";
  b["series"] = {{"runs", {0}}};
  EXPECT_EQ(parseStudy(a, library()).hash, parseStudy(b, library()).hash);
  b["duration"] = 2;
  EXPECT_NE(parseStudy(a, library()).hash, parseStudy(b, library()).hash);
}

TEST(StudyFormat, UnknownNamesListWhatIsAllowed) {
  auto j = base();
  j["scenario"] = "nope";
  EXPECT_NE(errorOf(j).find("allowed: "), std::string::npos);
  EXPECT_NE(errorOf(j).find("ch2-regulation"), std::string::npos);
  j = base();
  j["controller"] = "nope";
  EXPECT_NE(errorOf(j).find("unknown controller 'nope'; allowed:"), std::string::npos);
  j = base();
  j["design"]["gains"]["nope"] = 1;
  EXPECT_NE(errorOf(j).find("'nope' is not a parameter of smc; allowed: lambda"), std::string::npos) << errorOf(j);
  j = base();
  j["desing"] = 1;
  EXPECT_NE(errorOf(j).find("unknown field 'desing'; allowed: id, title"), std::string::npos) << errorOf(j);
  j = base();
  j["objectives"] = json::parse(R"([{"metric": "settle"}])");
  EXPECT_NE(errorOf(j).find("unknown metric 'settle'; allowed: rise_time"), std::string::npos) << errorOf(j);
  j = base();
  j["objectives"] = json::parse(R"([{"metric": "tv", "joint": 3}])");
  EXPECT_NE(errorOf(j).find("allowed: 1 to 2"), std::string::npos) << errorOf(j);
  j = base();
  j["design"]["plants"] = json::parse(R"({"count": 3, "vary": {"mass": {"scale": [0.9, 1.1]}}})");
  EXPECT_NE(errorOf(j).find("'mass' is not a quantity of the plant of 'ch2-regulation'; allowed: m1, m2"),
            std::string::npos)
      << errorOf(j);
  j = base();
  j["constraints"] = json::parse(R"({"conditions": ["nope"]})");
  EXPECT_NE(errorOf(j).find("is not a condition of smc; allowed:"), std::string::npos) << errorOf(j);
}

TEST(StudyFormat, TaskAxesAreNamedOnlyWhereThePresetHasThem) {
  auto j = base();
  j["objectives"] = json::parse(R"([{"metric": "rmse", "axis": "x"}])");
  EXPECT_NE(errorOf(j).find("objectives[0].axis: preset 'ch2-regulation' has a joint-space reference"), std::string::npos)
      << errorOf(j);
  auto t = json::parse(R"({"id": "t", "scenario": "ch3-impedance", "controller": "absmc_impedance",
                          "design": {"gains": {"W": [5, 10]}}, "objectives": [{"metric": "rmse", "axis": "w"}]})");
  EXPECT_NE(errorOf(t).find("axis: 'w'; allowed: an axis (x, y, z or 1 to 3) or max, min"), std::string::npos) << errorOf(t);
  t["objectives"] = json::parse(R"([{"metric": "rmse", "axis": 4}])");
  EXPECT_NE(errorOf(t).find("axis"), std::string::npos) << errorOf(t);
  t["objectives"] = json::parse(R"([{"metric": "rmse", "axis": "z", "joint": 1}])");
  EXPECT_NE(errorOf(t).find("give 'joint' (joint space) or 'axis' (task space), not both"), std::string::npos) << errorOf(t);
  t["objectives"] = json::parse(R"([{"metric": "rmse", "axis": "z"}])");
  t["constraints"] = json::parse(R"({"metrics": [{"metric": "e_peak", "axis": "max", "max": 0.01}]})");
  EXPECT_EQ(errorOf(t), "");
}

// On a task-space preset a joint's error is not what the reference asks for
// (it would optimise a constant): errors and times need an axis; efforts
// (torques, per joint) do not.
TEST(StudyFormat, TaskSpacePresetsMeasureErrorsPerAxis) {
  auto t = json::parse(R"({"id": "t", "scenario": "ch3-impedance", "controller": "absmc_impedance",
                          "design": {"gains": {"W": [5, 10]}}, "objectives": [{"metric": "settling_time"}]})");
  EXPECT_NE(errorOf(t).find("objectives[0]: metric 'settling_time' on preset 'ch3-impedance' (a task-space reference) is "
                            "measured per task axis; give \"axis\": x, y, z or max, min, mean, sum, rms"),
            std::string::npos)
      << errorOf(t);
  t["objectives"] = json::parse(R"([{"metric": "rmse", "joint": 2}])");
  EXPECT_NE(errorOf(t).find("give \"axis\": x, y, z or max, min, mean, sum, rms instead of \"joint\""), std::string::npos)
      << errorOf(t);
  t["objectives"] = json::parse(R"([{"metric": "u_rms", "joint": "max"}, {"metric": "tv"}])");
  t["constraints"] = json::parse(R"({"metrics": [{"metric": "e_peak", "max": 0.01}]})");
  EXPECT_NE(errorOf(t).find("constraints.metrics[0]: metric 'e_peak'"), std::string::npos) << errorOf(t);
  t["constraints"] = json::parse(R"({"metrics": [{"metric": "u_max", "joint": 1, "max": 100}]})");
  EXPECT_EQ(errorOf(t), "");
}

TEST(StudyFormat, RangesAreCheckedAgainstTheDeclaredParameters) {
  auto j = base();
  j["design"]["gains"]["k"] = {{"min", -5}, {"max", 20}, {"steps", 3}};
  EXPECT_NE(errorOf(j).find("allowed: [0, 100000]"), std::string::npos) << errorOf(j);
  j = base();
  j["design"]["gains"]["k"] = {{"min", 5}, {"max", 2}, {"steps", 3}};
  EXPECT_NE(errorOf(j).find("min (5.000000) must be below max"), std::string::npos) << errorOf(j);
  j = base();
  j["design"]["gains"]["k"] = {{"normal", {5, 1}}};
  j["design"]["sampling"] = "random";
  j["design"]["samples"] = 4;
  EXPECT_NE(errorOf(j).find("give the normal 'min' and 'max'"), std::string::npos) << errorOf(j);
  j = base();
  j["design"]["gains"]["k"] = {{"min", 1}, {"max", 5}};  // continuous in a grid
  EXPECT_NE(errorOf(j).find("a grid needs 'values' or a range with 'steps'"), std::string::npos) << errorOf(j);
  j = base();
  j["design"]["gains"]["lambda[2]"] = 3;
  EXPECT_EQ(errorOf(j), "");
  j["design"]["gains"]["lambda"] = 3;
  EXPECT_NE(errorOf(j).find("varied both as a whole and per joint"), std::string::npos) << errorOf(j);
  j = base();
  j["design"]["gains"]["W[3]"] = 3;
  EXPECT_NE(errorOf(j).find("joints run from 1 to 2"), std::string::npos) << errorOf(j);
}

TEST(StudyFormat, PlantUncertaintyIsChecked) {
  auto j = base();
  j["design"]["plants"] = json::parse(R"({"count": 3, "vary": {"m1": {"scale": {"uniform": [-1, 1.2]}}}})");
  EXPECT_NE(errorOf(j).find("values must be finite and ≥ 0"), std::string::npos) << errorOf(j);
  j["design"]["plants"] = json::parse(R"({"vary": {"m1": {"scale": {"uniform": [0.8, 1.2]}}}})");
  EXPECT_NE(errorOf(j).find("missing field 'count'"), std::string::npos) << errorOf(j);
  j["design"]["plants"] = json::parse(R"({"count": 4})");
  EXPECT_NE(errorOf(j).find("nothing varies"), std::string::npos) << errorOf(j);
  j["design"]["plants"] = json::parse(R"({"count": 4, "vary": {"friction.viscous": {"scale": [1, 2]}}})");
  EXPECT_NE(errorOf(j).find("the preset's value is 0"), std::string::npos) << errorOf(j);
  j["design"]["plants"] = json::parse(R"({"sampling": "grid", "vary": {"m2": {"scale": [0.9, 1, 1.1]}, "noise": [0, 1e-4]}})");
  EXPECT_EQ(errorOf(j), "");
  EXPECT_EQ(parseStudy(j, library()).plants.count, 6);
}

TEST(StudyFormat, SizesAreBounded) {
  auto j = base();
  j["design"]["gains"]["k"] = {{"min", 1}, {"max", 2}, {"steps", 100000}};
  j["design"]["gains"]["W"] = {{"min", 1}, {"max", 2}, {"steps", 1000}};
  EXPECT_NE(errorOf(j).find("more than 10000000"), std::string::npos) << errorOf(j);
  j = base();
  j["series"] = {{"runs", {8}}};
  EXPECT_NE(errorOf(j).find("allowed: 0 to 7"), std::string::npos) << errorOf(j);
}

TEST(StudyFormat, FilesReportTheirPath) {
  test::TempDir dir;
  std::ofstream(dir / "bad.json") << "{ not json";
  try {
    (void)loadStudy(dir / "bad.json", library());
    FAIL();
  } catch (const StudyError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: invalid JSON"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rl::studies
