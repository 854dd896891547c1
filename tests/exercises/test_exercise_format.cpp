// The exercise format: what loads, and bad files rejected with errors that name
// the file, the field, what was wrong and what is allowed; the shipped course
// loads; the student's parameters are enforced (locked ones, ranges).
#include "robustlab/exercises/solve.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

namespace rl::exercises {
namespace {

using nlohmann::json;

const lab::ScenarioLibrary& presets() {
  static const lab::ScenarioLibrary lib(ROBUSTLAB_SOURCE_DIR "/scenarios");
  return lib;
}

json base() {
  return {{"id", "ex"},
          {"title", "Ex"},
          {"scenario", "ch2-regulation"},
          {"controllers", {"ibsmc"}},
          {"parameters", {{"ibsmc", {{"c1", {{"min", 1}, {"max", 50}}}, {"k", true}}}}},
          {"duration", 1},
          {"tasks",
           {{{"id", "t"},
             {"title", "T"},
             {"criteria", {{{"metric", "settling_time"}, {"joint", 1}, {"max", 1.0}}}},
             {"reference", {{"controller", "ibsmc"}, {"params", {{"c1", 20}}}}}}}}};
}

// The error message of parsing `j`, or "" when it parses.
std::string error(const json& j) {
  try {
    (void)parseExercise(j, presets(), "exercises/ex/exercise.json");
  } catch (const ExerciseError& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_ERROR(j, text)                                                           \
  do {                                                                                  \
    const std::string m = error(j);                                                     \
    EXPECT_NE(m.find(text), std::string::npos) << "got: '" << m << "'";                 \
    EXPECT_EQ(m.rfind("exercises/ex/exercise.json", 0), 0u) << "names the file: " << m; \
  } while (0)

TEST(ExerciseFormat, AValidExerciseParses) {
  EXPECT_EQ(error(base()), "");
  const auto ex = parseExercise(base(), presets(), "x");
  EXPECT_EQ(ex.tasks.at(0).duration, 1);
  EXPECT_EQ(ex.tasks.at(0).controllers, std::vector<std::string>{"ibsmc"});
  EXPECT_EQ(ex.editable.at("ibsmc").at("c1").min, 1);
  EXPECT_EQ(ex.editable.at("ibsmc").at("k").max, 1e6);  // true: the controller's whole declared range
  EXPECT_EQ(ex.hash.size(), 16u);
  // The hash follows what grades depend on, not the texts around them.
  json j = base();
  j["title"] = "Another title";
  EXPECT_EQ(parseExercise(j, presets(), "x").hash, ex.hash);
  j["tasks"][0]["criteria"][0]["max"] = 1.1;
  EXPECT_NE(parseExercise(j, presets(), "x").hash, ex.hash);
}

TEST(ExerciseFormat, ErrorsNameTheFieldAndWhatIsAllowed) {
  json j = base();
  j["colour"] = "red";
  EXPECT_ERROR(j, "exercise.json: unknown field 'colour'; allowed: id, title");
  j = base();
  j["scenario"] = "nope";
  EXPECT_ERROR(j, ".scenario: unknown preset 'nope'; allowed: ch2-cartpole-matched");
  j = base();
  j["controllers"] = {"ibsmc", "pid"};
  EXPECT_ERROR(j, ".controllers[1]: unknown controller 'pid'; allowed: ");
  j = base();
  j["parameters"]["ibsmc"]["lambda"] = true;
  EXPECT_ERROR(j, ".parameters.ibsmc.lambda: 'lambda' is not a parameter of ibsmc; allowed: c1, c2");
  j = base();
  j["parameters"]["ibsmc"]["c1"] = {{"min", -1}, {"max", 5}};
  EXPECT_ERROR(j, ".parameters.ibsmc.c1: ");
  j = base();
  j["tasks"][0]["criteria"][0]["metric"] = "speed";
  EXPECT_ERROR(j, ".tasks[0].criteria[0].metric: unknown metric 'speed'; allowed: rise_time");
  j = base();
  j["tasks"][0]["criteria"][0]["joint"] = 3;
  EXPECT_ERROR(j, ".tasks[0].criteria[0].joint: 3 is out of range; allowed: 1 to 2");
  j = base();
  j["tasks"][0]["criteria"][0].erase("max");
  EXPECT_ERROR(j, ".tasks[0].criteria[0]: give 'min', 'max' or both");
  j = base();
  j["tasks"][0]["criteria"][0]["status"] = "completed";
  EXPECT_ERROR(j, ".tasks[0].criteria[0]: a criterion names exactly one of metric, status, condition, param, signal; got metric, status");
  j = base();
  j["tasks"][0]["criteria"] = {{{"status", "finished"}}};
  EXPECT_ERROR(j, ".tasks[0].criteria[0].status: 'finished' is not allowed; allowed: completed, stopped, diverged, failed");
  j = base();
  j["tasks"][0]["criteria"] = {{{"condition", "(9.99)"}}};
  EXPECT_ERROR(j, ".tasks[0].criteria[0].condition: the task's controllers (ibsmc) have no condition '(9.99)'; allowed:");
  j = base();
  j["tasks"][0]["criteria"] = {{{"signal", "khat9"}, {"max", 1}}};
  EXPECT_ERROR(j, ".tasks[0].criteria[0].signal: the task's controllers record no signal 'khat9'; allowed: q1");
  j = base();
  j["tasks"][0]["criteria"][0]["max"] = {{"times", 0.8}, {"task", "other"}};
  EXPECT_ERROR(j, ".tasks[0].criteria[0]: the bound refers to task 'other', which is not in the exercise; allowed: t");
  j = base();
  j["tasks"][0].erase("reference");
  j["tasks"][0]["criteria"][0]["max"] = {{"times", 0.8}};
  EXPECT_ERROR(j, "the bound is relative to the reference of task 't', which has none");
  j = base();
  j["deadline"] = "next friday";
  EXPECT_ERROR(j, ".deadline: 'next friday' is not a date; allowed: \"YYYY-MM-DD\"");
  j = base();
  j["tasks"][0]["backend"] = "hardware";
  EXPECT_ERROR(j, ".tasks[0].backend: a hardware task needs a preset of the arm on its servos");
  j = base();
  j["tasks"][0]["plant"] = {{"m9", {{"scale", 1.4}}}};
  EXPECT_ERROR(j, ".tasks[0].plant.m9: 'm9' is not a quantity of the plant of 'ch2-regulation'; allowed: ");
  j = base();
  j["tasks"][0]["plant"] = {{"m1", {{"scale", {{"uniform", {1, 2}}}}}}};
  EXPECT_ERROR(j, ".tasks[0].plant.m1: a task's plant change is one value");
  j = base();
  j["tasks"][0]["questions"] = {{{"id", "q"}, {"text", "?"}, {"choices", {"a", "b"}}, {"answer", 2}}};
  EXPECT_ERROR(j, ".tasks[0].questions[0].answer: 2 is not a choice; allowed: 0 to 1");
  j = base();
  j["tasks"][0]["questions"] = {{{"id", "q"}, {"text", "?"}, {"answer", 1}, {"tolerance", "about 5"}}};
  EXPECT_ERROR(j, ".tasks[0].questions[0].tolerance: 'about 5' is not allowed");
  // A percentage past the double range is an error of the file, not an escaping std::out_of_range.
  j["tasks"][0]["questions"][0]["tolerance"] = std::string(400, '9') + "%";
  EXPECT_ERROR(j, ".tasks[0].questions[0].tolerance: the percentage '" + std::string(400, '9') + "' is out of range");
  j = base();
  j["tasks"].push_back(j["tasks"][0]);
  EXPECT_ERROR(j, ".tasks[1].id: task 't' appears twice");
}

TEST(ExerciseFormat, SolutionsMustBeWhatAStudentMaySet) {
  json j = base();
  j["tasks"][0]["reference"]["params"] = {{"c2", 5}};
  EXPECT_ERROR(j, ".tasks[0].reference: parameter 'c2' is locked in this exercise; you may set: c1, k");
  j = base();
  j["tasks"][0]["reference"]["params"] = {{"c1", 80}};
  EXPECT_ERROR(j, ".tasks[0].reference: c1 = 80 is outside the exercise's range; allowed: [1, 50]");
  // Bounds are shown with every digit they have (%.6g printed 100000.0001 as 100000).
  j = base();
  j["parameters"]["ibsmc"]["k"] = {{"min", 0}, {"max", 100000.0001}};
  j["tasks"][0]["reference"]["params"] = {{"k", 100000.0002}};
  EXPECT_ERROR(j, ".tasks[0].reference: k = 100000.0002 is outside the exercise's range; allowed: [0, 100000.0001]");
  j = base();
  j["tasks"][0]["reference"]["controller"] = "smc";
  EXPECT_ERROR(j, ".tasks[0].reference: controller 'smc' is not allowed in task 't'; allowed: ibsmc");
  j = base();
  j["tasks"][0]["wrong"] = {{"controller", "ibsmc"}, {"answers", {{"q", 1}}}};
  EXPECT_ERROR(j, ".tasks[0].wrong.answers: answers.q: task 't' has no question 'q'; allowed: none");
}

TEST(ExerciseFormat, RunOptionsEnforceLocksAndRanges) {
  json j = base();
  j["locked"] = {{"ibsmc", {{"W", 50}}}};
  const auto ex = parseExercise(j, presets(), "x");
  const auto& t = ex.tasks[0];
  const auto opt = taskRunOptions(ex, t, "ibsmc", {{"c1", {5, 6}}});
  EXPECT_EQ(opt.controller, "ibsmc");
  EXPECT_EQ(*opt.duration, 1);
  EXPECT_EQ(opt.params.at("W"), std::vector<double>{50});
  EXPECT_EQ(opt.params.at("c1"), (std::vector<double>{5, 6}));
  EXPECT_THROW(taskRunOptions(ex, t, "ibsmc", {{"W", {60}}}), ExerciseError);
  EXPECT_THROW(taskRunOptions(ex, t, "ibsmc", {{"c1", {0.5}}}), ExerciseError);
  EXPECT_THROW(taskRunOptions(ex, t, "smc", {}), ExerciseError);

  // A stored run's gains: locked ones at their values, the others in range.
  const lab::Scenario& preset = presets().get("ch2-regulation");
  const lab::Scenario scenario = taskScenario(t, preset);  // the run points to it
  auto run = lab::Run(lab::buildExperiment(scenario, opt));
  auto o = outcomeOf(run);
  o.scenario = "ch2-regulation";
  EXPECT_TRUE(runProblems(ex, t, preset, o).empty());
  o.params["W"] = {60, 60};
  auto p = runProblems(ex, t, preset, o);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0], "W is locked at 50 in this exercise; the run used 60");
  // A per-joint locked gain is compared joint by joint, whatever the sizes: one
  // value (every joint) or one per joint, never the first value for all.
  const json locked = {{"ibsmc", {{"c2", {3, 4}}}}};
  json jl = base();
  jl["locked"] = locked;
  const auto exl = parseExercise(jl, presets(), "x");
  const auto optl = taskRunOptions(exl, exl.tasks[0], "ibsmc", {});
  const lab::Scenario scenariol = taskScenario(exl.tasks[0], preset);
  auto runl = lab::Run(lab::buildExperiment(scenariol, optl));
  auto ol = outcomeOf(runl);
  ol.scenario = "ch2-regulation";
  EXPECT_TRUE(runProblems(exl, exl.tasks[0], preset, ol).empty());
  ol.params["c2"] = {3};
  p = runProblems(exl, exl.tasks[0], preset, ol);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0], "c2 is locked at 4 in this exercise; the run used 3");
  ol.params["c2"] = {3, 4, 5};
  p = runProblems(exl, exl.tasks[0], preset, ol);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0], "its gain c2 has 3 values; ibsmc on this preset expects 2 values");
  o.params["W"] = {50, 50};
  o.duration = 5;
  o.gainChanges = 2;
  p = runProblems(ex, t, preset, o);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0], "it ran for 5 s; the task runs 1 s");
  EXPECT_NE(p[1].find("its gains changed during the run (2 changes)"), std::string::npos);
}

