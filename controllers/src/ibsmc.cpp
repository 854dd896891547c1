#include "robustlab/controllers/ibsmc.hpp"

#include "robustlab/controllers/conditions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rl::ctrl {

namespace {
const std::vector<ParamField<IbsmcParams>>& table() {
  static const std::vector<ParamField<IbsmcParams>> t = {
      jointParam(&IbsmcParams::c1, {.name = "c1", .symbol = "c₁", .unit = "1/s", .defaultValue = 20, .min = 0,
                                    .max = 1e4, .minExclusive = true, .tunable = true,
                                    .description = "convergence rate of z1: α1 = −c1 z1 + q̇d", .equation = "(2.8)"}),
      jointParam(&IbsmcParams::c2, {.name = "c2", .symbol = "c₂", .unit = "1/s", .defaultValue = 30, .min = 0,
                                    .max = 1e4, .minExclusive = true, .tunable = true,
                                    .description = "convergence rate of z2 in α2", .equation = "(2.13)"}),
      jointParam(&IbsmcParams::sigma1,
                 {.name = "sigma1", .symbol = "σ₁", .unit = "N·m/rad", .defaultValue = 10, .min = 0, .max = 1e5,
                  .minExclusive = true, .tunable = true,
                  .description = "weight of z1 in the sliding variable s = σ1 z1 + σ2 z2 + z3", .equation = "(2.19)"}),
      jointParam(&IbsmcParams::sigma2,
                 {.name = "sigma2", .symbol = "σ₂", .unit = "N·m·s/rad", .defaultValue = 10, .min = 0, .max = 1e5,
                  .minExclusive = true, .tunable = true,
                  .description = "weight of z2 in the sliding variable s = σ1 z1 + σ2 z2 + z3", .equation = "(2.19)"}),
      jointParam(&IbsmcParams::k, {.name = "k", .symbol = "k", .unit = "N·m/s", .defaultValue = 8, .min = 0,
                                   .max = 1e6, .tunable = true,
                                   .description = "switching gain of u = … − k∘sign(s); k ≥ h* bounds the uncertainty",
                                   .equation = "(2.21), (2.24)"}),
      jointParam(&IbsmcParams::W, {.name = "W", .symbol = "W", .unit = "1/s", .defaultValue = 100, .min = 0,
                                   .max = 1e5, .minExclusive = true, .tunable = true,
                                   .description = "proportional reaching gain of u = … − W s", .equation = "(2.21)"}),
      scalarParam(&IbsmcParams::D, {.name = "D", .symbol = "D", .unit = "N·m", .defaultValue = 0, .min = 0, .max = 1e3,
                                    .tunable = true,
                                    .description = "boundary layer: sign(s) → s/(|s| + D); 0 = the exact sign",
                                    .equation = "not in the thesis"}),
  };
  return t;
}
}  // namespace

const ControllerInfo& Ibsmc::describe() {
  static const ControllerInfo info{
      "ibsmc", "Integral backstepping sliding mode control", "(2.5)–(2.30), with the last bracket of (2.17) read as (q̈d − c2 z2 − c1 ż1)",
      "τ = ∫u,  u = η − σ1 ż1 − σ2 ż2 − k∘sign(s) − W s,  s = σ1 z1 + σ2 z2 + z3,  η = dα2/dt", specsOf(table())};
  return info;
}

Ibsmc::Ibsmc(const ControllerContext& ctx)
    : ControllerBase(ctx, table(), describe()), data_(ctx.nominal->makeData()) {
  const Vec zero = Vec::Zero(ctx.dof);
  z1_ = dz1_ = ddz1_ = z2_ = dz2_ = z3_ = s_ = qdd_ = v_ = dv_ = alpha2_ = eta_ = u_ = zero;
  state_.tau = zero;
}

