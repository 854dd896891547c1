// Task-space runs (ch3-impedance: the tool position x tracks x_d, the contact
// force is recorded) in the reports: the per-axis metrics as labd stores them
// (entries with "space": "task" after the joints'), the x / x_d, e_x and force
// figures named by axis, the comparison's per-axis tables, and the MATLAB
// file's axes struct and x1, xd1, ex1, f1 vectors.
#include "report_fixture.hpp"
#include "text.hpp"

#include "robustlab/server/mat_export.hpp"

#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>

namespace {

using namespace report_test;
using rl::server::ReportRun;

const char* kTask = "ch3-impedance";

StoredRun taskRun(long long id, rl::ctrl::ParamValues params = {}) {
  rl::lab::ScenarioLibrary lib;
  return runPreset(lib.get(kTask), id, 0.6, "", std::move(params));
}

std::string between(const std::string& h, const std::string& from, const std::string& to) {
  const auto a = h.find(from);
  if (a == std::string::npos) return {};
  const auto b = h.find(to, a + from.size());
  return h.substr(a, b == std::string::npos ? std::string::npos : b - a);
}

TEST(TaskSpaceReports, StoredMetricsHoldTheAxesAfterTheJoints) {
  const auto r = taskRun(1);
  const auto& m = r.detail["metrics"];
  ASSERT_TRUE(m.is_array());
  std::size_t axes = 0;
  for (const auto& e : m) axes += e.value("space", std::string()) == "task";
  rl::lab::ScenarioLibrary lib;
  EXPECT_EQ(axes, lib.get(kTask).axisNames.size());
  EXPECT_EQ(m.back().value("space", std::string()), "task");
  EXPECT_EQ(m.back().value("unit", std::string()), "m");
  EXPECT_EQ(m.back().value("effort_unit", std::string()), "N");
}

TEST(TaskSpaceReports, RunReportShowsPerAxisMetricsAndTaskFigures) {
  rl::lab::ScenarioLibrary lib;
  const auto& s = lib.get(kTask);
  const auto r = taskRun(5);
  const auto h = rl::server::runReportHtml(r.report(), &s);
  // The per-axis table comes first, in m (errors) and N (the contact force as the effort).
  const auto axes = between(h, "data-metrics=\"axes\"", "</table>");
  ASSERT_FALSE(axes.empty()) << "no per-axis metrics table";
  for (const auto& a : s.axisNames) EXPECT_NE(axes.find(">axis " + a + "<"), std::string::npos) << a;
  const auto rmse = between(axes, "data-metric=\"rmse\"", "</tr>");
  ASSERT_FALSE(rmse.empty());
  EXPECT_NE(rmse.find("[m]"), std::string::npos) << rmse;
  // The value printed is the stored one of the first axis.
  const json* firstAxis = nullptr;
  for (const auto& e : r.detail["metrics"])
    if (e.value("space", std::string()) == "task" && !firstAxis) firstAxis = &e;
  ASSERT_NE(firstAxis, nullptr);
  EXPECT_NE(rmse.find(rl::server::report::num((*firstAxis)["metrics"]["rmse"].get<double>())), std::string::npos) << rmse;
  EXPECT_NE(between(axes, "data-metric=\"tv\"", "</tr>").find("[N]"), std::string::npos);
  // The joints' table follows, with the joints' effort.
  const auto joints = between(h, "data-metrics=\"joints\"", "</table>");
  ASSERT_FALSE(joints.empty());
  EXPECT_NE(joints.find(">joint " + s.jointNames[0] + "<"), std::string::npos);
  EXPECT_EQ(joints.find(">axis "), std::string::npos);
  // Figures: x against x_d per axis, named by the axis; e_x and the force overlaid.
  EXPECT_NE(h.find("data-figure=\"x:0\""), std::string::npos);
  EXPECT_NE(h.find("Axis 1 (" + s.axisNames[0] + "): tool position x1 and its reference xd1"), std::string::npos);
  EXPECT_NE(h.find("data-figure=\"e_x:m\""), std::string::npos);
  EXPECT_NE(h.find("data-figure=\"force:N\""), std::string::npos);
  EXPECT_NE(h.find("xd1 reference"), std::string::npos);
  EXPECT_NE(h.find("ex1 (" + s.axisNames[0] + ")"), std::string::npos);
  EXPECT_EQ(h.find(">nan<"), std::string::npos);
}

TEST(TaskSpaceReports, ComparisonHasAxisTablesWithTheBestMarked) {
  rl::lab::ScenarioLibrary lib;
  const auto& s = lib.get(kTask);
  std::vector<StoredRun> runs;
  runs.push_back(taskRun(11));
  const auto& p = runs[0].detail["params"];
  // A second run with the first gain doubled: its axis metrics differ.
  const std::string g = p.begin().key();
  std::vector<double> doubled;
  for (const auto& x : p[g]) doubled.push_back(2 * x.get<double>());
  runs.push_back(taskRun(12, {{g, doubled}}));
  std::vector<ReportRun> rr;
  for (const auto& r : runs) rr.push_back(r.report());
  const auto h = rl::server::compareReportHtml(rr, [&](const std::string& id) { return lib.find(id); });
  for (const auto& a : s.axisNames) {
    const auto table = between(h, "data-metrics=\"axis:" + a + "\"", "</table>");
    ASSERT_FALSE(table.empty()) << "no comparison table of axis " << a;
    EXPECT_NE(table.find("Axis " + a + " (task space)"), std::string::npos);
    const auto rmse = between(table, "data-metric=\"rmse\"", "</tr>");
    EXPECT_NE(rmse.find("[m]"), std::string::npos) << rmse;
    EXPECT_NE(rmse.find("★"), std::string::npos) << rmse;
    EXPECT_NE(rmse.find("×"), std::string::npos) << rmse;
  }
  EXPECT_NE(h.find("data-metrics=\"joint:" + s.jointNames[0] + "\""), std::string::npos);
  EXPECT_EQ(h.find("Joint " + s.axisNames[0] + "<"), std::string::npos);  // an axis is not a joint
  // Both runs overlaid in the per-axis figures.
  const auto fig = between(h, "data-figure=\"x:0\"", "</figure>");
  ASSERT_FALSE(fig.empty());
  EXPECT_NE(fig.find("run 11"), std::string::npos);
  EXPECT_NE(fig.find("run 12"), std::string::npos);
}

struct MatVar {
  matvar_t* v;
  explicit MatVar(matvar_t* x) : v(x) {}
  ~MatVar() {
    if (v) Mat_VarFree(v);
  }
};

double scalarOf(const matvar_t* v) {
  if (!v || v->class_type != MAT_C_DOUBLE) return -12345;
  return *static_cast<const double*>(v->data);
}

TEST(TaskSpaceReports, MatlabFileHasTheAxesAndTheTaskChannels) {
  rl::lab::ScenarioLibrary lib;
  const auto& s = lib.get(kTask);
  const auto r = taskRun(21);
  TempDir dir;
  const fs::path file = dir.path / "task.mat";
  rl::server::writeRunMat(file, r.report(), &s);
  mat_t* mat = Mat_Open(file.c_str(), MAT_ACC_RDONLY);
  ASSERT_NE(mat, nullptr);
  const auto& rec = r.run->recorder();
  for (const char* name : {"x1", "xd1", "ex1", "f1"}) {
    const int c = rec.channelIndex(name);
    ASSERT_GE(c, 0) << name;
    MatVar v(Mat_VarRead(mat, name));
    ASSERT_NE(v.v, nullptr) << name;
    ASSERT_EQ(v.v->dims[0], rec.published()) << name;
    const auto* d = static_cast<const double*>(v.v->data);
    EXPECT_EQ(d[rec.published() - 1], rec.at(rec.published() - 1, static_cast<std::size_t>(c))) << name;
  }
  MatVar axes(Mat_VarRead(mat, "axes")), metrics(Mat_VarRead(mat, "metrics"));
  ASSERT_NE(axes.v, nullptr);
  ASSERT_NE(metrics.v, nullptr);
  for (const auto& e : r.detail["metrics"]) {
    const bool task = e.value("space", std::string()) == "task";
    const std::string n = rl::server::matlabName(e["name"].get<std::string>());
    matvar_t* in = Mat_VarGetStructFieldByName(task ? axes.v : metrics.v, n.c_str(), 0);
    ASSERT_NE(in, nullptr) << (task ? "axes." : "metrics.") << n;
    for (const auto& [k, v] : e["metrics"].items()) {
      const double got = scalarOf(Mat_VarGetStructFieldByName(in, k.c_str(), 0));
      if (v.is_number()) {
        EXPECT_EQ(got, v.get<double>()) << n << "." << k;
      } else {
        EXPECT_TRUE(std::isnan(got)) << n << "." << k;
      }
    }
    // An axis is not in the joints' struct.
    if (task) {
      EXPECT_EQ(Mat_VarGetStructFieldByName(metrics.v, n.c_str(), 0), nullptr) << n;
    }
  }
  Mat_Close(mat);
}

}  // namespace
