// Running a study: the same results whatever --jobs or sharding, resumption
// after an interruption, storage of the requested series, feasibility.
#include "robustlab/lab/run.hpp"
#include "robustlab/studies/design.hpp"
#include "robustlab/studies/export.hpp"
#include "robustlab/studies/runner.hpp"
#include "study_test_support.hpp"

#include <sstream>

namespace rl::studies {
namespace {

using nlohmann::json;
using test::library;

json smallStudy() {
  return json::parse(R"({"id": "small", "scenario": "ch2-regulation", "controller": "smc", "duration": 0.4,
    "design": {"sampling": "lhs", "samples": 4, "seed": 3,
               "gains": {"k": {"min": 2, "max": 20}, "W": {"min": 10, "max": 300, "log": true}},
               "plants": {"count": 3, "sampling": "random", "seed": 11,
                          "vary": {"m2": {"scale": {"normal": [1, 0.2], "min": 0.5, "max": 1.5}}, "noise": {"value": [0, 1e-4]}}},
               "seeds": [1, 2]},
    "objectives": [{"metric": "rmse", "joint": "mean"}, {"metric": "tv", "joint": "sum", "weight": 1e-4}],
    "constraints": {"conditions": "all", "metrics": [{"metric": "overshoot", "joint": "max", "max": 0.2}]},
    "series": {"runs": [5], "best": 2}})");
}

// Everything about a run that the study computed, as JSON.
std::vector<json> rowsOf(db::Database& db, const std::string& name) {
  db::StudyStore store(db);
  const auto rec = store.find(name, "design");
  EXPECT_TRUE(rec.has_value());
  std::vector<json> out;
  for (auto r : store.runs(rec->id)) {
    r.runId.reset();
    out.push_back(runJson(r));
  }
  return out;
}

TEST(Runner, ResultsDoNotDependOnJobsOrSharding) {
  test::TempDir dir;
  const auto st = parseStudy(smallStudy(), library());
  std::vector<json> serial, parallel;
  {
    db::Database db(dir / "one.db");
    RunnerOptions opt;
    opt.jobs = 1;
    const auto r = runStudy(st, library(), db, opt);
    EXPECT_TRUE(r.complete);
    EXPECT_EQ(r.progress.done, 24);
    serial = rowsOf(db, "small");
  }
  {
    db::Database db(dir / "two.db");
    RunnerOptions opt;
    opt.jobs = 3;
    runStudy(st, library(), db, opt);
    parallel = rowsOf(db, "small");
  }
  ASSERT_EQ(serial.size(), 24u);
  EXPECT_EQ(serial, parallel);
  // Three shards into three files give the same rows between them.
  std::vector<json> sharded;
  for (int i = 0; i < 3; ++i) {
    db::Database db(dir / ("shard" + std::to_string(i) + ".db"));
    RunnerOptions opt;
    opt.jobs = 2;
    opt.shard = parseShard(std::to_string(i) + "/3");
    const auto r = runStudy(st, library(), db, opt);
    EXPECT_EQ(r.progress.total, 8);
    EXPECT_FALSE(r.complete);
    for (auto& row : rowsOf(db, "small")) {
      EXPECT_EQ(row["index"].get<long long>() % 3, i);
      sharded.push_back(row);
    }
  }
  std::sort(sharded.begin(), sharded.end(), [](const json& a, const json& b) { return a["index"] < b["index"]; });
  EXPECT_EQ(serial, sharded);
}

TEST(Runner, AnInterruptedStudyContinuesWithoutRedoingFinishedRuns) {
  test::TempDir dir;
  const auto st = parseStudy(smallStudy(), library());
  db::Database db(dir / "s.db");
  std::atomic<bool> stop{false};
  RunnerOptions opt;
  opt.jobs = 2;
  opt.batchSeconds = 0;  // commit every wake-up
  opt.stop = &stop;
  opt.onProgress = [&](const Progress& p) {
    if (p.done >= 3) stop = true;
  };
  const auto first = runStudy(st, library(), db, opt);
  EXPECT_TRUE(first.interrupted);
  EXPECT_LT(first.progress.done, 24);
  EXPECT_GE(first.progress.done, 3);
  db::StudyStore store(db);
  EXPECT_EQ(store.get(first.studyId)->status, "interrupted");

  stop = false;
  opt.onProgress = nullptr;
  const auto second = runStudy(st, library(), db, opt);
  EXPECT_FALSE(second.interrupted);
  EXPECT_TRUE(second.complete);
  EXPECT_EQ(second.progress.ranNow, 24 - first.progress.done) << "finished runs are not run again";
  EXPECT_EQ(store.get(first.studyId)->status, "complete");

  db::Database fresh(dir / "fresh.db");
  RunnerOptions plain;
  plain.jobs = 2;
  runStudy(st, library(), fresh, plain);
  EXPECT_EQ(rowsOf(db, "small"), rowsOf(fresh, "small"));
}

TEST(Runner, AChangedStudyIsNotMixedWithItsOldResults) {
  test::TempDir dir;
  db::Database db(dir / "s.db");
  auto j = smallStudy();
  j["design"]["samples"] = 1;
  runStudy(parseStudy(j, library()), library(), db, {});
  j["duration"] = 0.3;
  try {
    runStudy(parseStudy(j, library()), library(), db, {});
    FAIL() << "a changed study was resumed";
  } catch (const db::DbError& e) {
    EXPECT_NE(std::string(e.what()).find("--replace"), std::string::npos) << e.what();
  }
  RunnerOptions opt;
  opt.replace = true;
  const auto r = runStudy(parseStudy(j, library()), library(), db, opt);
  EXPECT_EQ(r.progress.ranNow, 6);
  for (const auto& row : rowsOf(db, "small")) EXPECT_DOUBLE_EQ(row["t_end"].get<double>(), 0.3);
}

TEST(Runner, RequestedSeriesAreStoredAndMatchTheirRuns) {
  test::TempDir dir;
  const auto st = parseStudy(smallStudy(), library());
  db::Database db(dir / "s.db");
  RunnerOptions opt;
  opt.jobs = 2;
  const auto r = runStudy(st, library(), db, opt);
  db::StudyStore store(db);
  const auto best = store.best(r.studyId, 2);
  ASSERT_EQ(best.size(), 2u);
  EXPECT_EQ(r.seriesStored, best[0] == 5 || best[1] == 5 ? 2 : 3);
  for (long long idx : {5LL, best[0], best[1]}) {
    const auto row = store.run(r.studyId, idx);
    ASSERT_TRUE(row && row->runId) << idx;
    const auto stored = db.getRun(*row->runId);
    ASSERT_TRUE(stored);
    EXPECT_EQ(stored->rows, row->steps + 1);
    // The stored run's metrics are the study row's.
    const auto& m = stored->metrics;
    for (std::size_t j = 0; j < 2; ++j) EXPECT_EQ(m[j]["metrics"]["rmse"], row->metrics["rmse"][j]);
    const auto series = db.loadSeries(*row->runId);
    ASSERT_TRUE(series);
    EXPECT_EQ(static_cast<long long>(series->published()), stored->rows);
  }
  // Rows without a request have no series.
  long long linked = 0;
  for (const auto& row : store.runs(r.studyId)) linked += row.runId.has_value();
  EXPECT_EQ(linked, r.seriesStored);
}

TEST(Runner, FeasibilityNamesWhatFailed) {
  test::TempDir dir;
  auto j = json::parse(R"({"id": "f", "scenario": "ch2-regulation", "controller": "ibsmc", "duration": 0.5,
    "design": {"gains": {"c1": [0.01, 20]}},
    "objectives": [{"metric": "settling_time", "joint": "max"}],
    "constraints": {"metrics": [{"metric": "u_max", "joint": 1, "max": 1e-3}]}})");
  db::Database db(dir / "s.db");
  const auto r = runStudy(parseStudy(j, library()), library(), db, {});
  db::StudyStore store(db);
  const auto rows = store.runs(r.studyId);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_FALSE(rows[0].conditionsHold) << "c1 = 0.01 breaks (2.30)";
  EXPECT_TRUE(rows[1].conditionsHold);
  for (const auto& row : rows) {
    EXPECT_FALSE(row.feasible);
    const std::string why = row.violations.dump();
    EXPECT_NE(why.find("u_max.1 = "), std::string::npos) << why;
    // Never settling within 0.5 s counts as the run's duration.
    ASSERT_TRUE(row.objective);
    EXPECT_LE(*row.objective, 0.5);
  }
  EXPECT_NE(rows[0].violations.dump().find("condition c1_schur (2.30) fails (margin "), std::string::npos)
      << rows[0].violations.dump();
}

