#include "robustlab/controllers/zhao_rftsc.hpp"

#include "robustlab/controllers/conditions.hpp"

#include <cmath>

namespace rl::ctrl {

namespace {
using P = ZhaoRftscParams;

const std::vector<ParamField<P>>& table() {
  static const std::vector<ParamField<P>> t = {
      jointParam(&P::k1, {.name = "k1", .symbol = "k₁", .unit = "", .defaultValue = 1.8, .min = 0, .max = 1e4,
                          .minExclusive = true, .tunable = true,
                          .description = "gain of the virtual control φ(x1) = −k1 sig(x1)^p", .equation = "(A.76)"}),
      jointParam(&P::k2, {.name = "k2", .symbol = "k₂", .unit = "1/s", .defaultValue = 1.8, .min = 0, .max = 1e4,
                          .minExclusive = true, .tunable = true, .description = "damping of z = x2 − φ(x1) in τ0",
                          .equation = "(A.76)"}),
      scalarParam(&P::p, {.name = "p", .symbol = "p", .unit = "", .defaultValue = 0.6, .min = 0, .max = 2,
                          .minExclusive = true, .tunable = true,
                          .description = "exponent of sig(x1)^p; 0 < p < 1 for finite-time convergence",
                          .equation = "(A.76)"}),
      scalarParam(&P::b0, {.name = "b0", .symbol = "b₀", .unit = "rad/s²", .defaultValue = 0.9, .min = 0, .max = 1e4,
                           .tunable = true, .description = "constant part of the robust term's bound",
                           .equation = "(A.76)"}),
      scalarParam(&P::b1, {.name = "b1", .symbol = "b₁", .unit = "1/s²", .defaultValue = 0.1, .min = 0, .max = 1e4,
                           .tunable = true, .description = "weight of ‖q‖ in the robust term's bound",
                           .equation = "(A.76)"}),
      scalarParam(&P::b2, {.name = "b2", .symbol = "b₂", .unit = "1/rad", .defaultValue = 0.1, .min = 0, .max = 1e4,
                           .tunable = true, .description = "weight of ‖q̇‖² in the robust term's bound",
                           .equation = "(A.76)"}),
      scalarParam(&P::eps_x, {.name = "eps_x", .symbol = "ε_x", .unit = "rad", .defaultValue = 1e-3, .min = 0,
                              .max = 1, .minExclusive = true, .tunable = true,
                              .description = "regularisation of φ̇ for p < 1: |x1|^(p−1) → (|x1| + ε_x)^(p−1)",
                              .equation = "not in the thesis"}),
  };
  return t;
}
}  // namespace

const ControllerInfo& ZhaoRftsc::describe() {
  static const ControllerInfo info{
      "zhao_rftsc", "Robust finite-time control of Zhao et al. (RFTSC)", "(A.76), corrected for tracking",
      "τ = C0 q̇ + G0 + M0(q̈d + φ̇ − x1 − k2 z) − M0⁻¹z/‖M0⁻¹z‖ (b0 + b1‖q‖ + b2‖q̇‖²),  z = x2 + k1 sig(x1)^p",
      specsOf(table())};
  return info;
}

ZhaoRftsc::ZhaoRftsc(const ControllerContext& ctx)
    : ControllerBase(ctx, table(), describe()),
      data_(ctx.nominal->makeData()),
      x1_(Vec::Zero(ctx.dof)),
      x2_(Vec::Zero(ctx.dof)),
      z_(Vec::Zero(ctx.dof)),
      phidot_(Vec::Zero(ctx.dof)),
      v_(Vec::Zero(ctx.dof)),
      w_(Vec::Zero(ctx.dof)),
      tau1_(Vec::Zero(ctx.dof)) {}

std::vector<ConditionResult> ZhaoRftsc::conditions() const {
  const auto& p = params_;
  ConditionResult pr{"p_range", "(A.76)", "0 < p < 1 (finite-time convergence)", false, 0,
                     "p = " + std::to_string(p.p)};
  pr.margin = std::min(p.p, 1.0 - p.p);
  pr.holds = pr.margin > 0;
  return {greaterThan("k1_pos", "(A.76)", "k1 > 0", p.k1, 0),
          greaterThan("k2_pos", "(A.76)", "k2 > 0", p.k2, 0),
          pr,
          greaterThan("b0_pos", "(A.76)", "b0 > 0 (robust term active at the origin)", p.b0, 0),
          atLeast("b1_nonneg", "(A.76)", "b1 ≥ 0", Vec::Constant(1, p.b1), 0),
          atLeast("b2_nonneg", "(A.76)", "b2 ≥ 0", Vec::Constant(1, p.b2), 0)};
}

std::vector<SignalSpec> ZhaoRftsc::signals() const {
  std::vector<SignalSpec> out;
  const int n = ctx_.dof;
  addJointSignals(out, n, "z", "rad/s", "z = x2 − φ(x1)");
  addJointSignals(out, n, "phidot", "rad/s²", "regularised φ̇(x1)");
  addJointSignals(out, n, "tau1_", "N·m", "robust term τ1");
  return out;
}

void ZhaoRftsc::reset(const ControlInput&) { state_ = {}; }

ControlStatus ZhaoRftsc::compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept {
  const auto& p = params_;
  const int n = ctx_.dof;
  x1_ = in.q - in.q_d;
  x2_ = in.qd - in.qd_d;
  for (int i = 0; i < n; ++i) {
    const double a = std::abs(x1_[i]);
    const double sg = (x1_[i] > 0) - (x1_[i] < 0);
    const double phi = -p.k1[i] * std::pow(a, p.p) * sg;
    // φ̇ = −k1 p |x1|^(p−1) x2, regularised at x1 = 0 for p < 1.
    const double slope = p.p < 1 ? std::pow(a + p.eps_x, p.p - 1.0) : std::pow(a, p.p - 1.0);
    phidot_[i] = -p.k1[i] * p.p * slope * x2_[i];
    z_[i] = x2_[i] - phi;
    v_[i] = in.qdd_d[i] + phidot_[i] - x1_[i] - p.k2[i] * z_[i];
  }
  ctx_.nominal->computeMassMatrix(in.q, *data_);
  ctx_.nominal->computeBias(in.q, in.qd, *data_);
  tau.noalias() = data_->M * v_;
  tau += data_->h;
  // Robust term: the unit vector of M0⁻¹z (M0 symmetric) times the bound.
  data_->llt.compute(data_->M);
  w_ = z_;
  data_->llt.solveInPlace(w_);
  const double wn = w_.norm();
  if (wn > 0) tau1_ = -(p.b0 + p.b1 * in.q.norm() + p.b2 * in.qd.squaredNorm()) / wn * w_;
  else tau1_.setZero();
  tau += tau1_;

  std::size_t k = 0;
  for (int i = 0; i < n; ++i) signals[k++] = z_[i];
  for (int i = 0; i < n; ++i) signals[k++] = phidot_[i];
  for (int i = 0; i < n; ++i) signals[k++] = tau1_[i];
  return tau.allFinite() ? ControlStatus::ok : ControlStatus::non_finite;
}

}  // namespace rl::ctrl