TEST(ExerciseFormat, TaskPlantChangeIsApplied) {
  json j = base();
  j["tasks"][0]["plant"] = {{"m1", {{"value", 0.9}}}, {"m2", {{"scale", 2}}}};
  const auto ex = parseExercise(j, presets(), "x");
  const auto s = taskScenario(ex.tasks[0], presets().get("ch2-regulation"));
  EXPECT_DOUBLE_EQ(s.raw["plant"]["params"]["m1"].get<double>(), 0.9);
  EXPECT_DOUBLE_EQ(s.raw["plant"]["params"]["m2"].get<double>(), 3.6);
  EXPECT_EQ(ex.tasks[0].plantText, "m1 = 0.9, m2 × 2");
}

TEST(ExerciseFormat, FilesAndFolders) {
  const auto dir = std::filesystem::temp_directory_path() / ("rl-ex-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "ex");
  json j = base();
  j.erase("id");
  std::ofstream(dir / "ex" / "exercise.json") << j.dump();
  std::ofstream(dir / "ex" / "instructions.md") << "# Hello $x^2$";
  ExerciseLibrary lib(presets(), dir);
  ASSERT_EQ(lib.ids(), std::vector<std::string>{"ex"});
  EXPECT_EQ(lib.get("ex").instructions, "# Hello $x^2$");
  EXPECT_THROW(lib.get("nope"), ExerciseError);
  // An id that differs from the folder, and broken JSON, name the file.
  j["id"] = "other";
  std::ofstream(dir / "ex" / "exercise.json") << j.dump();
  try {
    ExerciseLibrary bad(presets(), dir);
    FAIL() << "loaded";
  } catch (const ExerciseError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "ex" / "exercise.json").string() + ".id: 'other' differs from the folder name 'ex'"),
              std::string::npos)
        << e.what();
  }
  std::ofstream(dir / "ex" / "exercise.json") << "{\"title\": ";
  try {
    ExerciseLibrary bad(presets(), dir);
    FAIL() << "loaded";
  } catch (const ExerciseError& e) {
    EXPECT_NE(std::string(e.what()).find("exercise.json: invalid JSON"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(ExerciseFormat, TheShippedCourseLoads) {
  ExerciseLibrary lib(presets(), ROBUSTLAB_SOURCE_DIR "/exercises");
  EXPECT_GE(lib.all().size(), 1u);
  for (const auto& e : lib.all()) {
    EXPECT_FALSE(e.instructions.empty()) << e.id;
    for (const auto& t : e.tasks) {
      EXPECT_TRUE(t.reference) << e.id << "/" << t.id << " has a reference solution";
      EXPECT_TRUE(t.wrong) << e.id << "/" << t.id << " has a typical wrong answer";
    }
  }
}

}  // namespace
}  // namespace rl::exercises