TEST(Runner, ExportsHaveOneRowPerRun) {
  test::TempDir dir;
  auto j = smallStudy();
  j["design"]["samples"] = 2;
  db::Database db(dir / "s.db");
  const auto r = runStudy(parseStudy(j, library()), library(), db, {});
  db::StudyStore store(db);
  const auto rec = *store.get(r.studyId);
  std::ostringstream csv, js;
  writeStudyCsv(store, rec, library(), csv);
  writeStudyJson(store, rec, js);
  std::istringstream lines(csv.str());
  std::string header, line;
  std::getline(lines, header);
  EXPECT_EQ(header.rfind("index,point,plant,seed,W,k,m2,noise,status,t_end,conditions_hold,feasible,objective,rmse.mean,tv.sum,", 0), 0u)
      << header;
  int n = 0;
  while (std::getline(lines, line)) ++n;
  EXPECT_EQ(n, 12);
  const auto doc = json::parse(js.str());
  EXPECT_EQ(doc["runs"].size(), 12u);
  EXPECT_EQ(doc["total"], 12);
  EXPECT_EQ(doc["status"], "complete");
}

// Issue 16: on a task-space preset the runs store per-axis metrics too, and
// objectives and constraints may name an axis (or reduce over the axes).
TEST(Runner, TaskSpacePresetsStorePerAxisMetricsThatObjectivesName) {
  test::TempDir dir;
  auto j = json::parse(R"({"id": "axes", "scenario": "ch3-impedance", "controller": "absmc_impedance", "duration": 0.2,
    "design": {"gains": {"W": [5, 10]}},
    "objectives": [{"metric": "rmse", "axis": "z"}, {"metric": "e_peak", "axis": "max", "weight": 0.5}],
    "constraints": {"conditions": "none", "metrics": [{"metric": "e_peak", "axis": 1, "max": 1e-9}]}})");
  const Study study = parseStudy(j, library());
  EXPECT_EQ(study.objectives[0].ref.label(), "rmse.z");
  EXPECT_EQ(study.objectives[1].ref.label(), "e_peak.axes.max");
  EXPECT_EQ(study.constraints.metrics[0].ref.label(), "e_peak.x");
  db::Database db(dir / "s.db");
  const auto r = runStudy(study, library(), db, {});
  ASSERT_TRUE(r.complete);
  db::StudyStore store(db);
  const auto rows = store.runs(r.studyId);
  ASSERT_EQ(rows.size(), 2u);
  const Design design(study, library().get("ch3-impedance"));
  for (const auto& row : rows) {
    ASSERT_EQ(row.axisMetrics.at("rmse").size(), 3u) << row.axisMetrics.dump();
    EXPECT_EQ(row.metrics.at("rmse").size(), 3u) << "the joints' metrics are kept beside the axes'";
    // The oracle: the run's own report (lab::runJson's "axes"), from a fresh run of the same index.
    std::unique_ptr<lab::Run> run;
    const auto again = evaluateRun(study, requestFor(design, row.index, library().get("ch3-impedance")), &run);
    const json doc = lab::runJson(*run, lab::runMetrics(*run));
    ASSERT_EQ(doc.at("axes").size(), 3u);
    for (std::size_t a = 0; a < 3; ++a) {
      EXPECT_EQ(row.axisMetrics.at("rmse")[a], doc["axes"][a]["metrics"]["rmse"]) << "axis " << a;
      EXPECT_EQ(row.axisMetrics.at("e_peak")[a], doc["axes"][a]["metrics"]["e_peak"]) << "axis " << a;
    }
    const double rz = doc["axes"][2]["metrics"]["rmse"].get<double>();
    double peak = 0;
    for (std::size_t a = 0; a < 3; ++a) peak = std::max(peak, doc["axes"][a]["metrics"]["e_peak"].get<double>());
    ASSERT_EQ(row.objectives.size(), 2u);
    EXPECT_EQ(row.objectives[0].get<double>(), rz);
    EXPECT_EQ(row.objectives[1].get<double>(), peak);
    ASSERT_TRUE(row.objective);
    EXPECT_DOUBLE_EQ(*row.objective, rz + 0.5 * peak);
    EXPECT_FALSE(row.feasible);
    EXPECT_NE(row.violations.dump().find("e_peak.x = "), std::string::npos) << row.violations.dump();
    EXPECT_EQ(runJson(row)["axis_metrics"], row.axisMetrics);
  }
  // Joint-space presets store none.
  {
    auto js = smallStudy();
    js["design"]["samples"] = 1;
    js["design"].erase("plants");
    js["design"].erase("seeds");
    js.erase("series");
    const auto jr = runStudy(parseStudy(js, library()), library(), db, {});
    for (const auto& row : store.runs(jr.studyId)) EXPECT_TRUE(row.axisMetrics.empty()) << row.axisMetrics.dump();
  }
  std::ostringstream csv;
  writeStudyCsv(store, *store.get(r.studyId), library(), csv);
  const std::string header = csv.str().substr(0, csv.str().find('\n'));
  EXPECT_NE(header.find(",objective,rmse.z,e_peak.axes.max,"), std::string::npos) << header;
  EXPECT_NE(header.find(",rmse.x,rmse.y,rmse.z,"), std::string::npos) << header;
  EXPECT_NE(header.find(",rmse.1,rmse.2,rmse.3,"), std::string::npos) << header;
}

