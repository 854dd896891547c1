#include "robustlab/controllers/iadsc.hpp"

#include "robustlab/controllers/discrete.hpp"

#include "robustlab/controllers/conditions.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace rl::ctrl {

namespace {
const std::vector<ParamField<IadscParams>>& table() {
  static const std::vector<ParamField<IadscParams>> t = {
      jointParam(&IadscParams::c1, {.name = "c1", .symbol = "c₁", .unit = "1/s", .defaultValue = 5, .min = 0, .max = 1e4,
                                    .minExclusive = true, .tunable = true,
                                    .description = "convergence rate of z1; s1 = ż1 + c1 z1", .equation = "(2.39), (2.42)"}),
      jointParam(&IadscParams::k1, {.name = "k1", .symbol = "k₁", .unit = "rad/s²", .defaultValue = 30, .min = 0,
                                    .max = 1e5, .minExclusive = true, .tunable = true,
                                    .description = "constant reaching gain of s1 (boundary-layer sign) in α_τ",
                                    .equation = "(2.45), (2.61)"}),
      jointParam(&IadscParams::W1, {.name = "W1", .symbol = "W₁", .unit = "1/s", .defaultValue = 10, .min = 0, .max = 1e5,
                                    .minExclusive = true, .tunable = true,
                                    .description = "proportional reaching gain of s1 in α_τ", .equation = "(2.45), (2.61)"}),
      jointParam(&IadscParams::W2, {.name = "W2", .symbol = "W₂", .unit = "1/s", .defaultValue = 100, .min = 0,
                                    .max = 1e5, .minExclusive = true, .tunable = true,
                                    .description = "proportional reaching gain of s2 in u", .equation = "(2.57), (2.59)"}),
      jointParam(&IadscParams::Gamma, {.name = "Gamma", .symbol = "Γ", .unit = "1/s²", .defaultValue = 100, .min = 0,
                                       .max = 1e6, .minExclusive = true, .tunable = true,
                                       .description = "adaptation gain of k̂2", .equation = "(2.58)"}),
      jointParam(&IadscParams::eps, {.name = "eps", .symbol = "ε", .unit = "s", .defaultValue = 0.1, .min = 0, .max = 1e3,
                                     .minExclusive = true, .tunable = true,
                                     .description = "leakage of the k̂2 law (keeps k̂2 bounded)", .equation = "(2.58)"}),
      jointParam(&IadscParams::khat0, {.name = "khat0", .symbol = "k̂₂(0)", .unit = "N·m/s", .defaultValue = 0, .min = 0,
                                       .max = 1e6, .tunable = false,
                                       .description = "initial value of the adaptive gain k̂2", .equation = "(2.58)"}),
      scalarParam(&IadscParams::D, {.name = "D", .symbol = "D", .unit = "rad/s", .defaultValue = 0.001, .min = 0, .max = 10,
                                    .tunable = true,
                                    .description = "boundary layer of sign(s1) → s1/(|s1| + D) in α_τ; thesis: 0 < D < 1",
                                    .equation = "(2.61)"}),
      scalarParam(&IadscParams::Tf, {.name = "Tf", .symbol = "T_f", .unit = "s", .defaultValue = 0.029, .min = 0, .max = 10,
                                     .minExclusive = true, .tunable = true,
                                     .description = "time constant of the dynamic-surface filter α_τ → α_f",
                                     .equation = "(2.49)"}),
      scalarParam(&IadscParams::fbar, {.name = "fbar", .symbol = "f̄₁", .unit = "N·m", .defaultValue = 10, .min = 0,
                                       .max = 1e6, .tunable = true,
                                       .description = "analysis only: bound f1 on the unmodelled torques (friction, model "
                                                      "error) used in the k1 condition",
                                       .equation = "(2.4), (2.69)"}),
      scalarParam(&IadscParams::ybar, {.name = "ybar", .symbol = "ȳ", .unit = "N·m", .defaultValue = 1, .min = 0,
                                       .max = 1e6, .tunable = true,
                                       .description = "analysis only: bound on the filter error |α_f − α_τ|",
                                       .equation = "(2.51), (2.69)"}),
      scalarParam(&IadscParams::z1bar, {.name = "z1bar", .symbol = "z̄₁", .unit = "rad", .defaultValue = 1, .min = 0,
                                        .max = 100, .tunable = true,
                                        .description = "analysis only: bound on |z1| in (2.69) (Remark 5: max|q| + max|q_d|)",
                                        .equation = "(2.69), Remark 5"}),
      scalarParam(&IadscParams::k2d, {.name = "k2d", .symbol = "k_2d", .unit = "N·m/s", .defaultValue = 2, .min = 0,
                                      .max = 1e6, .minExclusive = true, .tunable = true,
                                      .description = "analysis only: comparison gain k_2d of k̃2 = k̂2 − k_2d",
                                      .equation = "(2.63), (2.68), (2.74)"}),
  };
  return t;
}
}  // namespace

