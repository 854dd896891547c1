// abftsmc: adaptive backstepping fast terminal SMC with time-delay estimation, (4.3)–(4.25).
#include "ch34_test_support.hpp"

#include "robustlab/controllers/abftsmc.hpp"

#include <gtest/gtest.h>

using namespace rl;
using ch34::Inputs;
using ch34::Vec;

namespace {
std::unique_ptr<ctrl::Controller> make(const ctrl::ParamValues& p = {}, double limit = INFINITY) {
  return ctrl::makeController("abftsmc", ch34::context(1e-3, limit), p);
}
}  // namespace

TEST(Abftsmc, DefaultsAreSection43) {
  const auto p = make()->params();
  EXPECT_DOUBLE_EQ(p.at("beta")[0], 1.5);
  EXPECT_DOUBLE_EQ(p.at("delta")[0], 5.0 / 7.0);
  EXPECT_DOUBLE_EQ(p.at("c1")[0], 3);
  EXPECT_DOUBLE_EQ(p.at("W")[0], 1);
  EXPECT_DOUBLE_EQ(p.at("Gamma")[0], 10);
  EXPECT_DOUBLE_EQ(p.at("eps")[0], 0.1);
  EXPECT_DOUBLE_EQ(p.at("rho")[0], 0.3);
  EXPECT_DOUBLE_EQ(p.at("delay_steps")[0], 1);
}

TEST(Abftsmc, PrintedDeltaFiveSeventhsFailsOneLessThanDeltaLessThanTwo) {
  const auto cs = make({{"Mbar", {0.5, 0.1}}})->conditions();
  const auto* d = ch34::findCondition(cs, "delta_range");
  ASSERT_NE(d, nullptr);
  EXPECT_FALSE(d->holds);
  EXPECT_NEAR(d->margin, 5.0 / 7.0 - 1.0, 1e-12);
  EXPECT_TRUE(ch34::findCondition(cs, "rho_range")->holds);
  EXPECT_TRUE(ch34::findCondition(cs, "tde_contraction")->holds);
  // δ = 1.1 (Section 5.6) satisfies every condition.
  const auto ok = make({{"delta", {1.1}}, {"Mbar", {0.5, 0.1}}})->conditions();
  EXPECT_TRUE(ch34::allHold(ok));
  EXPECT_NEAR(ch34::findCondition(ok, "delta_range")->margin, 0.1, 1e-12);
}

