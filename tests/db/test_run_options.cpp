// What a run was asked for and what its metrics are measured in, as stored: the ideal
// flag and the preset variant (migration 0012-run-ideal-variant, so that "Run again"
// repeats a run exactly), each metric entry's space and units (migration
// 0006-metric-units) with its index in its space, also carried over for runs stored before
// (0013-metric-space-index), and the history's
// sort by a metric that never mixes joint and task-space entries or units.
#include "robustlab/db/database.hpp"
#include "robustlab/db/history.hpp"
#include "robustlab/db/migrations.hpp"
#include "robustlab/db/sqlite.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using rl::db::Database;
using rl::db::RunRecord;

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "rl-db-XXXXXX").string();
    path = mkdtemp(tmpl.data());
  }
  ~TempDir() { fs::remove_all(path); }
};

json entry(const std::string& name, const std::string& space, const std::string& unit, const std::string& effort,
           double rmse, double uMax) {
  return {{"name", name},
          {"space", space},
          {"unit", unit},
          {"effort_unit", effort},
          {"metrics", {{"rmse", rmse}, {"u_max", uMax}}},
          {"reasons", json::object()}};
}

long long storeRun(Database& db, const std::string& scenario, json joints, json metrics, bool ideal = false,
                   const std::string& variant = "") {
  RunRecord r;
  r.scenario = scenario;
  r.controller = "c";
  r.createdAt = rl::db::isoNow();
  r.joints = std::move(joints);
  r.ideal = ideal;
  r.variant = variant;
  r.id = db.createRun(r);
  r.status = "completed";
  r.endedAt = rl::db::isoNow();
  r.metrics = std::move(metrics);
  rl::lab::Recorder rec({{"t", "s", "time", -1, ""}}, 1);
  db.storeRun(r, rec, 0);
  return r.id;
}

std::vector<long long> sorted(Database& db, rl::db::HistoryQuery q) {
  long long total = 0;
  q.ascending = false;
  return rl::db::historyIds(db, q, &total);
}

TEST(RunStore, IdealVariantAndMetricUnitsRoundTrip) {
  TempDir dir;
  Database db(dir.path / "runs.db");
  const json joints = {"joint1", "joint4", "joint7"};
  const json metrics = {entry("joint1", "joint", "rad", "N·m", 0.1, 30), entry("joint4", "joint", "rad", "N·m", 0.2, 40),
                        entry("joint7", "joint", "rad", "N·m", 0.3, 50), entry("x", "task", "m", "N", 0.01, 5),
                        entry("y", "task", "m", "N", 0.02, 0), entry("z", "task", "m", "N", 0.03, 26)};
  const long long id = storeRun(db, "ch3-impedance", joints, metrics, true, "constant_c2");
  const auto r = db.getRun(id, true);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->ideal);
  EXPECT_EQ(r->variant, "constant_c2");
  ASSERT_EQ(r->metrics.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(r->metrics[i].at("name"), metrics[i].at("name"));
    EXPECT_EQ(r->metrics[i].at("space"), metrics[i].at("space")) << i;
    EXPECT_EQ(r->metrics[i].at("unit"), metrics[i].at("unit")) << i;
    EXPECT_EQ(r->metrics[i].at("effort_unit"), metrics[i].at("effort_unit")) << i;
  }
  const long long plain = storeRun(db, "ch2-regulation", {"q1", "q2"}, {entry("q1", "joint", "rad", "N·m", 1, 1)});
  EXPECT_FALSE(db.getRun(plain, false)->ideal);
  EXPECT_EQ(db.getRun(plain, false)->variant, "");
}