double inertiaLowerBound(const sim::RigidBodyModel& model) {
  const int n = model.dof();
  auto data = model.makeData();
  Eigen::SelfAdjointEigenSolver<Mat> es(n);
  double lmin = std::numeric_limits<double>::infinity();
  Vec q = Vec::Zero(n);
  auto visit = [&] {
    model.computeMassMatrix(q, *data);
    es.compute(data->M, Eigen::EigenvaluesOnly);
    lmin = std::min(lmin, es.eigenvalues().minCoeff());
  };
  constexpr int kGrid = 73;  // 5° steps over [−π, π]
  const double pi = std::numbers::pi;
  if (n <= 2) {
    const int inner = n == 2 ? kGrid : 1;
    for (int a = 0; a < kGrid; ++a)
      for (int b = 0; b < inner; ++b) {
        q[0] = -pi + 2 * pi * a / (kGrid - 1);
        if (n == 2) q[1] = -pi + 2 * pi * b / (kGrid - 1);
        visit();
      }
  }
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> angle(-pi, pi);
  for (int k = 0; k < 2000; ++k) {
    for (int i = 0; i < n; ++i) q[i] = angle(rng);
    visit();
  }
  return lmin;
}

const ControllerInfo& Iadsc::describe() {
  static const ControllerInfo info{
      "iadsc", "Integral adaptive dynamic surface control", "(2.37)–(2.76)",
      "τ = ∫u,  u = (α_τ − α_f)/T_f − k̂2∘sign(s2) − W2 s2,  s2 = τ − α_f,  dk̂2/dt = Γ(|s2| − ε k̂2)",
      specsOf(table())};
  return info;
}

Iadsc::Iadsc(const ControllerContext& ctx)
    : ControllerBase(ctx, table(), describe()), data_(ctx.nominal->makeData()), muMin_(inertiaLowerBound(*ctx.nominal)) {
  const Vec zero = Vec::Zero(ctx.dof);
  z1_ = dz1_ = s1_ = s2_ = a_ = alphaTau_ = dAlphaF_ = u_ = y_ = zero;
  state_.tau = state_.alphaF = zero;
  state_.khat2 = params_.khat0;
}

std::vector<ConditionResult> Iadsc::conditions() const {
  const auto& p = params_;
  const int n = ctx_.dof;
  const double muInv = 1.0 / muMin_;
  std::vector<ConditionResult> out;
  auto num = [](double x) { return std::to_string(x); };

  // (2.68): k_2d > μmin⁻¹ |s1|, with |s1| ≤ c1 z̄1.
  const Vec s1bar = p.c1 * p.z1bar;
  auto r268 = greaterThan("k2d_bound", "(2.68)", "k_2d > μ_min⁻¹ |s1| (with |s1| ≤ s̄1 = c1 z̄1)",
                          Vec(Vec::Constant(n, p.k2d) - muInv * s1bar), 0);
  r268.detail = "k_2d = " + num(p.k2d) + ", μ_min = " + num(muMin_) + ", s̄1 = " + formatVec(s1bar) +
                ", k_2d − μ_min⁻¹ s̄1 = " + formatVec(Vec(Vec::Constant(n, p.k2d) - muInv * s1bar));
  out.push_back(r268);

  // (2.69) and Remark 5: k1 > μmin⁻¹ (f̄ + ȳ) + z̄1.
  const double k1min = muInv * (p.fbar + p.ybar) + p.z1bar;
  auto r269 = greaterThan("k1_bound", "(2.69), Remark 5", "k1 > μ_min⁻¹ (f̄1 + ȳ) + z̄1", p.k1, k1min);
  r269.detail = "k1 = " + formatVec(p.k1) + ", required > " + num(k1min) + " = (" + num(p.fbar) + " + " + num(p.ybar) +
                ")/" + num(muMin_) + " + " + num(p.z1bar);
  out.push_back(r269);

  const Vec halfGammaEps = 0.5 * p.Gamma.cwiseProduct(p.eps);
  out.push_back(greaterThan("gamma_eps_pos", "(2.71)", "½ Γ ε > 0", halfGammaEps, 0));
  Vec gains(3 * n);
  gains << p.c1, p.W1, p.W2;
  out.push_back(greaterThan("c1_W1_W2_pos", "(2.72)", "c1, W1, W2 > 0", gains, 0));

  // (2.70), (2.74): ψ = λmin(P⁻¹Q), ρ = ½ k_2dᵀ ε k_2d; V decreases for ρ/(2ψ) < 1.
  const double psi = std::min({p.c1.minCoeff(), p.W1.minCoeff(), p.W2.minCoeff(), halfGammaEps.minCoeff()});
  const double rho = 0.5 * p.k2d * p.k2d * p.eps.sum();
  const double ratio = rho / (2 * psi);
  auto r274 = greaterThan("ultimate_bound", "(2.74)", "ρ/(2ψ) < 1 (V decreasing; ultimate bound (2.76) |z1| ≤ √(ρ/ψ))",
                          1.0 - ratio, 0);
  r274.detail = "ρ = " + num(rho) + ", ψ = " + num(psi) + ", ρ/(2ψ) = " + num(ratio) + ", bound √(ρ/ψ) = " +
                num(std::sqrt(rho / psi)) + " rad";
  out.push_back(r274);

  auto rD = greaterThan("boundary_layer", "(2.61)", "0 < D < 1", std::min(p.D, 1.0 - p.D), 0);
  rD.detail = "D = " + num(p.D);
  out.push_back(rD);
  auto rTf = greaterThan("filter_discrete", "(2.49), discrete", "Ts < 2 T_f (explicit filter step stable)",
                         2 * p.Tf - ctx_.controlPeriod, 0);
  rTf.detail = "Ts = " + num(ctx_.controlPeriod) + " s, T_f = " + num(p.Tf) + " s";
  out.push_back(rTf);
  return out;
}

