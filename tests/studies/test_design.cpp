// Sampling and the expansion of a design into runs.
#include "robustlab/studies/design.hpp"
#include "robustlab/studies/sampling.hpp"
#include "study_test_support.hpp"

#include <cmath>
#include <set>

namespace rl::studies {
namespace {

using nlohmann::json;
using test::library;

Dimension range(double lo, double hi, bool log = false) {
  Dimension d;
  d.kind = Dimension::Kind::range;
  d.min = lo;
  d.max = hi;
  d.log = log;
  return d;
}

TEST(Sampling, GridIsEveryCombinationFirstDimensionSlowest) {
  Dimension a, b;
  a.kind = b.kind = Dimension::Kind::values;
  a.values = {1, 2};
  b.values = {10, 20, 30};
  const auto pts = samplePoints({&a, &b}, Sampling::grid, 0, 0);
  ASSERT_EQ(pts.size(), 6u);
  EXPECT_EQ(pts[0], (std::vector<double>{1, 10}));
  EXPECT_EQ(pts[2], (std::vector<double>{1, 30}));
  EXPECT_EQ(pts[5], (std::vector<double>{2, 30}));
}

TEST(Sampling, LogRangesAreEvenlySpacedInTheLog) {
  Dimension d = range(1, 100, true);
  d.steps = 3;
  const auto lv = d.levels();
  EXPECT_EQ(lv.front(), 1);
  EXPECT_NEAR(lv[1], 10, 1e-12);
  EXPECT_EQ(lv.back(), 100);
}

TEST(Sampling, RandomIsDeterministicPerSeedAndInsideItsRange) {
  const Dimension a = range(2, 3), b = range(1e-2, 1e2, true);
  const auto p1 = samplePoints({&a, &b}, Sampling::random, 500, 7);
  const auto p2 = samplePoints({&a, &b}, Sampling::random, 500, 7);
  const auto p3 = samplePoints({&a, &b}, Sampling::random, 500, 8);
  EXPECT_EQ(p1, p2);
  EXPECT_NE(p1, p3);
  double below1 = 0;
  for (const auto& p : p1) {
    EXPECT_GE(p[0], 2);
    EXPECT_LT(p[0], 3);
    EXPECT_GE(p[1], 1e-2);
    EXPECT_LT(p[1], 1e2);
    below1 += p[1] < 1;
  }
  // Log-uniform: half the mass below the geometric middle (1), within 4.5 σ.
  EXPECT_NEAR(below1 / 500, 0.5, 4.5 * std::sqrt(0.25 / 500));
}

TEST(Sampling, LatinHypercubeHasOnePointPerStratumInEveryDimension) {
  const Dimension a = range(0, 1), b = range(-5, 5), c = range(10, 20);
  const int n = 64;
  const auto pts = samplePoints({&a, &b, &c}, Sampling::lhs, n, 3);
  ASSERT_EQ(pts.size(), static_cast<std::size_t>(n));
  for (std::size_t k = 0; k < 3; ++k) {
    const Dimension& d = k == 0 ? a : k == 1 ? b : c;
    std::set<int> strata;
    for (const auto& p : pts) strata.insert(static_cast<int>(std::floor((p[k] - d.min) / (d.max - d.min) * n)));
    EXPECT_EQ(strata.size(), static_cast<std::size_t>(n)) << "dimension " << k;
  }
  EXPECT_EQ(pts, samplePoints({&a, &b, &c}, Sampling::lhs, n, 3));
}

TEST(Sampling, TheNormalQuantileInvertsTheCdf) {
  for (double p : {1e-12, 1e-6, 0.01, 0.02425, 0.3, 0.5, 0.8, 0.99, 1 - 1e-9})
    EXPECT_NEAR(normalCdf(normalQuantile(p)), p, 1e-14 + 1e-12 * p) << p;
  EXPECT_NEAR(normalQuantile(0.975), 1.959963984540054, 1e-12);
  Dimension d;
  d.kind = Dimension::Kind::normal;
  d.mean = 1;
  d.sd = 0.5;
  d.min = 0.8;
  d.max = 1e300;
  for (double u : {0.0, 0.1, 0.5, 0.999}) EXPECT_GE(d.at(u), 0.8);
}

json monteCarlo() {
  return json::parse(R"({"id": "mc", "scenario": "ch2-regulation", "controller": "smc",
    "design": {"sampling": "random", "samples": 3, "seed": 5, "gains": {"k": {"min": 4, "max": 12}, "W[2]": {"min": 50, "max": 150}},
               "plants": {"count": 4, "seed": 9, "vary": {"m2": {"scale": {"uniform": [0.5, 1.5]}},
                                                         "friction.viscous[1]": {"value": [0.1, 0.2]},
                                                         "noise": {"value": 1e-4}}},
               "seeds": 2}})");
}

TEST(Design, RunIndicesAreGainPointThenPlantThenSeed) {
  const auto st = parseStudy(monteCarlo(), library());
  const Design d(st, library().get("ch2-regulation"));
  EXPECT_EQ(d.size(), 3 * 4 * 2);
  const auto k = d.key(2 * 8 + 3 * 2 + 1);
  EXPECT_EQ(k.point, 2);
  EXPECT_EQ(k.plant, 3);
  EXPECT_EQ(k.seed, 2u);
}

TEST(Design, PerJointGainsKeepThePresetsOtherJoints) {
  const auto st = parseStudy(monteCarlo(), library());
  const Design d(st, library().get("ch2-regulation"));
  const auto g = d.gains(1);
  ASSERT_EQ(g.at("W").size(), 2u);
  EXPECT_EQ(g.at("W")[0], 100);  // the preset's W for joint 1
  EXPECT_EQ(g.at("W")[1], d.gainRow(1)[0]);  // axes in name order: W[2], k
  EXPECT_EQ(g.at("k"), std::vector<double>{d.gainRow(1)[1]});
}

TEST(Design, PlantSamplesChangeTheTruePlantOnly) {
  const auto st = parseStudy(monteCarlo(), library());
  const auto& preset = library().get("ch2-regulation");
  const Design d(st, preset);
  const auto s = d.plantScenario(2);
  const auto row = d.plantRow(2);  // friction.viscous[1], m2, noise
  EXPECT_DOUBLE_EQ(s.raw["plant"]["params"]["m2"].get<double>(), 1.8 * row[1]);
  EXPECT_EQ(s.raw["plant"]["friction"]["viscous"], json::array({row[0], 0.0}));
  EXPECT_EQ(s.raw["sensing"]["noise"].get<double>(), 1e-4);
  EXPECT_EQ(s.raw["nominal"], preset.raw["nominal"]);
}

}  // namespace
}  // namespace rl::studies
