// Running a study: the same results whatever --jobs or sharding, resumption
// after an interruption, storage of the requested series, feasibility.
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
  writeStudyCsv(store, rec, csv);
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

}  // namespace
}  // namespace rl::studies
