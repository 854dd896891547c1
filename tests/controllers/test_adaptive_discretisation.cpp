// Issue 17 #3: every adaptive law ẋ = Γ(u − εx) goes through one helper,
// adaptiveLawStep (discrete.hpp), exact over Ts. iadsc (2.58), yang_dob (A.58)
// and absmc_impedance (3.74) used forward Euler, whose factor 1 − ΓεTs is
// negative for ΓεTs > 1: the adaptive gain then alternates in sign and grows.
#include "robustlab/controllers/discrete.hpp"
#include "robustlab/controllers/registry.hpp"
#include "robustlab/sim/model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace {

using rl::ctrl::AdaptiveStep;
using rl::sim::Vec;

TEST(AdaptiveLawStep, ExactStepIsTheClosedFormSolution) {
  // x(t) = u/ε + (x0 − u/ε) e^(−Γεt) for u held.
  const double G = 100, eps = 0.1, u = 0.7, x0 = 2.0, Ts = 0.003;
  double x = x0;
  for (int k = 1; k <= 50; ++k) {
    x = rl::ctrl::adaptiveLawStep(AdaptiveStep::exact, x, u, G, eps, Ts);
    EXPECT_NEAR(x, u / eps + (x0 - u / eps) * std::exp(-G * eps * k * Ts), 1e-12);
  }
  // ε = 0: a pure integrator.
  EXPECT_DOUBLE_EQ(rl::ctrl::adaptiveLawStep(AdaptiveStep::exact, 1.0, 2.0, 10, 0, 0.1), 3.0);
  // Euler kept for comparison: one step of x + Ts Γ (u − εx).
  EXPECT_DOUBLE_EQ(rl::ctrl::adaptiveLawStep(AdaptiveStep::forward_euler, 1.0, 2.0, 10, 0.5, 0.1), 1.0 + 0.1 * 10 * 1.5);
}

struct Case {
  std::string controller, model, gamma, eps, signal;
  int dof;
};

// A long control period with ΓεTs = 5: the exact step keeps the gain
// non-negative and bounded; Euler (factor −4) flipped its sign at the second step.
TEST(AdaptiveLawStep, EveryAdaptiveControllerKeepsItsGainNonNegativeAtLargeGammaEpsTs) {
  const double Ts = 0.05;
  const std::vector<Case> cases = {{"iadsc", "two_link_point_mass", "Gamma", "eps", "khat2_1", 2},
                                   {"yang_dob", "yang_two_link", "gamma", "eps", "etahat1", 2},
                                   {"absmc_impedance", "cool3", "Gamma", "epsilon", "khat_x", 3},
                                   {"absmc_pid", "yang_two_link", "Gamma", "eps", "khat1", 2},
                                   {"abftsmc", "two_link_point_mass", "Gamma", "eps", "khat1", 2}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.controller);
    rl::ctrl::ControllerContext ctx;
    ctx.dof = c.dof;
    ctx.controlPeriod = Ts;
    ctx.nominal = rl::sim::makeModel(c.model);
    ctx.torqueLimit = Vec::Constant(c.dof, 1e9);
    // Γ ε Ts = 5.
    auto ctl = rl::ctrl::makeController(c.controller, ctx, {{c.gamma, {100}}, {c.eps, {1}}});
    const auto sigs = ctl->signals();
    int idx = -1;
    for (std::size_t i = 0; i < sigs.size(); ++i)
      if (sigs[i].name == c.signal) idx = static_cast<int>(i);
    ASSERT_GE(idx, 0) << "no signal " << c.signal;
    Vec q = Vec::Constant(c.dof, 0.3), qd = Vec::Constant(c.dof, 0.1), zero = Vec::Zero(c.dof), tau(c.dof), f;
    rl::sim::ReferenceSample task(3);
    task.q << 0.1, 0.1, 0.3;
    const bool taskSpace = c.controller == "absmc_impedance";
    const rl::ctrl::ControlInput in{0, q, qd, zero, zero, zero, zero, zero, zero, f, taskSpace ? &task : nullptr};
    ctl->reset(in);
    std::vector<double> s(sigs.size());
    for (int k = 0; k < 30; ++k) {
      ctl->compute(in, tau, s);
      ASSERT_TRUE(std::isfinite(s[static_cast<std::size_t>(idx)])) << "step " << k;
      ASSERT_GE(s[static_cast<std::size_t>(idx)], 0.0) << "step " << k << ": the adaptive gain changed sign";
      ASSERT_LT(s[static_cast<std::size_t>(idx)], 1e6) << "step " << k;
    }
  }
}

}  // namespace