// Violations show numbers with every digit they have (%.6g showed a bound
// of 100000.0001 as 100000).
TEST(Runner, ViolationsShowBoundsExactly) {
  auto j = json::parse(R"({"id": "digits", "scenario": "ch2-regulation", "controller": "smc", "duration": 0.05,
    "design": {"gains": {"k": [5]}},
    "constraints": {"conditions": "none", "metrics": [{"metric": "tv", "joint": 1, "min": 100000.0001}]}})");
  const Study study = parseStudy(j, library());
  const Design design(study, library().get("ch2-regulation"));
  const auto row = evaluateRun(study, requestFor(design, 0, library().get("ch2-regulation")));
  ASSERT_EQ(row.violations.size(), 1u) << row.violations.dump();
  EXPECT_NE(row.violations[0].get<std::string>().find(" < 100000.0001"), std::string::npos) << row.violations.dump();
}

// The CSV's objective columns carry MetricRef::label(): an axis given by number
// is named as the preset names it ("rmse.z", not "rmse.3"); a metric without
// joint or axis is the maximum over the joints ("u_rms.max").
TEST(Runner, CsvObjectiveColumnsAreTheObjectivesLabels) {
  test::TempDir dir;
  auto j = json::parse(R"({"id": "labels", "scenario": "ch3-impedance", "controller": "absmc_impedance", "duration": 0.05,
    "design": {"gains": {"W": [5]}},
    "objectives": [{"metric": "rmse", "axis": 3}, {"metric": "u_rms"}, {"metric": "e_peak", "axis": "mean"}]})");
  const Study study = parseStudy(j, library());
  db::Database db(dir / "s.db");
  const auto r = runStudy(study, library(), db, {});
  db::StudyStore store(db);
  std::ostringstream csv;
  writeStudyCsv(store, *store.get(r.studyId), library(), csv);
  const std::string header = csv.str().substr(0, csv.str().find('\n'));
  EXPECT_NE(header.find(",objective," + study.objectives[0].ref.label() + "," + study.objectives[1].ref.label() + "," +
                        study.objectives[2].ref.label() + ","),
            std::string::npos)
      << header;
  EXPECT_NE(header.find(",objective,rmse.z,u_rms.max,e_peak.axes.mean,"), std::string::npos) << header;
}

}  // namespace
}  // namespace rl::studies