TEST(Abftsmc, RhoAndTdeAndDelayConditionsFailWhenBroken) {
  EXPECT_FALSE(ch34::findCondition(make({{"rho", {1.2}}})->conditions(), "rho_range")->holds);
  // M̄ above twice the smallest inertia (m22 = m2 l2² + J2 = 5.96 kg·m²): TDE does not contract.
  const auto big = make({{"delta", {1.1}}, {"Mbar", {0.5, 13}}})->conditions();
  const auto* tde = ch34::findCondition(big, "tde_contraction");
  EXPECT_FALSE(tde->holds);
  EXPECT_LT(tde->margin, 0);
  // delay_steps is an integer parameter (issue 17 #9): a fraction is refused when set, not only flagged.
  try {
    make({{"delay_steps", {2.5}}});
    ADD_FAILURE() << "delay_steps = 2.5 was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("'delay_steps' = 2.5 is not a whole number"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(make({{"delay_steps", {3}}}));
}

TEST(Abftsmc, OneStepMatchesLaw424WithTheTimeDelayEstimate) {
  auto c = make({{"delta", {1.1}}, {"Mbar", {0.5, 0.1}}, {"khat0", {0.7}}});
  Inputs in(2);
  in.q << 0.2, -0.1;
  in.qd << 0.3, 0.1;
  in.q_d << 0.1, 0.05;
  in.qd_d << 0.05, 0.0;
  in.qdd_d << 0.4, -0.2;
  in.tauPrev << 12.0, -3.0;
  in.qdd << 1.5, -0.8;
  c->reset(in.view());
  Vec tau(2);
  std::vector<double> sig(c->signals().size());
  ASSERT_EQ(sig.size(), 10u);
  ASSERT_EQ(c->compute(in.view(), tau, sig), ctrl::ControlStatus::ok);
  const double beta = 1.5, delta = 1.1, c1 = 3, W = 1, rho = 0.3, ez = 1e-3, k = 0.7;
  const double Mb[2] = {0.5, 0.1};
  for (int i = 0; i < 2; ++i) {
    const double z1 = in.q[i] - in.q_d[i], z1d = in.qd[i] - in.qd_d[i], z2 = z1d + c1 * z1;
    const double s = z1 + beta * std::pow(std::abs(z2), delta) * (z2 > 0 ? 1 : -1);
    const double H = in.tauPrev[i] - Mb[i] * in.qdd[i];
    const double expected =
        H + Mb[i] * (in.qdd_d[i] - c1 * z1d) -
        1.0 / (delta * beta) * std::pow(std::abs(z2) + ez, 1 - delta) * Mb[i] *
            (z1d + k * std::pow(std::abs(s), rho) * (s > 0 ? 1 : -1) + W * s);
    EXPECT_NEAR(tau[i], expected, 1e-10) << "joint " << i + 1;
    EXPECT_NEAR(sig[static_cast<std::size_t>(i)], s, 1e-12);
    EXPECT_NEAR(sig[static_cast<std::size_t>(8 + i)], H, 1e-12);
  }
}

TEST(Abftsmc, DelayBufferUsesTheSampleLStepsBack) {
  auto c = make({{"delay_steps", {3}}, {"Mbar", {0.5, 0.1}}});
  Inputs in(2);
  c->reset(in.view());
  Vec tau(2);
  std::vector<double> sig(c->signals().size());
  std::vector<double> H1;
  for (int k = 0; k < 6; ++k) {
    in.tauPrev << 10.0 * k, 0.0;
    in.qdd << 2.0 * k, 0.0;
    ASSERT_EQ(c->compute(in.view(), tau, sig), ctrl::ControlStatus::ok);
    H1.push_back(sig[8]);
  }
  // Ĥ(t_k) = τ(t_k − 3Ts) − M̄ q̈(t_k − 3Ts); the input at step j carries the values of t_j − Ts.
  for (int k = 2; k < 6; ++k) EXPECT_NEAR(H1[static_cast<std::size_t>(k)], 10.0 * (k - 2) - 0.5 * 2.0 * (k - 2), 1e-12);
  // Before the buffer fills, the oldest sample is used.
  EXPECT_NEAR(H1[1], 0.0, 1e-12);
  // reset() empties the buffer: the same inputs give the same outputs.
  c->reset(in.view());
  in.tauPrev << 0.0, 0.0;
  in.qdd << 0.0, 0.0;
  ASSERT_EQ(c->compute(in.view(), tau, sig), ctrl::ControlStatus::ok);
  EXPECT_NEAR(sig[8], 0.0, 1e-12);
}

TEST(Abftsmc, RegularisedForDeltaAboveOneAtZ2ZeroAndSaturated) {
  auto c = make({{"delta", {1.5}}, {"Mbar", {0.5, 0.1}}}, 70.0);
  Inputs in(2);
  // z2 = ż1 + c1 z1 = 0 with z1 ≠ 0: ż1 = −3 z1.
  in.q << 0.1, -0.2;
  in.qd << -0.3, 0.6;
  c->reset(in.view());
  Vec tau(2);
  std::vector<double> sig(c->signals().size());
  ASSERT_EQ(c->compute(in.view(), tau, sig), ctrl::ControlStatus::ok);
  EXPECT_TRUE(tau.allFinite());
  // With ε_z = 1e−3 the factor is ε_z^(−1/2) = 31.6: τ1 = M̄(−c1 ż1) − (1/(δβ)) 31.6 M̄ (ż1 + W s), s = z1.
  const double f = std::pow(1e-3, -0.5);
  const double expected1 = 0.5 * (-3 * -0.3) - 1.0 / (1.5 * 1.5) * f * 0.5 * (-0.3 + 0.1);
  EXPECT_NEAR(tau[0], expected1, 1e-9);
  // Saturation (4.25): a large error drives the command to the limit and no further.
  in.q << 3.0, -3.0;
  in.qd << 0.0, 0.0;
  in.tauPrev << 500.0, -500.0;
  ASSERT_EQ(c->compute(in.view(), tau, sig), ctrl::ControlStatus::ok);
  EXPECT_LE(tau.cwiseAbs().maxCoeff(), 70.0);
  EXPECT_DOUBLE_EQ(std::abs(tau[0]), 70.0);
}

TEST(Abftsmc, TracksOnTheNominalArmWithBothDeltas) {
  const auto s = ch34::nominalTrackingScenario("abftsmc", 3.0);
  for (double delta : {5.0 / 7.0, 1.1}) {
    const auto r = ch34::runLoop(s, {{"delta", {delta}}, {"Mbar", {0.5, 0.1}}});
    ASSERT_EQ(r.status, lab::RunStatus::completed) << "δ = " << delta;
    // M̄ ≪ M makes the TDE loop a low-pass of the commanded acceleration (time constant
    // Ts·m_ii/M̄_ii ≈ 16 ms and 60 ms), which leaves a small lag on the sinusoid.
    EXPECT_LT(r.eEnd, 0.05 * r.e0) << "δ = " << delta;
  }
}

TEST(Abftsmc, ALongerTimeDelayEstimatesWorse) {
  // A 16-step delay estimates H 16 ms late and tracks measurably worse than L = Ts.
  const auto s = ch34::nominalTrackingScenario("abftsmc", 2.0);
  const auto fast = ch34::runLoop(s, {{"delta", {1.1}}, {"Mbar", {0.5, 0.1}}, {"delay_steps", {1}}});
  const auto slow = ch34::runLoop(s, {{"delta", {1.1}}, {"Mbar", {0.5, 0.1}}, {"delay_steps", {16}}});
  ASSERT_EQ(fast.status, lab::RunStatus::completed);
  EXPECT_LT(fast.eEnd, slow.eEnd);
}

TEST(Abftsmc, RobustToRandomGainsSatisfyingTheConditions) {
  std::mt19937_64 rng(4242);
  const auto s = ch34::nominalTrackingScenario("abftsmc", 3.0);
  int tried = 0;
  while (tried < 30) {
    ctrl::ParamValues p{{"beta", {ch34::uniform(rng, 0.5, 3)}},
                        {"delta", {ch34::uniform(rng, 1.02, 1.9)}},
                        {"rho", {ch34::uniform(rng, 0.1, 0.9)}},
                        {"c1", {ch34::uniform(rng, 2, 10), ch34::uniform(rng, 2, 10)}},
                        {"W", {ch34::uniform(rng, 0.5, 10)}},
                        {"Gamma", {ch34::uniform(rng, 1, 50)}},
                        {"eps", {ch34::uniform(rng, 0.01, 1)}},
                        {"Mbar", {ch34::uniform(rng, 0.1, 8), ch34::uniform(rng, 0.05, 8)}}};
    auto c = ctrl::makeController("abftsmc", ch34::context(), p);
    if (!ch34::allHold(c->conditions())) continue;
    ++tried;
    const auto r = ch34::runLoop(s, p);
    ASSERT_EQ(r.status, lab::RunStatus::completed) << "gain set " << tried;
    EXPECT_LT(r.eMaxAbs, 10.0) << "gain set " << tried;
    EXPECT_LT(r.eEnd, 0.5 * r.e0) << "gain set " << tried << ": δ " << p["delta"][0] << " M̄ " << p["Mbar"][0]
                                  << ", " << p["Mbar"][1];
  }
}
