// The MATLAB export round trip: the file matio writes is read back by matio
// and by Octave's `load`, and every value compared with the run's own.
#include "report_fixture.hpp"

#include "robustlab/server/mat_export.hpp"

#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>

namespace {

using namespace report_test;

struct MatFile {
  mat_t* m;
  explicit MatFile(const fs::path& p) : m(Mat_Open(p.c_str(), MAT_ACC_RDONLY)) {}
  ~MatFile() {
    if (m) Mat_Close(m);
  }
};

struct Var {
  matvar_t* v;
  explicit Var(matvar_t* x) : v(x) {}
  ~Var() {
    if (v) Mat_VarFree(v);
  }
};

std::vector<double> doublesOf(const matvar_t* v) {
  if (!v || v->class_type != MAT_C_DOUBLE) return {};
  const auto* p = static_cast<const double*>(v->data);
  std::size_t n = 1;
  for (int i = 0; i < v->rank; ++i) n *= v->dims[i];
  return std::vector<double>(p, p + n);
}

std::string textOf(const matvar_t* v) {
  if (!v || v->class_type != MAT_C_CHAR) return "<not text>";
  std::string out;
  const std::size_t n = v->dims[0] * v->dims[1];
  if (v->data_type == MAT_T_UINT16 || v->data_type == MAT_T_UTF16) {
    const auto* p = static_cast<const std::uint16_t*>(v->data);
    for (std::size_t i = 0; i < n; ++i) out += p[i] < 128 ? static_cast<char>(p[i]) : '?';
  } else {
    out.assign(static_cast<const char*>(v->data), n);
  }
  return out;
}

struct MatRun {
  TempDir dir;
  StoredRun run;
  fs::path file;
  MatRun() {
    rl::lab::ScenarioLibrary lib;
    const auto& s = lib.get("ch2-regulation");
    run = runPreset(s, 42, 0.5, "ibsmc", {{"k", {8, 9}}});
    run.detail["events"].push_back({{"t", 0.25}, {"name", "W"}, {"old", {100, 100}}, {"new", {80, 90}}});
    run.detail["report_notes"] = "first try";
    file = dir.path / "run-42.mat";
    rl::server::writeRunMat(file, run.report(), &s);
  }
};

TEST(MatExport, NamesAreMatlabIdentifiers) {
  EXPECT_EQ(rl::server::matlabName("q1"), "q1");
  EXPECT_EQ(rl::server::matlabName("s_x.."), "s_x__");
  EXPECT_EQ(rl::server::matlabName("1a"), "x1a");
  EXPECT_EQ(rl::server::matlabName(""), "x");
}

TEST(MatExport, MatioReadsBackEveryValue) {
  MatRun m;
  MatFile f(m.file);
  ASSERT_NE(f.m, nullptr);
  EXPECT_EQ(Mat_GetVersion(f.m), MAT_FT_MAT5);
  const auto& rec = m.run.run->recorder();
  // Every channel, as a named column vector, bit for bit.
  for (std::size_t c = 0; c < rec.channelCount(); ++c) {
    const auto& name = rec.channels()[c].name;
    Var v(Mat_VarRead(f.m, rl::server::matlabName(name).c_str()));
    ASSERT_NE(v.v, nullptr) << name;
    EXPECT_EQ(v.v->dims[0], rec.published()) << name;
    EXPECT_EQ(v.v->dims[1], 1u) << name;
    const auto got = doublesOf(v.v);
    ASSERT_EQ(got.size(), rec.published()) << name;
    for (std::size_t r = 0; r < got.size(); ++r)
      ASSERT_TRUE(got[r] == rec.at(r, c) || (std::isnan(got[r]) && std::isnan(rec.at(r, c)))) << name << "[" << r << "]";
  }
  // Gains at the start and at the end.
  Var params(Mat_VarRead(f.m, "params"));
  ASSERT_NE(params.v, nullptr);
  EXPECT_EQ(doublesOf(Mat_VarGetStructFieldByName(params.v, "k", 0)), (std::vector<double>{8, 9}));
  EXPECT_EQ(doublesOf(Mat_VarGetStructFieldByName(params.v, "W", 0)), (std::vector<double>{100, 100}));
  Var pend(Mat_VarRead(f.m, "params_end"));
  EXPECT_EQ(doublesOf(Mat_VarGetStructFieldByName(pend.v, "W", 0)), (std::vector<double>{80, 90}));
  // Events.
  Var events(Mat_VarRead(f.m, "events"));
  ASSERT_NE(events.v, nullptr);
  ASSERT_EQ(events.v->dims[1], 1u);
  EXPECT_EQ(doublesOf(Mat_VarGetStructFieldByName(events.v, "t", 0)), (std::vector<double>{0.25}));
  EXPECT_EQ(textOf(Mat_VarGetStructFieldByName(events.v, "name", 0)), "W");
  EXPECT_EQ(doublesOf(Mat_VarGetStructFieldByName(events.v, "new", 0)), (std::vector<double>{80, 90}));
  // Metrics per joint, NaN with a reason where undefined.
  Var metrics(Mat_VarRead(f.m, "metrics"));
  ASSERT_NE(metrics.v, nullptr);
  const auto& joints = m.run.detail["metrics"];
  for (const auto& j : joints) {
    matvar_t* jm = Mat_VarGetStructFieldByName(metrics.v, rl::server::matlabName(j["name"]).c_str(), 0);
    ASSERT_NE(jm, nullptr);
    for (const auto& [k, v] : j["metrics"].items()) {
      const auto got = doublesOf(Mat_VarGetStructFieldByName(jm, k.c_str(), 0));
      ASSERT_EQ(got.size(), 1u) << k;
      if (v.is_number()) {
        EXPECT_EQ(got[0], v.get<double>()) << k;
      } else {
        EXPECT_TRUE(std::isnan(got[0])) << k;
      }
    }
  }
  Var run(Mat_VarRead(f.m, "run"));
  EXPECT_EQ(textOf(Mat_VarGetStructFieldByName(run.v, "controller", 0)), "ibsmc");
  EXPECT_EQ(textOf(Mat_VarGetStructFieldByName(run.v, "notes", 0)), "first try");
  EXPECT_EQ(doublesOf(Mat_VarGetStructFieldByName(run.v, "id", 0)), (std::vector<double>{42}));
  Var channels(Mat_VarRead(f.m, "channels"));
  EXPECT_EQ(textOf(Mat_VarGetStructFieldByName(Mat_VarGetStructFieldByName(channels.v, "tau1", 0), "unit", 0)), "N?m");
}

TEST(MatExport, OctaveLoadsItWithTheSameValues) {
  if (!haveTool("octave-cli")) GTEST_SKIP() << "needs Octave (Debian octave) for the MATLAB-compatibility check";
  MatRun m;
  const auto& rec = m.run.run->recorder();
  const int q1 = rec.channelIndex("q1"), tau2 = rec.channelIndex("tau2"), s1 = rec.channelIndex("s1");
  ASSERT_GE(q1, 0);
  ASSERT_GE(s1, 0);
  const fs::path out = m.dir.path / "octave.txt";
  const std::string script =
      "load('" + m.file.string() + "'); "
      "printf('%d %d\\n', numel(t), columns(q1)); "
      "printf('%.17g %.17g %.17g %.17g\\n', q1(end), tau2(100), s1(end), sum(t)); "
      "printf('%.17g %.17g %.17g\\n', params.k(2), params_end.W(1), events(1).t); "
      "printf('%s %s %s\\n', run.controller, run.scenario, events(1).name); "
      "printf('%.17g\\n', metrics.(fieldnames(metrics){1}).rmse); "
      "printf('%d\\n', numel(conditions));";
  ASSERT_EQ(sh("octave-cli --no-gui --norc --quiet --eval \"" + script + "\" > '" + out.string() + "' 2>&1"), 0)
      << readFile(out);
  std::istringstream in(readFile(out));
  std::size_t n = 0, cols = 0;
  in >> n >> cols;
  EXPECT_EQ(n, rec.published());
  EXPECT_EQ(cols, 1u);
  double a, b, c, d;
  in >> a >> b >> c >> d;
  EXPECT_EQ(a, rec.at(rec.published() - 1, static_cast<std::size_t>(q1)));
  EXPECT_EQ(b, rec.at(99, static_cast<std::size_t>(tau2)));
  EXPECT_EQ(c, rec.at(rec.published() - 1, static_cast<std::size_t>(s1)));
  double sum = 0;
  for (std::size_t r = 0; r < rec.published(); ++r) sum += rec.at(r, 0);
  EXPECT_NEAR(d, sum, 1e-9 * sum);
  double k2, w1, te;
  in >> k2 >> w1 >> te;
  EXPECT_EQ(k2, 9);
  EXPECT_EQ(w1, 80);
  EXPECT_EQ(te, 0.25);
  std::string controller, scenario, name;
  in >> controller >> scenario >> name;
  EXPECT_EQ(controller, "ibsmc");
  EXPECT_EQ(scenario, "ch2-regulation");
  EXPECT_EQ(name, "W");
  double rmse;
  in >> rmse;
  EXPECT_EQ(rmse, m.run.detail["metrics"][0]["metrics"]["rmse"].get<double>());
  std::size_t conds = 0;
  in >> conds;
  EXPECT_EQ(conds, m.run.detail["conditions"].size());
}

}  // namespace
