// labctl tune's engine: NLopt finds gains that beat the thesis's printed gains
// on the chosen objective with every stability condition holding, and the
// stored result is what a fresh run of those gains gives.
#include "robustlab/controllers/registry.hpp"
#include "robustlab/studies/evaluate.hpp"
#include "robustlab/studies/tune.hpp"
#include "study_test_support.hpp"

#include <fstream>

namespace rl::studies {
namespace {

using nlohmann::json;
using test::library;

json tuneStudy() {
  // The shipped example with a smaller budget.
  std::ifstream in(ROBUSTLAB_SOURCE_DIR "/studies/ch2-ibsmc-tune.json");
  json j = json::parse(in);
  j["tune"]["global"]["evaluations"] = 40;
  j["tune"]["local"]["evaluations"] = 40;
  return j;
}

TEST(Tune, TunedGainsBeatTheThesisGainsWithTheConditionsHolding) {
  test::TempDir dir;
  const auto st = parseStudy(tuneStudy(), library());
  db::Database db(dir / "t.db");
  TuneOptions opt;
  opt.jobs = 1;
  const auto r = tune(st, library(), db, opt);
  ASSERT_TRUE(r.best.has_value()) << r.message;
  ASSERT_TRUE(r.baseline.objective.has_value());
  // The baseline is the preset's gains: the thesis's (2.33).
  EXPECT_EQ(r.baseline.gainJson, json::parse(R"({"W": 100.0, "c1": 20.0, "c2": 30.0, "k": 8.0})"));
  EXPECT_TRUE(r.baseline.feasible);
  EXPECT_LT(*r.best->objective, *r.baseline.objective) << r.message;
  EXPECT_LE(r.evaluations, 81);

  // Independently: the tuned gains satisfy every stability condition of IBSMC ...
  const auto& s = library().get("ch2-regulation");
  lab::RunOptions ro;
  ro.controller = "ibsmc";
  ro.params = r.best->gains;
  lab::Run run(lab::buildExperiment(s, ro));
  const auto conditions = run.experiment().controller->conditions();
  EXPECT_GE(conditions.size(), 5u);
  for (const auto& c : conditions) EXPECT_TRUE(c.holds) << c.id << " " << c.detail;
  // ... and a fresh run of them gives the stored objective.
  run.runToEnd();
  const auto m = lab::runMetrics(run);
  const double settle = *reduceMetric(st.objectives[0].ref, m, std::nullopt, 5.0);
  const double tv = *reduceMetric(st.objectives[1].ref, m, std::nullopt, 5.0);
  EXPECT_EQ(settle + 1e-5 * tv, *r.best->objective);

  // Stored: the result and every evaluation.
  db::StudyStore store(db);
  const auto rec = store.find("ch2-ibsmc-tune", "tune");
  ASSERT_TRUE(rec);
  EXPECT_EQ(rec->status, "complete");
  EXPECT_EQ(rec->done, r.evaluations);
  EXPECT_EQ(rec->result["best"]["gains"], r.best->gainJson);
}

TEST(Tune, BadTuneSectionsSayWhatIsAllowed) {
  auto errorOf = [](json j) -> std::string {
    try {
      (void)parseTune(parseStudy(j, library()), library());
    } catch (const StudyError& e) {
      return e.what();
    }
    return "";
  };
  auto j = tuneStudy();
  j["tune"]["local"]["algorithm"] = "LD_MMA";
  EXPECT_NE(errorOf(j).find("'LD_MMA'; allowed: LN_COBYLA, LN_BOBYQA"), std::string::npos) << errorOf(j);
  j = tuneStudy();
  j["tune"]["gains"]["k"] = json::array({1, 2});
  EXPECT_NE(errorOf(j).find("a tuned gain needs a range"), std::string::npos) << errorOf(j);
  j = tuneStudy();
  j.erase("objectives");
  EXPECT_NE(errorOf(j).find("tuning needs 'objectives'"), std::string::npos) << errorOf(j);
  j = tuneStudy();
  j["tune"]["robust"] = {{"aggregate", "median"}, {"plants", {{"count", 2}, {"vary", {{"m2", {{"scale", {0.9, 1.1}}}}}}}}};
  EXPECT_NE(errorOf(j).find("'median'; allowed: worst, mean"), std::string::npos) << errorOf(j);
  j = tuneStudy();
  j["tune"]["start"] = {{"c1", 1000}, {"c2", 30}, {"k", 8}, {"W", 100}};
  EXPECT_NE(errorOf(j).find("start.c1: 1000; allowed: [2, 60]"), std::string::npos) << errorOf(j);
}

TEST(Tune, RobustTuningTakesTheWorstPlant) {
  test::TempDir dir;
  auto j = tuneStudy();
  j["duration"] = 1.0;
  j["tune"]["global"] = nullptr;
  j["tune"]["local"]["evaluations"] = 6;
  j["tune"]["robust"] = json::parse(R"({"aggregate": "worst", "plants": {"count": 3, "sampling": "grid",
                                        "vary": {"m2": {"scale": [0.8, 1.0, 1.2]}}}})");
  j["tune"]["robust"]["plants"].erase("count");
  const auto st = parseStudy(j, library());
  db::Database db(dir / "t.db");
  TuneOptions opt;
  opt.jobs = 2;
  const auto r = tune(st, library(), db, opt);
  db::StudyStore store(db);
  const auto rec = *store.find(st.id, "tune");
  const auto rows = store.runs(rec.id, 0, 3);  // the baseline on the three plants
  ASSERT_EQ(rows.size(), 3u);
  double worst = 0;
  for (const auto& row : rows) worst = std::max(worst, *row.objective);
  EXPECT_EQ(*r.baseline.objective, worst);
  EXPECT_EQ(rec.done, 3LL * r.evaluations);
}

}  // namespace
}  // namespace rl::studies
