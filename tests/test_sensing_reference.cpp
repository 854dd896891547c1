// Sensing (noise, quantisation, pseudo-differentiator) and references.
#include "robustlab/sim/reference.hpp"
#include "robustlab/sim/sensing.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace rl::sim;

namespace {

TEST(Sensor, UniformNoiseIsBoundedSeededAndZeroMean) {
  SensingConfig c;
  c.noise = 1e-4;
  c.seed = 7;
  Sensor s(2, 1e-3, c), s2(2, 1e-3, c);
  Measurement m{Vec::Zero(2), Vec::Zero(2), Vec::Zero(2)}, m2 = m;
  const Vec q = Vec::Constant(2, 0.5);
  s.reset(q, Vec::Zero(2));
  s2.reset(q, Vec::Zero(2));
  double sum = 0, maxDev = 0;
  for (int k = 0; k < 20000; ++k) {
    s.measure(q, Vec::Zero(2), m);
    s2.measure(q, Vec::Zero(2), m2);
    ASSERT_EQ(m.q, m2.q);  // same seed, same numbers
    sum += m.q[0] - 0.5;
    maxDev = std::max(maxDev, std::abs(m.q[0] - 0.5));
  }
  EXPECT_LE(maxDev, 1e-4);
  EXPECT_GT(maxDev, 0.9e-4);
  EXPECT_NEAR(sum / 20000, 0.0, 3e-6);
}

TEST(Sensor, QuantisationRoundsToTheStep) {
  SensingConfig c;
  c.quantum = 5.12e-3;
  Sensor s(1, 1e-3, c);
  Measurement m{Vec::Zero(1), Vec::Zero(1), Vec::Zero(1)};
  s.reset(Vec::Zero(1), Vec::Zero(1));
  s.measure(Vec::Constant(1, 0.0126), Vec::Zero(1), m);
  EXPECT_NEAR(m.q[0], 2 * 5.12e-3, 1e-15);
}

TEST(Sensor, PseudoDifferentiatorTracksARampAndFiltersLikeItsTransferFunction) {
  SensingConfig c;
  c.velocity = VelocitySource::pseudo_differentiator;
  c.filterT = 0.01;
  const double Ts = 1e-3;
  Sensor s(1, Ts, c);
  Measurement m{Vec::Zero(1), Vec::Zero(1), Vec::Zero(1)};
  s.reset(Vec::Zero(1), Vec::Zero(1));
  for (int k = 0; k <= 1000; ++k) s.measure(Vec::Constant(1, 2.0 * k * Ts), Vec::Zero(1), m);
  EXPECT_NEAR(m.qd[0], 2.0, 1e-9);   // ramp slope after the transient
  EXPECT_NEAR(m.qdd[0], 0.0, 1e-6);  // and no acceleration
  // Sine at ω: gain ω / sqrt(1 + (Tω)²) of a/(Ta + 1).
  const double w = 20;
  Sensor s2(1, Ts, c);
  s2.reset(Vec::Zero(1), Vec::Constant(1, w));
  double peak = 0;
  for (int k = 0; k <= 5000; ++k) {
    s2.measure(Vec::Constant(1, std::sin(w * k * Ts)), Vec::Zero(1), m);
    if (k > 3000) peak = std::max(peak, std::abs(m.qd[0]));
  }
  EXPECT_NEAR(peak, w / std::sqrt(1 + 0.01 * 0.01 * w * w), 0.01 * w);
}

// Issue 17 #4: a filter at rest on q0 gave (2T − Ts)/(2T + Ts) q̇(0) as the
// first estimate (3.567 instead of 3.75 rad/s with T = 10 ms, Ts = 0.5 ms).
TEST(Sensor, FirstVelocityEstimateIsTheInitialVelocity) {
  SensingConfig c;
  c.velocity = VelocitySource::pseudo_differentiator;
  c.filterT = 0.01;
  const double Ts = 5e-4, v0 = 3.75;
  Sensor s(1, Ts, c);
  Measurement m{Vec::Zero(1), Vec::Zero(1), Vec::Zero(1)};
  s.reset(Vec::Constant(1, 0.2), Vec::Constant(1, v0));
  s.measure(Vec::Constant(1, 0.2), Vec::Constant(1, v0), m);
  EXPECT_DOUBLE_EQ(m.qd[0], v0);
  EXPECT_EQ(m.qdd[0], 0.0);
  // A constant velocity is estimated exactly from the first sample on.
  for (int k = 1; k <= 50; ++k) {
    s.measure(Vec::Constant(1, 0.2 + v0 * k * Ts), Vec::Constant(1, v0), m);
    ASSERT_NEAR(m.qd[0], v0, 1e-9) << "k = " << k;
    ASSERT_NEAR(m.qdd[0], 0.0, 1e-6) << "k = " << k;
  }
  // Also for T < Ts/2, where the filter's pole (2T − Ts)/(2T + Ts) is negative.
  c.filterT = 1e-4;
  Sensor f(1, Ts, c);
  f.reset(Vec::Zero(1), Vec::Constant(1, -2.0));
  f.measure(Vec::Zero(1), Vec::Constant(1, -2.0), m);
  EXPECT_DOUBLE_EQ(m.qd[0], -2.0);
}

TEST(Reference, AnalyticDerivativesMatchFiniteDifferences) {
  JointReference r;
  r.terms = {{ReferenceTerm::Kind::constant, 1.25},
             {ReferenceTerm::Kind::exp, -1.4, -1.0},
             {ReferenceTerm::Kind::exp, 0.35, -4.0},
             {ReferenceTerm::Kind::sine, 1.8, 2.0, std::numbers::pi / 2}};
  double a[4], b[4], c0[4];
  const double t = 0.7, h = 1e-5;
  r.evaluate(t, c0);
  for (int order = 0; order < 3; ++order) {
    r.evaluate(t + h, a);
    r.evaluate(t - h, b);
    EXPECT_NEAR((a[order] - b[order]) / (2 * h), c0[order + 1], 1e-6 * (1 + std::abs(c0[order + 1])));
  }
  // (4.41) at t = 0: 1.25 − 7/5 + 7/20 = 0.2.
  JointReference z;
  z.terms = {{ReferenceTerm::Kind::constant, 1.25}, {ReferenceTerm::Kind::exp, -1.4, -1.0}, {ReferenceTerm::Kind::exp, 0.35, -4.0}};
  z.evaluate(0, a);
  EXPECT_NEAR(a[0], 0.2, 1e-15);
}

TEST(Reference, StepsHappenAtTheirTimes) {
  JointReference r;
  r.terms = {{ReferenceTerm::Kind::step, 1.0, 0, 0, 1.0}};
  double v[4];
  r.evaluate(0.999, v);
  EXPECT_EQ(v[0], 0.0);
  r.evaluate(1.0, v);
  EXPECT_EQ(v[0], 1.0);
  EXPECT_EQ(r.stepTimes(), std::vector<double>{1.0});
}

}  // namespace