std::vector<SignalSpec> Iadsc::signals() const {
  std::vector<SignalSpec> out;
  const int n = ctx_.dof;
  addJointSignals(out, n, "z1_", "rad", "tracking error z1 = q − q_d (2.37)");
  addJointSignals(out, n, "s1_", "rad/s", "first surface s1 = ż1 + c1 z1 (2.42)");
  addJointSignals(out, n, "s2_", "N·m", "second surface s2 = τ − α_f (2.52)");
  addJointSignals(out, n, "khat2_", "N·m/s", "adaptive gain k̂2 (2.58)");
  addJointSignals(out, n, "alphaf", "N·m", "filtered virtual control α_f (2.49)");
  addJointSignals(out, n, "y", "N·m", "filter error y = α_f − α_τ (2.50)");
  return out;
}

void Iadsc::reset(const ControlInput&) {
  state_.tau.setZero();
  state_.alphaF.setZero();
  state_.khat2 = params_.khat0;
}

ControlStatus Iadsc::compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept {
  const auto& p = params_;
  auto& d = *data_;
  const int n = ctx_.dof;
  const double Ts = ctx_.controlPeriod;

  // First surface and the virtual control α_τ (2.61).
  z1_ = in.q - in.q_d;
  dz1_ = in.qd - in.qd_d;
  s1_ = dz1_ + p.c1.cwiseProduct(z1_);
  for (int i = 0; i < n; ++i)
    a_[i] = p.c1[i] * dz1_[i] - in.qdd_d[i] + p.k1[i] * smoothSign(s1_[i], p.D) + p.W1[i] * s1_[i];
  ctx_.nominal->computeMassMatrix(in.q, d);
  ctx_.nominal->computeBias(in.q, in.qd, d);
  alphaTau_ = d.h;
  alphaTau_.noalias() -= d.M * a_;

  // Second surface and u (2.59).
  s2_ = state_.tau - state_.alphaF;
  dAlphaF_ = (alphaTau_ - state_.alphaF) / p.Tf;
  y_ = state_.alphaF - alphaTau_;
  for (int i = 0; i < n; ++i) {
    const double sgn = (s2_[i] > 0) - (s2_[i] < 0);
    u_[i] = dAlphaF_[i] - state_.khat2[i] * sgn - p.W2[i] * s2_[i];
  }

  // Outputs of sample k, before the states advance.
  std::size_t c = 0;
  for (const Vec* v : {&z1_, &s1_, &s2_, &state_.khat2, &state_.alphaF, &y_})
    for (int i = 0; i < n; ++i) signals[c++] = (*v)[i];

  // α_f, k̂2 and τ advance with Ts (explicit Euler); τ held inside the actuator limit.
  for (int i = 0; i < n; ++i) {
    state_.khat2[i] = adaptiveLawStep(kKhat2Step, state_.khat2[i], std::abs(s2_[i]), p.Gamma[i], p.eps[i], Ts);
    state_.alphaF[i] += Ts * dAlphaF_[i];
    const double lim = ctx_.torqueLimit.size() == n ? ctx_.torqueLimit[i] : std::numeric_limits<double>::infinity();
    state_.tau[i] = std::clamp(state_.tau[i] + Ts * u_[i], -lim, lim);
  }
  tau = state_.tau;
  return tau.allFinite() ? ControlStatus::ok : ControlStatus::non_finite;
}

}  // namespace rl::ctrl