std::vector<ConditionResult> Ibsmc::conditions() const {
  const auto& p = params_;
  const int n = ctx_.dof;
  std::vector<ConditionResult> out;

  // (2.15): c1 > 1/(4 c2), per joint.
  Vec m215(n), m229(n), m230(n);
  for (int i = 0; i < n; ++i) {
    m215[i] = p.c1[i] - 0.25 / p.c2[i];
    const double schur = p.c2[i] + p.sigma2[i] - 0.25 / p.W[i];
    m229[i] = schur;
    // (2.30) only has a meaning once (2.29) holds; report the failing Schur term otherwise.
    const double oneMinusSigma = 1.0 - p.sigma1[i];
    m230[i] = schur > 0 ? p.c1[i] - 0.25 * oneMinusSigma * oneMinusSigma / schur : schur;
  }
  auto r215 = greaterThan("c1_gt_quarter_inv_c2", "(2.15)", "c1 > ¼ c2⁻¹ (Step II: V̇2 < 0)", m215, 0);
  r215.detail = "c1 − 1/(4 c2) = " + formatVec(m215) + " with c1 = " + formatVec(p.c1) + ", c2 = " + formatVec(p.c2);
  out.push_back(r215);
  auto r229 = greaterThan("c2_sigma2_gt_quarter_inv_W", "(2.29)", "c2 + σ2 > ¼ W⁻¹ (Lemma 3, Schur complement)", m229, 0);
  r229.detail = "c2 + σ2 − 1/(4W) = " + formatVec(m229);
  out.push_back(r229);
  auto r230 = greaterThan("c1_schur", "(2.30)", "c1 > ¼ (I − σ1)(c2 + σ2 − ¼ W⁻¹)⁻¹(I − σ1) (Lemma 3)", m230, 0);
  r230.detail = "c1 − ¼(1 − σ1)²/(c2 + σ2 − 1/(4W)) = " + formatVec(m230);
  out.push_back(r230);

  // Lemma 3: the whole Q of (2.28), as a cross-check of (2.29)–(2.30).
  Mat Q = Mat::Zero(3 * n, 3 * n);
  for (int i = 0; i < n; ++i) {
    Q(i, i) = p.c1[i];
    Q(i, n + i) = Q(n + i, i) = -0.5 * (1.0 - p.sigma1[i]);
    Q(n + i, n + i) = p.c2[i] + p.sigma2[i];
    Q(n + i, 2 * n + i) = Q(2 * n + i, n + i) = -0.5;
    Q(2 * n + i, 2 * n + i) = p.W[i];
  }
  out.push_back(positiveDefinite("Q_positive_definite", "(2.28)", "Q of Lemma 3 positive definite", Q));

  out.push_back(greaterThan("k_pos", "(2.21), (2.24)", "k > 0 (reaching law; k ≥ h* bounds the uncertainty)", p.k, 0));
  // Discrete reaching law: s_{k+1} ≈ (1 − Ts W) s_k.
  auto rts = greaterThan("Ts_W_lt_2", "(2.21), discrete", "Ts W < 2 (explicit integration of the reaching law)",
                         Vec((2.0 - ctx_.controlPeriod * p.W.array()).matrix()), 0);
  rts.detail = "2 − Ts W = " + formatVec(Vec((2.0 - ctx_.controlPeriod * p.W.array()).matrix())) +
               " with Ts = " + std::to_string(ctx_.controlPeriod) + " s";
  out.push_back(rts);
  return out;
}

std::vector<SignalSpec> Ibsmc::signals() const {
  std::vector<SignalSpec> out;
  const int n = ctx_.dof;
  addJointSignals(out, n, "z1_", "rad", "tracking error z1 = q − q_d (2.6)");
  addJointSignals(out, n, "z2_", "rad/s", "z2 = ż1 + c1 z1 (2.10)");
  addJointSignals(out, n, "z3_", "N·m", "z3 = τ − α2 (2.16)");
  addJointSignals(out, n, "s", "N·m", "sliding variable s = σ1 z1 + σ2 z2 + z3 (2.19)");
  addJointSignals(out, n, "eta", "N·m/s", "η = dα2/dt (2.17, corrected)");
  addJointSignals(out, n, "alpha2_", "N·m", "virtual control α2 (2.13)");
  return out;
}

void Ibsmc::reset(const ControlInput&) { state_.tau.setZero(); }

ControlStatus Ibsmc::compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept {
  const auto& p = params_;
  const auto& model = *ctx_.nominal;
  auto& d = *data_;
  const int n = ctx_.dof;

  // Errors and the nominal acceleration under the torque now acting.
  z1_ = in.q - in.q_d;
  dz1_ = in.qd - in.qd_d;
  z2_ = dz1_ + p.c1.cwiseProduct(z1_);
  model.forwardDynamics(in.q, in.qd, state_.tau, d);
  qdd_ = d.qdd;
  ddz1_ = qdd_ - in.qdd_d;
  dz2_ = ddz1_ + p.c1.cwiseProduct(dz1_);

  // α2 (2.13) and its exact time derivative η (2.17 corrected).
  v_ = in.qdd_d - p.c2.cwiseProduct(z2_) - p.c1.cwiseProduct(dz1_);
  dv_ = in.qddd_d - p.c2.cwiseProduct(dz2_) - p.c1.cwiseProduct(ddz1_);
  alpha2_ = d.h;
  alpha2_.noalias() += d.M * v_;
  model.computeTimeDerivatives(in.q, in.qd, qdd_, d);
  eta_.noalias() = d.Cdot * in.qd;
  eta_.noalias() += d.C * qdd_;
  eta_ += d.Gdot;
  eta_.noalias() += d.Mdot * v_;
  eta_.noalias() += d.M * dv_;

  // Sliding variable (2.19) and the control law (2.22).
  z3_ = state_.tau - alpha2_;
  s_ = p.sigma1.cwiseProduct(z1_) + p.sigma2.cwiseProduct(z2_) + z3_;
  for (int i = 0; i < n; ++i)
    u_[i] = eta_[i] - p.sigma1[i] * dz1_[i] - p.sigma2[i] * dz2_[i] - p.k[i] * smoothSign(s_[i], p.D) -
            p.W[i] * s_[i];

  // τ = ∫u (2.23): explicit step with Ts, held inside the actuator limit.
  for (int i = 0; i < n; ++i) {
    const double next = state_.tau[i] + ctx_.controlPeriod * u_[i];
    const double lim = ctx_.torqueLimit.size() == n ? ctx_.torqueLimit[i] : std::numeric_limits<double>::infinity();
    state_.tau[i] = std::clamp(next, -lim, lim);
  }
  tau = state_.tau;

  std::size_t c = 0;
  for (const Vec* v : {&z1_, &z2_, &z3_, &s_, &eta_, &alpha2_})
    for (int i = 0; i < n; ++i) signals[c++] = (*v)[i];
  return tau.allFinite() ? ControlStatus::ok : ControlStatus::non_finite;
}

}  // namespace rl::ctrl
