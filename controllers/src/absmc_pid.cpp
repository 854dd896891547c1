#include "robustlab/controllers/absmc_pid.hpp"

#include "robustlab/controllers/conditions.hpp"
#include "robustlab/controllers/discrete.hpp"

#include <cmath>

namespace rl::ctrl {

namespace {

// The defaults of the experiment where each variant first appears.
struct AbsmcDefaults {
  double c1, c2, W, Gamma, eps, D;
};
constexpr AbsmcDefaults kPidDefaults{20, 0.1, 60, 10, 0.001, 0.001};  // (3.42), Section 3.2.4
constexpr AbsmcDefaults kNpidDefaults{15, 20, 10, 100, 1, 0};         // Section 5.5

using P = AbsmcParams;

std::vector<ParamField<P>> makeTable(const AbsmcDefaults& d, AbsmcSurface surface) {
  const bool nonlinear = surface == AbsmcSurface::nonlinear_pid;
  std::vector<ParamField<P>> t = {
      jointParam(&P::c1, {.name = "c1", .symbol = "c₁", .unit = "1/s", .defaultValue = d.c1, .min = 0, .max = 1e4,
                          .minExclusive = true, .tunable = true,
                          .description = nonlinear ? "integral-loop gain; c1,i(e_i) = c1 (1 − exp(−a|e_i|)) in s and τ_eq"
                                                   : "integral-loop gain: α1 = −c1 z1 + q_d",
                          .equation = nonlinear ? "(3.11), Section 5.5" : "(3.11)"}),
      jointParam(&P::c2, {.name = "c2", .symbol = "c₂", .unit = "1/s", .defaultValue = d.c2, .min = 0, .max = 1e4,
                          .minExclusive = true, .tunable = true,
                          .description = "second backstepping gain: α2 = −c2 z2 − c1 ż1 + q̇_d",
                          .equation = "(3.18)"}),
      jointParam(&P::W, {.name = "W", .symbol = "W", .unit = "1/s", .defaultValue = d.W, .min = 0, .max = 1e5,
                         .tunable = true, .description = "proportional reaching gain of ṡ = −k̂∘sign(s) − W s",
                         .equation = "(3.26)"}),
      jointParam(&P::Gamma, {.name = "Gamma", .symbol = "Γ", .unit = "1/s²", .defaultValue = d.Gamma, .min = 0,
                             .max = 1e5, .tunable = true, .description = "adaptation rate of dk̂/dt = Γ(|s| − ε k̂)",
                             .equation = "(3.27)"}),
      jointParam(&P::eps, {.name = "eps", .symbol = "ε", .unit = "s", .defaultValue = d.eps, .min = 0, .max = 1e3,
                           .tunable = true, .description = "leakage of the adaptive law (3.27); keeps k̂ bounded",
                           .equation = "(3.27)"}),
      jointParam(&P::khat0, {.name = "khat0", .symbol = "k̂(0)", .unit = "rad/s²", .defaultValue = 0, .min = 0,
                             .max = 1e5, .tunable = false, .description = "initial switching gain k̂ at reset",
                             .equation = "(3.27)"}),
      scalarParam(&P::D, {.name = "D", .symbol = "D", .unit = "rad/s", .defaultValue = d.D, .min = 0, .max = 10,
                          .tunable = true, .description = "boundary layer: sign(s) → s/(|s| + D); 0 = exact sign",
                          .equation = "(3.42), SPEC 3"}),
  };
  if (nonlinear)
    t.push_back(scalarParam(&P::a, {.name = "a", .symbol = "a", .unit = "1/rad", .defaultValue = 100, .min = 0,
                                    .max = 1e5, .minExclusive = true, .tunable = true,
                                    .description = "rate of c1,i(e_i) = c1 (1 − exp(−a |e_i|))",
                                    .equation = "Section 5.5"}));
  return t;
}

const std::vector<ParamField<P>>& pidTable() {
  static const std::vector<ParamField<P>> t = makeTable(kPidDefaults, AbsmcSurface::pid);
  return t;
}
const std::vector<ParamField<P>>& npidTable() {
  static const std::vector<ParamField<P>> t = makeTable(kNpidDefaults, AbsmcSurface::nonlinear_pid);
  return t;
}

}  // namespace

const ControllerInfo& AbsmcPid::describe() {
  static const ControllerInfo info{
      "absmc_pid", "Adaptive backstepping SMC with PID sliding surface (ABSMC-PID)", "(3.7)–(3.30), (3.40), (3.42)",
      "τ = C q̇ + G + M (q̈d − (c1+c2) ė − c1c2 e − k̂∘sign(s) − W s),  s = ė + (c1+c2) e + c1c2 ∫e,  dk̂/dt = Γ(|s| − εk̂)",
      specsOf(pidTable())};
  return info;
}

const ControllerInfo& AbsmcNpid::describe() {
  static const ControllerInfo info{
      "absmc_npid", "ABSMC with nonlinear PID sliding surface (ABSMC-NPID)", "(3.20)–(3.30), Section 5.5",
      "as absmc_pid with c1,i(e_i) = c1 (1 − exp(−a|e_i|)) in s and τ_eq", specsOf(npidTable())};
  return info;
}

AbsmcPid::AbsmcPid(const ControllerContext& ctx) : Absmc(ctx, AbsmcSurface::pid, pidTable(), describe()) {}
AbsmcNpid::AbsmcNpid(const ControllerContext& ctx)
    : Absmc(ctx, AbsmcSurface::nonlinear_pid, npidTable(), describe()) {}

Absmc::Absmc(const ControllerContext& ctx, AbsmcSurface surface, const std::vector<ParamField<AbsmcParams>>& table,
             const ControllerInfo& info)
    : ControllerBase(ctx, table, info),
      surface_(surface),
      data_(ctx.nominal->makeData()),
      e_(Vec::Zero(ctx.dof)),
      ed_(Vec::Zero(ctx.dof)),
      s_(Vec::Zero(ctx.dof)),
      v_(Vec::Zero(ctx.dof)),
      c1_(Vec::Zero(ctx.dof)) {
  state_.integral = Vec::Zero(ctx.dof);
  state_.khat = Vec::Zero(ctx.dof);
}

double Absmc::c1At(int i, double e) const noexcept {
  const double c1 = params_.c1[i];
  if (surface_ == AbsmcSurface::pid) return c1;
  return c1 * (1.0 - std::exp(-params_.a * std::abs(e)));
}

std::vector<ConditionResult> Absmc::conditions() const {
  const auto& p = params_;
  const int n = ctx_.dof;
  // Q of (3.40), ordered [z1; z2; s; k̃].
  Mat Q = Mat::Zero(4 * n, 4 * n);
  for (int i = 0; i < n; ++i) {
    Q(i, i) = p.c1[i];
    Q(n + i, n + i) = p.c2[i];
    Q(2 * n + i, 2 * n + i) = p.W[i];
    Q(3 * n + i, 3 * n + i) = 0.5 * p.eps[i];
    Q(i, n + i) = Q(n + i, i) = -0.5;
    Q(n + i, 2 * n + i) = Q(2 * n + i, n + i) = -0.5;
  }
  const std::string qText = surface_ == AbsmcSurface::pid
                                ? "Q = [[c1, −I/2, 0, 0], [−I/2, c2, −I/2, 0], [0, −I/2, W, 0], [0, 0, 0, ε/2]] ≻ 0"
                                : "Q of (3.40) ≻ 0 with the saturated c1,i = c1 (large errors); as e → 0, c1,i → 0 "
                                  "and (3.40) fails: no proof near the origin for the nonlinear surface";
  return {greaterThan("c1_pos", "(3.11)", "c1 > 0", p.c1, 0),
          greaterThan("c2_pos", "(3.18)", "c2 > 0", p.c2, 0),
          greaterThan("W_pos", "(3.26)", "W > 0", p.W, 0),
          greaterThan("Gamma_pos", "(3.27)", "Γ > 0", p.Gamma, 0),
          greaterThan("eps_pos", "(3.27)", "ε > 0 (leakage keeps k̂ bounded)", p.eps, 0),
          positiveDefinite("Q_pd", "(3.40)", qText, Q)};
}

std::vector<SignalSpec> Absmc::signals() const {
  std::vector<SignalSpec> out;
  const int n = ctx_.dof;
  addJointSignals(out, n, "s", "rad/s", "PID sliding variable s (3.20)");
  addJointSignals(out, n, "khat", "rad/s²", "adaptive switching gain k̂ (3.27)");
  addJointSignals(out, n, "z1_", "rad·s", "z1 = ∫e dt (3.7)");
  addJointSignals(out, n, "z2_", "rad", "z2 = e + c1 z1 (3.13)");
  if (surface_ == AbsmcSurface::nonlinear_pid)
    addJointSignals(out, n, "c1_", "1/s", "c1,i(e_i) = c1(1 − exp(−a|e_i|))");
  return out;
}

void Absmc::reset(const ControlInput&) {
  state_.integral.setZero();
  state_.khat = params_.khat0;
}

ControlStatus Absmc::compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept {
  const auto& p = params_;
  const int n = ctx_.dof;
  e_ = in.q - in.q_d;
  ed_ = in.qd - in.qd_d;
  // Surface (3.20) and the commanded acceleration of (3.28)–(3.29).
  for (int i = 0; i < n; ++i) {
    const double c1 = c1At(i, e_[i]);
    const double c2 = p.c2[i];
    c1_[i] = c1;
    s_[i] = ed_[i] + (c1 + c2) * e_[i] + c1 * c2 * state_.integral[i];
    v_[i] = in.qdd_d[i] - (c1 + c2) * ed_[i] - c1 * c2 * e_[i] - state_.khat[i] * smoothSign(s_[i], p.D) -
            p.W[i] * s_[i];
  }
  ctx_.nominal->computeMassMatrix(in.q, *data_);
  ctx_.nominal->computeBias(in.q, in.qd, *data_);
  tau.noalias() = data_->M * v_;
  tau += data_->h;

  std::size_t k = 0;
  for (int i = 0; i < n; ++i) signals[k++] = s_[i];
  for (int i = 0; i < n; ++i) signals[k++] = state_.khat[i];
  for (int i = 0; i < n; ++i) signals[k++] = state_.integral[i];
  for (int i = 0; i < n; ++i) signals[k++] = e_[i] + c1_[i] * state_.integral[i];
  if (surface_ == AbsmcSurface::nonlinear_pid)
    for (int i = 0; i < n; ++i) signals[k++] = c1_[i];

  // Integrators advance with Ts: z1 = ∫e (forward Euler) and the adaptive law
  // (3.27), solved exactly over the period (stable for every Ts, see discrete.hpp).
  const double Ts = ctx_.controlPeriod;
  for (int i = 0; i < n; ++i) {
    state_.integral[i] += Ts * e_[i];
    state_.khat[i] = adaptiveLawStep(kKhatStep, state_.khat[i], std::abs(s_[i]), p.Gamma[i], p.eps[i], Ts);
  }
  return tau.allFinite() ? ControlStatus::ok : ControlStatus::non_finite;
}

}  // namespace rl::ctrl
