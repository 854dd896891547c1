// absmc_impedance on the URDF model of the COOL arm: the law of (3.76) at a
// known state, the variable c2 of (3.96), the live Theorem 6 conditions,
// determinism after reset, and the error for a model without task space.
#include "robustlab/controllers/absmc_impedance.hpp"
#include "robustlab/controllers/registry.hpp"
#include "robustlab/sim/analytic_models.hpp"
#include "robustlab/sim/urdf_model.hpp"

#include <Eigen/LU>
#include <gtest/gtest.h>

#include <algorithm>

#include <vector>

namespace {

using rl::ctrl::AbsmcImpedance;
using rl::ctrl::ControlInput;
using rl::sim::Vec;

rl::ctrl::ControllerContext context() {
  rl::ctrl::ControllerContext ctx;
  ctx.dof = 3;
  ctx.controlPeriod = 1e-3;
  ctx.nominal = rl::sim::makeModel("cool3");
  ctx.torqueLimit = Vec::Constant(3, 1e9);
  return ctx;
}

// The joint reference slots stay zero: the controller reads the task
// reference (x_d, ẋ_d, ẍ_d) from ControlInput::task.
struct Inputs {
  Vec q = Vec::Zero(3), qd = Vec::Zero(3), qdd = Vec::Zero(3), zero = Vec::Zero(3), tauPrev = Vec::Zero(3),
      F = Vec::Zero(3);
  rl::sim::ReferenceSample task{3};
  Vec& xd = task.q;     // x_d
  Vec& xdd = task.qd;   // ẋ_d
  Vec& xddd = task.qdd; // ẍ_d
  ControlInput in(double t) const { return {t, q, qd, qdd, zero, zero, zero, zero, tauPrev, F, &task}; }
};

TEST(AbsmcImpedanceLaw, FirstStepMatchesEquation376) {
  const auto ctx = context();
  AbsmcImpedance c(ctx);
  Inputs u;
  u.q << 0.3, 0.6, 0.5;
  u.qd << 0.1, -0.2, 0.3;
  const auto* task = dynamic_cast<const rl::sim::TaskSpaceModel*>(ctx.nominal.get());
  Eigen::Vector3d x;
  task->toolPosition(u.q, x);
  u.xd = x + Eigen::Vector3d(0.01, -0.02, 0.005);
  u.xdd << 0.05, 0.0, -0.02;
  c.reset(u.in(0));
  Vec tau(3);
  std::vector<double> sig(c.signals().size());
  ASSERT_EQ(c.compute(u.in(0), tau, sig), rl::ctrl::ControlStatus::ok);

  // Independent evaluation with z1 = 0, ∫F_e = 0, k̂ = 0, free motion.
  rl::sim::Mat J(3, 3), Jd(3, 3);
  task->toolJacobian(u.q, J);
  task->toolJacobianDot(u.q, u.qd, Jd);
  auto d = ctx.nominal->makeData();
  ctx.nominal->computeCoriolisMatrix(u.q, u.qd, *d);
  ctx.nominal->computeGravity(u.q, *d);
  const Eigen::Vector3d c1(30, 40, 20), c2(20, 40, 20), W(10, 10, 10), MT(2.5, 2.5, 10);
  const Eigen::Vector3d ex = x - u.xd, exd = J * u.qd - u.xdd;
  const Eigen::Vector3d z2 = ex, z2d = exd + c1.cwiseProduct(ex);
  const Eigen::Vector3d xddt = u.xddd - c1.cwiseProduct(exd) - c2.cwiseProduct(z2d);
  const Eigen::Vector3d xdt = u.xdd - c1.cwiseProduct(ex) - c2.cwiseProduct(z2);
  const Eigen::Vector3d s = J * u.qd - xdt;
  const Eigen::Matrix3d Jinv = J.transpose() * (J * J.transpose() + 1e-4 * Eigen::Matrix3d::Identity()).inverse();
  const Eigen::Matrix3d M = MT.asDiagonal();
  const Eigen::Matrix3d CT = Jinv.transpose() * d->C * Jinv - M * Jd * Jinv;
  const Eigen::Vector3d Fc = M * xddt + CT * xdt + Jinv.transpose() * d->G - W.cwiseProduct(s);
  const Eigen::Vector3d expected = J.transpose() * Fc;
  EXPECT_LT((tau - expected).norm(), 1e-9 * expected.norm());
}

// Issue 17 #2: M_d must enter the torque. The force terms of ẍ_t (3.68) and
// ẋ_t (3.69) are M_d⁻¹ F_e and M_d⁻¹ ∫F_e (k_f = M_d⁻¹), so that ṡ = 0 is the
// impedance (3.48) with the declared M_d; with k_f = 1 the loop realised
// M_d = 1 kg whatever M_d said.
TEST(AbsmcImpedanceLaw, DesiredInertiaEntersTheForceTerms) {
  const auto ctx = context();
  Inputs u;
  u.q << 0.3, 0.6, 0.5;
  u.qd << 0.1, -0.2, 0.3;
  const auto* task = dynamic_cast<const rl::sim::TaskSpaceModel*>(ctx.nominal.get());
  Eigen::Vector3d x;
  task->toolPosition(u.q, x);
  u.xd = x;
  u.F << 3, 0, -5;
  rl::sim::Mat J(3, 3);
  task->toolJacobian(u.q, J);
  const Eigen::Vector3d MT(2.5, 2.5, 10);
  auto torque = [&](double md, int steps) {
    AbsmcImpedance c(ctx);
    c.apply({{"Md", {md}}, {"Gamma", {1e-9}}});  // k̂ stays ≈ 0: the switching term does not mask the difference
    c.reset(u.in(0));
    Vec tau(3);
    std::vector<double> sig(c.signals().size());
    for (int k = 0; k < steps; ++k) EXPECT_EQ(c.compute(u.in(k * ctx.controlPeriod), tau, sig), rl::ctrl::ControlStatus::ok);
    return Vec(tau);
  };
  // First step (∫F_e = 0): τ(M_d) − τ(M_d') = Jᵀ M_T (1/M_d' − 1/M_d) F_e through ẍ_t.
  const Vec d = torque(0.2, 1) - torque(1.0, 1);
  const Eigen::Vector3d expected = J.transpose() * (MT.asDiagonal() * ((1.0 / 1.0 - 1.0 / 0.2) * u.F.head<3>()));
  EXPECT_LT((d - expected).norm(), 1e-6 * expected.norm()) << d.transpose() << " vs " << expected.transpose();
  // The reported B_d, K_d follow from the same M_d: B_d = M_d (c1 + c2).
  AbsmcImpedance c(ctx);
  c.apply({{"Md", {0.5}}});
  c.reset(u.in(0));
  Vec tau(3);
  std::vector<double> sig(c.signals().size());
  c.compute(u.in(0), tau, sig);
  const auto names = c.signals();
  const auto bd = std::find_if(names.begin(), names.end(), [](const auto& s) { return s.name == "bd_y"; });
  ASSERT_NE(bd, names.end()) << "no signal bd_y";
  EXPECT_NEAR(sig[static_cast<std::size_t>(bd - names.begin())], 0.5 * (40 + 40), 1e-12);
  // No task reference: a fault, never a silent use of the joint slots.
  const ControlInput none{0, u.q, u.qd, u.qdd, u.zero, u.zero, u.zero, u.zero, u.tauPrev, u.F};
  EXPECT_EQ(c.compute(none, tau, sig), rl::ctrl::ControlStatus::fault);
}

TEST(AbsmcImpedanceLaw, VariableC2DropsInContactOnly) {
  const auto ctx = context();
  AbsmcImpedance c(ctx);
  Inputs u;
  u.q << 0.3, 0.6, 0.5;
  const auto* task = dynamic_cast<const rl::sim::TaskSpaceModel*>(ctx.nominal.get());
  Eigen::Vector3d x;
  task->toolPosition(u.q, x);
  u.xd = x - Eigen::Vector3d(0.0, 0.0, 0.1);  // z2_z = 0.1, η_z = 1
  u.F << 0, 0, -5;                            // contact along z only
  c.reset(u.in(0));
  Vec tau(3);
  std::vector<double> sig(c.signals().size());
  c.compute(u.in(0), tau, sig);
  const auto names = c.signals();
  auto value = [&](const std::string& n) {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i].name == n) return sig[i];
    ADD_FAILURE() << "no signal " << n;
    return 0.0;
  };
  EXPECT_DOUBLE_EQ(value("sigma_z"), 0.0);
  EXPECT_DOUBLE_EQ(value("sigma_x"), 1.0);
  EXPECT_NEAR(value("c2_z"), 20 * (1 - std::exp(-0.01)), 1e-12);
  EXPECT_DOUBLE_EQ(value("c2_x"), 20.0);
  EXPECT_NEAR(value("bd_z"), 0.2 * (20 + 20 * (1 - std::exp(-0.01))), 1e-12);
  // Live Theorem 6 (i): M_d c2(t) > 0 along z is small but positive.
  bool found = false;
  for (const auto& r : c.conditions())
    if (r.id == "thm6_i") {
      found = true;
      EXPECT_TRUE(r.holds);
      EXPECT_NEAR(r.margin, 0.2 * 20 * (1 - std::exp(-0.01)), 1e-12);
    }
  EXPECT_TRUE(found);
  // Constant c2 keeps c2_z = 20 in contact.
  c.apply({{"variable_c2", {0}}});
  c.reset(u.in(0));
  c.compute(u.in(0), tau, sig);
  EXPECT_DOUBLE_EQ(value("c2_z"), 20.0);
}

TEST(AbsmcImpedanceLaw, DeterministicAfterReset) {
  const auto ctx = context();
  AbsmcImpedance c(ctx);
  Inputs u;
  u.q << 0.2, 0.5, 0.4;
  u.xd << 0.1, 0.1, 0.3;
  std::vector<double> sig(c.signals().size());
  Vec a(3), b(3);
  c.reset(u.in(0));
  for (int k = 0; k < 20; ++k) c.compute(u.in(k * 1e-3), a, sig);
  c.reset(u.in(0));
  for (int k = 0; k < 20; ++k) c.compute(u.in(k * 1e-3), b, sig);
  EXPECT_EQ(a, b);
}

TEST(AbsmcImpedanceLaw, RejectsModelWithoutTaskSpace) {
  rl::ctrl::ControllerContext ctx;
  ctx.dof = 2;
  ctx.nominal = rl::sim::makeModel("two_link_point_mass");
  EXPECT_THROW(AbsmcImpedance{ctx}, std::invalid_argument);
  EXPECT_NE(rl::ctrl::findController("absmc_impedance"), nullptr);
}

}  // namespace
