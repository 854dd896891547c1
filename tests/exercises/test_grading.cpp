// The grading engine on synthetic run outcomes: each criterion kind, the
// boundaries (bounds are inclusive), undefined and missing metrics, runs that
// diverged or were stopped, relative bounds, signals and questions.
#include "robustlab/exercises/grading.hpp"
#include "robustlab/exercises/solve.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace rl::exercises {
namespace {

using nlohmann::json;

const lab::ScenarioLibrary& presets() {
  static const lab::ScenarioLibrary lib(ROBUSTLAB_SOURCE_DIR "/scenarios");
  return lib;
}

// One exercise on ch2-regulation with one task holding `criteria` and `questions`.
Exercise exerciseWith(json criteria, json questions = json::array(), json reference = nullptr) {
  json task = {{"id", "t"}, {"title", "T"}, {"criteria", criteria}, {"questions", questions}};
  if (!reference.is_null()) task["reference"] = reference;
  if (criteria.empty()) task.erase("criteria");
  if (questions.empty()) task.erase("questions");
  json j = {{"id", "ex"},
            {"title", "Ex"},
            {"scenario", "ch2-regulation"},
            {"controllers", {"ibsmc", "smc"}},
            {"parameters", {{"ibsmc", {{"c1", true}, {"k", true}}}}},
            {"duration", 1},
            {"tasks", {task}}};
  return parseExercise(j, presets(), "test.json");
}

RunOutcome completedRun() {
  RunOutcome o;
  o.scenario = "ch2-regulation";
  o.controller = "ibsmc";
  o.status = "completed";
  o.cause = "duration reached";
  o.tEnd = o.duration = 1;
  o.joints = {"q1", "q2"};
  o.metrics = {{"settling_time", {0.6, 0.9}}, {"tv", {800.0, 500.0}}, {"e_ss", {-3e-4, 1e-4}}, {"masse", {1e-3, 2e-3}}};
  o.reasons = {{"settling_time", {"", ""}}, {"tv", {"", ""}}, {"e_ss", {"", ""}}, {"masse", {"", ""}}};
  o.params = {{"c1", {20.0, 20.0}}, {"k", {8.0, 8.0}}, {"D", {0.0}}};
  o.conditions = json::array({{{"id", "c2_sigma2_gt_quarter_inv_W"}, {"equation", "(2.29)"}, {"statement", "c2 + σ2 > ¼ W⁻¹"},
                               {"holds", true}, {"margin", 39.9}},
                              {{"id", "c1_schur"}, {"equation", "(2.30)"}, {"statement", "c1 > …"}, {"holds", false},
                               {"margin", -2.0}}});
  return o;
}

Grade gradeOne(const Exercise& ex, const RunOutcome* o, json answers = json::object(), ReferenceOutcome ref = {}) {
  return grade(ex, ex.tasks.at(0), o, answers, ref);
}

TEST(Grading, MetricMaxPassesBelowAndAtTheBoundFailsAbove) {
  const auto o = completedRun();
  for (auto [bound, pass] : std::vector<std::pair<double, bool>>{{1.0, true}, {0.6, true}, {0.5999, false}}) {
    const auto ex = exerciseWith(json::array({{{"metric", "settling_time"}, {"joint", 1}, {"max", bound}, {"points", 2},
                                                {"pass", "good"}, {"fail", "too slow"}}}));
    const auto g = gradeOne(ex, &o);
    ASSERT_EQ(g.criteria.size(), 1u);
    const auto& c = g.criteria[0];
    EXPECT_EQ(c.passed, pass) << "bound " << bound;
    EXPECT_DOUBLE_EQ(c.measured.get<double>(), 0.6);
    EXPECT_DOUBLE_EQ(c.boundValue.at("max").get<double>(), bound);
    EXPECT_EQ(c.earned, pass ? 2.0 : 0.0);
    EXPECT_EQ(c.feedback.rfind(pass ? "good" : "too slow", 0), 0u) << c.feedback;
    EXPECT_EQ(c.name, "settling_time[joint 1] ≤ " + std::string(bound == 1.0 ? "1" : bound == 0.6 ? "0.6" : "0.5999"));
  }
}

TEST(Grading, MetricMinAndTheWorstJointForAll) {
  const auto o = completedRun();
  auto ex = exerciseWith(json::array({{{"metric", "settling_time"}, {"joint", "all"}, {"max", 0.8}}}));
  auto g = gradeOne(ex, &o);
  EXPECT_FALSE(g.criteria[0].passed);  // joint 2 settles at 0.9
  EXPECT_DOUBLE_EQ(g.criteria[0].measured.get<double>(), 0.9);
  EXPECT_EQ(g.criteria[0].perJoint, json({0.6, 0.9}));
  EXPECT_EQ(g.criteria[0].name, "settling_time[all] ≤ 0.8");

  ex = exerciseWith(json::array({{{"metric", "tv"}, {"min", 500}}}));  // no joint: every joint
  g = gradeOne(ex, &o);
  EXPECT_TRUE(g.criteria[0].passed);  // the smallest TV is exactly 500
  EXPECT_DOUBLE_EQ(g.criteria[0].measured.get<double>(), 500);
  ex = exerciseWith(json::array({{{"metric", "tv"}, {"min", 501}}}));
  EXPECT_FALSE(gradeOne(ex, &o).criteria[0].passed);

  ex = exerciseWith(json::array({{{"metric", "tv"}, {"joint", "mean"}, {"min", 600}, {"max", 700}}}));
  g = gradeOne(ex, &o);
  EXPECT_TRUE(g.criteria[0].passed);
  EXPECT_DOUBLE_EQ(g.criteria[0].measured.get<double>(), 650);
}

TEST(Grading, AbsoluteValueForSignedMetrics) {
  const auto o = completedRun();
  auto ex = exerciseWith(json::array({{{"metric", "e_ss"}, {"max", 2e-4}}}));
  EXPECT_TRUE(gradeOne(ex, &o).criteria[0].passed);  // −3e-4 ≤ 2e-4: signed
  ex = exerciseWith(json::array({{{"metric", "e_ss"}, {"abs", true}, {"max", 2e-4}}}));
  const auto g = gradeOne(ex, &o);
  EXPECT_FALSE(g.criteria[0].passed);
  EXPECT_DOUBLE_EQ(g.criteria[0].measured.get<double>(), 3e-4);
  EXPECT_EQ(g.criteria[0].name, "|e_ss|[all] ≤ 0.0002");
}

TEST(Grading, UndefinedMetricFailsWithItsReason) {
  auto o = completedRun();
  o.metrics["settling_time"] = {0.6, nullptr};
  o.reasons["settling_time"] = {"", "never enters the 2% band"};
  auto ex = exerciseWith(json::array({{{"metric", "settling_time"}, {"max", 1.0}, {"fail", "too slow"}}}));
  auto g = gradeOne(ex, &o);
  EXPECT_FALSE(g.criteria[0].passed);
  EXPECT_TRUE(g.criteria[0].measured.is_null());
  EXPECT_NE(g.criteria[0].feedback.find("never enters the 2% band"), std::string::npos) << g.criteria[0].feedback;
  EXPECT_NE(g.criteria[0].feedback.find("q2"), std::string::npos);
  // Joint 1 alone is defined.
  ex = exerciseWith(json::array({{{"metric", "settling_time"}, {"joint", 1}, {"max", 1.0}}}));
  EXPECT_TRUE(gradeOne(ex, &o).criteria[0].passed);
  // A metric the run does not have at all.
  o.metrics.erase("masse");
  ex = exerciseWith(json::array({{{"metric", "masse"}, {"max", 1.0}}}));
  g = gradeOne(ex, &o);
  EXPECT_FALSE(g.criteria[0].passed);
  EXPECT_NE(g.criteria[0].feedback.find("no metric masse"), std::string::npos) << g.criteria[0].feedback;
}

TEST(Grading, DivergedOrStoppedRunsFailMetricsAndStatus) {
  auto o = completedRun();
  o.status = "diverged";
  o.tEnd = 0.31;
  o.cause = "state beyond the scenario bound";
  const auto ex = exerciseWith(json::array({{{"status", "completed"}, {"points", 1}},
                                            {{"metric", "settling_time"}, {"max", 1.0}, {"points", 2}},
                                            {{"condition", "(2.29)"}, {"holds", true}, {"points", 1}}}));
  auto g = gradeOne(ex, &o);
  EXPECT_FALSE(g.criteria[0].passed);
  EXPECT_EQ(g.criteria[0].measured, "diverged");
  EXPECT_NE(g.criteria[0].feedback.find("diverged at t = 0.31 s (state beyond the scenario bound)"), std::string::npos)
      << g.criteria[0].feedback;
  EXPECT_FALSE(g.criteria[1].passed);  // its metrics would pass, but cover only part of the run
  EXPECT_NE(g.criteria[1].feedback.find("only part of the task"), std::string::npos);
  EXPECT_TRUE(g.criteria[2].passed);  // the gains' conditions do not depend on the run
  EXPECT_EQ(g.points, 1);
  EXPECT_EQ(g.maxPoints, 4);
  EXPECT_FALSE(g.passed);
  EXPECT_EQ(g.runStatus, "diverged");

  o.status = "stopped";
  g = gradeOne(ex, &o);
  EXPECT_NE(g.criteria[0].feedback.find("was stopped at t = 0.31 s"), std::string::npos) << g.criteria[0].feedback;
  // A status list.
  const auto ex2 = exerciseWith(json::array({{{"status", {"completed", "diverged"}}}}));
  o.status = "diverged";
  EXPECT_TRUE(gradeOne(ex2, &o).criteria[0].passed);
  EXPECT_EQ(gradeOne(ex2, &o).criteria[0].name, "status ∈ {completed, diverged}");
}

TEST(Grading, ConditionsByEquationIdOrAll) {
  const auto o = completedRun();
  auto ex = exerciseWith(json::array({{{"condition", "(2.29)"}},
                                      {{"condition", "c1_schur"}, {"holds", false}},
                                      {{"condition", "(2.30)"}, {"holds", true}},
                                      {{"condition", "all"}}}));
  const auto g = gradeOne(ex, &o);
  EXPECT_TRUE(g.criteria[0].passed);
  EXPECT_EQ(g.criteria[0].measured, "holds");
  EXPECT_EQ(g.criteria[0].name, "condition (2.29) holds");
  EXPECT_TRUE(g.criteria[1].passed);  // asked to fail, and it fails
  EXPECT_EQ(g.criteria[1].name, "condition c1_schur fails");
  EXPECT_FALSE(g.criteria[2].passed);
  EXPECT_NE(g.criteria[2].feedback.find("margin -2"), std::string::npos) << g.criteria[2].feedback;
  EXPECT_FALSE(g.criteria[3].passed);
  // A run of a controller that does not have the condition.
  auto smc = o;
  smc.controller = "smc";
  smc.conditions = json::array({{{"id", "k_pos"}, {"equation", "(2.34)"}, {"holds", true}, {"margin", 8}}});
  const auto g2 = gradeOne(ex, &smc);
  EXPECT_FALSE(g2.criteria[0].passed);
  EXPECT_NE(g2.criteria[0].feedback.find("smc has no condition (2.29)"), std::string::npos) << g2.criteria[0].feedback;
  EXPECT_TRUE(g2.criteria[3].passed);
}

TEST(Grading, ParamCriteria) {
  const auto o = completedRun();
  const auto ex = exerciseWith(json::array({{{"param", "D"}, {"max", 0}},
                                            {{"param", "c1"}, {"joint", 2}, {"min", 20}},
                                            {{"param", "k"}, {"min", 8.5}},
                                            {{"param", "lambda"}, {"min", 1}}}));
  const auto g = gradeOne(ex, &o);
  EXPECT_TRUE(g.criteria[0].passed);
  EXPECT_TRUE(g.criteria[1].passed);
  EXPECT_EQ(g.criteria[1].name, "c1[joint 2] ≥ 20");
  EXPECT_FALSE(g.criteria[2].passed);
  EXPECT_DOUBLE_EQ(g.criteria[2].measured.get<double>(), 8);
  EXPECT_FALSE(g.criteria[3].passed);  // ibsmc has no lambda
  EXPECT_NE(g.criteria[3].feedback.find("no parameter lambda"), std::string::npos);
}

TEST(Grading, RelativeBoundsUseTheReferenceRun) {
  const auto o = completedRun();
  const json ref = {{"controller", "ibsmc"}, {"params", {{"c1", 5}}}};
  const auto ex = exerciseWith(json::array({{{"metric", "masse"}, {"max", {{"times", 0.8}}}}}), json::array(), ref);
  RunOutcome r = completedRun();
  r.metrics["masse"] = {2e-3, 2.5e-3};  // worst 2.5e-3 → bound 2e-3; ours 2e-3: at the bound
  const auto g = gradeOne(ex, &o, json::object(), [&](const std::string& t) -> std::optional<RunOutcome> {
    EXPECT_EQ(t, "t");
    return r;
  });
  EXPECT_TRUE(g.criteria[0].passed);
  EXPECT_DOUBLE_EQ(g.criteria[0].boundValue.at("max").get<double>(), 2e-3);
  EXPECT_EQ(g.criteria[0].bound, "≤ 0.8 × the reference = 0.002");
  r.metrics["masse"] = {1e-3, 2.4e-3};
  const auto g2 = gradeOne(ex, &o, json::object(), [&](const std::string&) { return std::optional<RunOutcome>(r); });
  EXPECT_FALSE(g2.criteria[0].passed);
  // No reference available: fails and says so.
  const auto g3 = gradeOne(ex, &o, json::object(), [](const std::string&) { return std::optional<RunOutcome>(); });
  EXPECT_FALSE(g3.criteria[0].passed);
  EXPECT_NE(g3.criteria[0].feedback.find("reference"), std::string::npos);
}

// A reference solution that cannot be run: its error is kept and shown in the
// criterion's detail every time (the cache once swallowed it as "no reference").
TEST(Grading, AReferenceThatCannotRunSaysWhy) {
  const json ref = {{"controller", "ibsmc"}, {"params", {{"c1", 5}}}};
  auto ex = exerciseWith(json::array({{{"metric", "masse"}, {"max", {{"times", 0.8}}}}}), json::array(), ref);
  ex.tasks[0].reference->params["c2"] = {1.0};  // locked: the reference cannot be run any more
  ReferenceCache cache(presets());
  const auto o = completedRun();
  for (int i = 0; i < 2; ++i) {
    const auto g = gradeOne(ex, &o, json::object(), cache.provider(ex));
    EXPECT_FALSE(g.criteria[0].passed);
    EXPECT_NE(g.criteria[0].feedback.find("the reference solution's value could not be measured: the reference solution "
                                          "of task 't' could not be run: parameter 'c2' is locked in this exercise"),
              std::string::npos)
        << "call " << i << ": " << g.criteria[0].feedback;
  }
  EXPECT_THROW((void)cache.get(ex, "t"), ExerciseError);
}

std::shared_ptr<lab::Recorder> seriesWith(const std::string& name, const std::vector<double>& t, const std::vector<double>& v) {
  auto rec = std::make_shared<lab::Recorder>(std::vector<lab::Channel>{{"t", "s", "time", -1, "time"}, {name, "", "signal", -1, name}}, t.size());
  rec->reserveAhead(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    auto row = rec->beginRow();
    row[0] = t[i];
    row[1] = v[i];
    rec->commitRow();
  }
  return rec;
}

TEST(Grading, SignalCriteria) {
  auto o = completedRun();
  o.series = seriesWith("s1", {0, 0.25, 0.5, 0.75, 1.0}, {0, 2, -5, 3, 4});
  const auto ex = exerciseWith(json::array({{{"signal", "s1"}, {"min", 4}},
                                            {{"signal", "s1"}, {"reduce", "max_abs"}, {"max", 5}},
                                            {{"signal", "s1"}, {"reduce", "max"}, {"from", 0.5}, {"max", 3}},
                                            {{"signal", "s1"}, {"at", 0.6}, {"max", -5}},
                                            {{"signal", "s1"}, {"reduce", "mean"}, {"min", 0.81}}}));
  const auto g = gradeOne(ex, &o);
  EXPECT_TRUE(g.criteria[0].passed);  // final value 4
  EXPECT_TRUE(g.criteria[1].passed);  // max |khat1| = 5
  EXPECT_FALSE(g.criteria[2].passed);  // max over [0.5, end] = 4
  EXPECT_EQ(g.criteria[2].name, "max s1 over [0.5, end] s ≤ 3");
  EXPECT_TRUE(g.criteria[3].passed);  // the sample at 0.5 (the last at or before 0.6)
  EXPECT_FALSE(g.criteria[4].passed);  // mean 0.8
  // Without samples: fails and says so.
  o.series.reset();
  EXPECT_FALSE(gradeOne(ex, &o).criteria[0].passed);
  EXPECT_NE(gradeOne(ex, &o).criteria[0].feedback.find("samples are not available"), std::string::npos);
}

TEST(Grading, NumberQuestionsWithTolerance) {
  const auto o = completedRun();
  const auto ex = exerciseWith(json::array(), json::array({{{"id", "a"}, {"text", "?"}, {"answer", 10}, {"tolerance", 0.5}},
                                                           {{"id", "b"}, {"text", "?"}, {"answer", 200}, {"tolerance", "5%"}},
                                                           {{"id", "c"}, {"text", "?"}, {"answer", {{"metric", "tv"}, {"joint", 1}}}},
                                                           {{"id", "d"}, {"text", "?"}, {"answer", 1}}}));
  auto g = gradeOne(ex, nullptr, {{"a", 10.5}, {"b", 189.9}, {"c", 801}});
  EXPECT_TRUE(*g.questions[0].passed);  // at the tolerance
  EXPECT_FALSE(*g.questions[1].passed);  // 5 % of 200 = 10: 189.9 is outside
  EXPECT_FALSE(*g.questions[2].passed);  // no run to read the TV from
  EXPECT_FALSE(*g.questions[3].passed);
  EXPECT_NE(g.questions[3].feedback.find("not answered"), std::string::npos);
  g = gradeOne(ex, &o, {{"a", 9.4}, {"b", 210}, {"c", 801}, {"d", 1.01}});
  EXPECT_FALSE(*g.questions[0].passed);
  EXPECT_TRUE(*g.questions[1].passed);
  EXPECT_TRUE(*g.questions[2].passed);  // 801 within 1 % of the run's 800
  EXPECT_DOUBLE_EQ(g.questions[2].expected.at("value").get<double>(), 800);
  EXPECT_TRUE(*g.questions[3].passed);  // default tolerance 1 %
  EXPECT_EQ(g.points, 3);
  EXPECT_EQ(g.maxPoints, 4);
}

TEST(Grading, ChoiceAndTextQuestions) {
  const auto ex = exerciseWith(json::array(), json::array({{{"id", "one"}, {"text", "?"}, {"choices", {"x", "y", "z"}}, {"answer", "y"}},
                                                           {{"id", "many"}, {"text", "?"}, {"choices", {"x", "y", "z"}}, {"answer", {0, 2}}},
                                                           {{"id", "why"}, {"text", "explain"}, {"kind", "text"}, {"points", 2}}}));
  auto g = gradeOne(ex, nullptr, {{"one", 1}, {"many", {"z", 0}}, {"why", "because"}});
  EXPECT_TRUE(*g.questions[0].passed);
  EXPECT_TRUE(*g.questions[1].passed);
  EXPECT_FALSE(g.questions[2].passed.has_value());  // pending
  EXPECT_TRUE(g.pending);
  EXPECT_TRUE(g.passed);  // everything graded so far passed
  EXPECT_EQ(g.points, 2);
  EXPECT_EQ(g.maxPoints, 4);
  g = gradeOne(ex, nullptr, {{"one", "x"}, {"many", {2}}});
  EXPECT_FALSE(*g.questions[0].passed);
  EXPECT_FALSE(*g.questions[1].passed);  // one of two correct choices is not the answer
  EXPECT_FALSE(*g.questions[2].passed);  // not answered
  EXPECT_FALSE(g.pending);
  EXPECT_FALSE(g.passed);
}

TEST(Grading, AnswersAreChecked) {
  const auto ex = exerciseWith(json::array(), json::array({{{"id", "n"}, {"text", "?"}, {"answer", 1}},
                                                           {{"id", "c"}, {"text", "?"}, {"choices", {"x", "y"}}, {"answer", 0}}}));
  const auto& t = ex.tasks[0];
  EXPECT_NO_THROW(checkAnswers(t, {{"n", 2}, {"c", "y"}}));
  auto msg = [&](const json& a) {
    try {
      checkAnswers(t, a);
    } catch (const ExerciseError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(msg({{"zz", 1}}).find("no question 'zz'; allowed: n, c"), std::string::npos);
  EXPECT_NE(msg({{"n", "two"}}).find("answers.n: expected a number"), std::string::npos);
  EXPECT_NE(msg({{"c", 5}}).find("answers.c: expected a choice"), std::string::npos);
  EXPECT_NE(msg(json::array()).find("expected an object"), std::string::npos);
}

TEST(Grading, NoRunFailsEveryCriterion) {
  const auto ex = exerciseWith(json::array({{{"status", "completed"}}, {{"metric", "tv"}, {"max", 1}}}));
  const auto g = gradeOne(ex, nullptr);
  for (const auto& c : g.criteria) {
    EXPECT_FALSE(c.passed);
    EXPECT_NE(c.feedback.find("no run was submitted"), std::string::npos);
  }
  const json j = g.json();
  EXPECT_EQ(j.at("criteria").size(), 2u);
  EXPECT_TRUE(j.at("run_status").is_null());
}

}  // namespace
}  // namespace rl::exercises