TEST(RunStore, RunsStoredBeforeTheUnitMigrationGetTheirUnits) {
  TempDir dir;
  const auto file = dir.path / "old.db";
  {
    // The schema up to 0004-run-annotations, with a task-space run and a cart-pendulum run
    // stored as labd stored them then (no units in the metrics table).
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(file.c_str(), &raw), SQLITE_OK);
    rl::db::exec(raw, "CREATE TABLE schema_migrations (name TEXT PRIMARY KEY, applied_at TEXT NOT NULL)");
    for (const auto& m : rl::db::migrations()) {
      rl::db::exec(raw, m.sql);
      rl::db::exec(raw, ("INSERT INTO schema_migrations VALUES ('" + std::string(m.name) + "', 'x')").c_str());
      if (std::string(m.name) == "0004-run-annotations") break;
    }
    rl::db::exec(raw,
                 "INSERT INTO runs (id, scenario, controller, status, mode, speed, seed, duration, ts, created_at, "
                 "channels, joints, conditions) VALUES (1,'ch3-impedance','absmc_impedance','completed','fast',1,1,1,"
                 "1e-4,'2026-01-01T00:00:00.000Z','[]','[\"joint1\",\"joint4\",\"joint7\"]','[]'),"
                 "(2,'ch2-cartpole-matched','ibsmc_cartpole','completed','fast',1,1,1,5e-4,"
                 "'2026-01-01T00:00:00.000Z','[]','[\"y\",\"theta\"]','[]')");
    rl::db::exec(raw,
                 "INSERT INTO metrics (run_id, joint, joint_name, metric, value) VALUES "
                 "(1,0,'joint1','u_max',30),(1,1,'joint4','u_max',40),(1,2,'joint7','u_max',50),"
                 "(1,3,'x','u_max',5),(1,4,'y','u_max',0),(1,5,'z','u_max',26),"
                 "(2,0,'y','u_max',50),(2,1,'theta','u_max',0)");
    sqlite3_close(raw);
  }
  Database db(file);
  const auto task = db.getRun(1, true)->metrics;
  ASSERT_EQ(task.size(), 6u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(task[i].at("space"), "joint") << i;
    EXPECT_EQ(task[i].at("unit"), "rad") << i;
    EXPECT_EQ(task[i].at("effort_unit"), "N·m") << i;
  }
  for (int i = 3; i < 6; ++i) {
    EXPECT_EQ(task[i].at("space"), "task") << i;
    EXPECT_EQ(task[i].at("unit"), "m") << i;
    EXPECT_EQ(task[i].at("effort_unit"), "N") << i;
  }
  const auto cart = db.getRun(2, true)->metrics;
  ASSERT_EQ(cart.size(), 2u);
  EXPECT_EQ(cart[0].at("unit"), "m");
  EXPECT_EQ(cart[0].at("effort_unit"), "N");
  EXPECT_EQ(cart[1].at("unit"), "rad");
  EXPECT_EQ(cart[1].at("effort_unit"), "N·m");
  // the task axes count from 0 within their space
  rl::db::HistoryQuery q;
  q.sort = "u_max";
  q.space = "task";
  q.joint = 2;  // z
  EXPECT_EQ(sorted(db, q), std::vector<long long>({1, 2}));
}

TEST(History, SortByAMetricNeverMixesSpacesOrUnits) {
  TempDir dir;
  Database db(dir.path / "h.db");
  // a: torques up to 50 N·m, contact forces up to 26 N; b: torques up to 10 N·m, forces up to 90 N
  const long long a = storeRun(db, "ch3-impedance", {"joint1", "joint4", "joint7"},
                               {entry("joint1", "joint", "rad", "N·m", 0, 50), entry("joint4", "joint", "rad", "N·m", 0, 1),
                                entry("joint7", "joint", "rad", "N·m", 0, 1), entry("x", "task", "m", "N", 0.01, 5),
                                entry("y", "task", "m", "N", 0.02, 0), entry("z", "task", "m", "N", 0.03, 26)});
  const long long b = storeRun(db, "ch3-impedance", {"joint1", "joint4", "joint7"},
                               {entry("joint1", "joint", "rad", "N·m", 0, 10), entry("joint4", "joint", "rad", "N·m", 0, 1),
                                entry("joint7", "joint", "rad", "N·m", 0, 1), entry("x", "task", "m", "N", 0.01, 90),
                                entry("y", "task", "m", "N", 0.02, 0), entry("z", "task", "m", "N", 0.03, 2)});
  // c: the cart (m, N) pushes 70 N; its pendulum (rad, N·m) sees none
  const long long c = storeRun(db, "ch2-cartpole-matched", {"y", "theta"},
                               {entry("y", "joint", "m", "N", 0.5, 70), entry("theta", "joint", "rad", "N·m", 0.1, 0)});
  rl::db::HistoryQuery q;
  q.sort = "u_max";
  // joints (the default space), in rad: a 50, b 10; the cart's pendulum 0
  q.unit = "rad";
  EXPECT_EQ(sorted(db, q), std::vector<long long>({a, b, c}));
  // task axes: b's 90 N before a's 26 N; the cart-pendulum has none (last)
  q.space = "task";
  q.unit = "m";
  EXPECT_EQ(sorted(db, q), std::vector<long long>({b, a, c}));
  // joints in m: only the cart
  q.space = "joint";
  EXPECT_EQ(sorted(db, q).front(), c);
  // one entry of a space: axis z (index 2 of the task space)
  q.space = "task";
  q.unit.clear();
  q.joint = 2;
  EXPECT_EQ(sorted(db, q), std::vector<long long>({a, b, c}));
}

}  // namespace
