#include "robustlab/controllers/abftsmc.hpp"

#include "robustlab/controllers/conditions.hpp"
#include "robustlab/controllers/discrete.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

namespace rl::ctrl {

namespace {
using P = AbftsmcParams;

const std::vector<ParamField<P>>& table() {
  static const std::vector<ParamField<P>> t = {
      scalarParam(&P::beta, {.name = "beta", .symbol = "β", .unit = "", .defaultValue = 1.5, .min = 0, .max = 1e3,
                             .minExclusive = true, .tunable = true,
                             .description = "weight of the terminal term in s = z1 + β|z2|^δ∘sign(z2)",
                             .equation = "(4.9)"}),
      scalarParam(&P::delta, {.name = "delta", .symbol = "δ", .unit = "", .defaultValue = 5.0 / 7.0, .min = 0,
                              .max = 3, .minExclusive = true, .tunable = true,
                              .description = "terminal exponent; the theory needs 1 < δ < 2, Section 4.3 prints 5/7",
                              .equation = "(4.7), (4.9)"}),
      jointParam(&P::c1, {.name = "c1", .symbol = "c₁", .unit = "1/s", .defaultValue = 3, .min = 0, .max = 1e4,
                          .minExclusive = true, .tunable = true,
                          .description = "first backstepping gain: α1 = −c1 z1 + q̇_d, z2 = ż1 + c1 z1",
                          .equation = "(4.5)"}),
      jointParam(&P::W, {.name = "W", .symbol = "W", .unit = "1/s", .defaultValue = 1, .min = 0, .max = 1e5,
                         .tunable = true, .description = "proportional reaching gain of ṡ = −k̂∘|s|^ρ∘sign(s) − W s",
                         .equation = "(4.13)"}),
      jointParam(&P::Gamma, {.name = "Gamma", .symbol = "Γ", .unit = "1/s", .defaultValue = 10, .min = 0, .max = 1e5,
                             .tunable = true, .description = "adaptation rate of dk̂/dt = Γ(|s|^(ρ+1) − ε k̂)",
                             .equation = "(4.14)"}),
      jointParam(&P::eps, {.name = "eps", .symbol = "ε", .unit = "", .defaultValue = 0.1, .min = 0, .max = 1e3,
                           .tunable = true, .description = "leakage of the adaptive law (4.14)",
                           .equation = "(4.14)"}),
      scalarParam(&P::rho, {.name = "rho", .symbol = "ρ", .unit = "", .defaultValue = 0.3, .min = 0, .max = 2,
                            .tunable = true, .description = "power-rate exponent of the reaching law; 0 < ρ < 1",
                            .equation = "(4.13)"}),
      jointParam(&P::Mbar, {.name = "Mbar", .symbol = "M̄", .unit = "kg·m²", .defaultValue = 0.5, .min = 0,
                            .max = 1e4, .minExclusive = true, .tunable = true,
                            .description = "constant diagonal inertia estimate used by the TDE and the law "
                                           "(Section 4.3: diag{0.5, 0.1})",
                            .equation = "(4.23), (4.24)"}),
      jointParam(&P::khat0, {.name = "khat0", .symbol = "k̂(0)", .unit = "", .defaultValue = 0, .min = 0, .max = 1e5,
                             .tunable = false, .description = "initial adaptive gain at reset", .equation = "(4.14)"}),
      scalarParam(&P::eps_z, {.name = "eps_z", .symbol = "ε_z", .unit = "rad/s", .defaultValue = 1e-3, .min = 0,
                              .max = 10, .minExclusive = true, .tunable = true,
                              .description = "regularisation for δ > 1: |z2|^(1−δ) → (|z2| + ε_z)^(1−δ)",
                              .equation = "not in the thesis"}),
      scalarParam(&P::D, {.name = "D", .symbol = "D", .unit = "rad", .defaultValue = 0, .min = 0, .max = 10,
                          .tunable = true, .description = "boundary layer: sign(s) → s/(|s| + D); 0 = the exact sign",
                          .equation = "not in the thesis"}),
      scalarParam(&P::delay_steps, {.name = "delay_steps", .symbol = "L/Ts", .unit = "", .defaultValue = 1, .min = 1,
                                    .max = kAbftsmcMaxDelay, .tunable = false,
                                    .description = "TDE delay L in control periods (a whole number; L = Ts in 4.3)",
                                    .equation = "(4.22), (4.23)", .kind = ParamKind::integer}),
  };
  return t;
}

double signOf(double x) noexcept { return (x > 0) - (x < 0); }

// Deterministic configurations at which the TDE condition is checked: q = 0,
// then points of a quasi-random (golden-ratio) sequence over [−π, π)^n.
std::vector<Vec> sampleConfigurations(int n) {
  std::vector<Vec> out;
  out.push_back(Vec::Zero(n));
  constexpr int kSamples = 64;
  for (int k = 1; k <= kSamples; ++k) {
    Vec q(n);
    for (int i = 0; i < n; ++i) {
      const double x = std::fmod(k * (0.6180339887498949 + 0.1 * i) + 0.37 * i, 1.0);
      q[i] = (2 * x - 1) * std::numbers::pi;
    }
    out.push_back(q);
  }
  return out;
}
}  // namespace

const ControllerInfo& Abftsmc::describe() {
  static const ControllerInfo info{
      "abftsmc", "Adaptive backstepping fast terminal SMC with time-delay estimation (ABFTSMC)", "(4.3)–(4.25)",
      "τ = sat(Ĥ + M̄(q̈d − c1ż1) − (δβ)⁻¹|z2|^(1−δ)∘M̄(ż1 + k̂∘|s|^ρ∘sign(s) + W s)),  "
      "Ĥ = τ(t−L) − M̄ q̈(t−L),  s = z1 + β|z2|^δ∘sign(z2)",
      specsOf(table())};
  return info;
}

Abftsmc::Abftsmc(const ControllerContext& ctx)
    : ControllerBase(ctx, table(), describe()),
      z1_(Vec::Zero(ctx.dof)),
      z1d_(Vec::Zero(ctx.dof)),
      z2_(Vec::Zero(ctx.dof)),
      s_(Vec::Zero(ctx.dof)),
      H_(Vec::Zero(ctx.dof)) {
  state_.khat = Vec::Zero(ctx.dof);
  state_.tauDelay = Mat::Zero(ctx.dof, kAbftsmcMaxDelay);
  state_.qddDelay = Mat::Zero(ctx.dof, kAbftsmcMaxDelay);
}

std::vector<ConditionResult> Abftsmc::conditions() const {
  const auto& p = params_;
  std::vector<ConditionResult> out;
  {
    ConditionResult r{"delta_range", "(4.7)", "1 < δ < 2 (non-singular fast terminal surface)", false, 0, ""};
    r.margin = std::min(p.delta - 1.0, 2.0 - p.delta);
    r.holds = r.margin > 0;
    std::ostringstream os;
    os << "δ = " << p.delta;
    if (p.delta < 1) os << "; δ < 1: ṡ (4.16) contains |z2|^(δ−1), singular at z2 = 0";
    r.detail = os.str();
    out.push_back(r);
  }
  {
    ConditionResult r{"rho_range", "(4.13), (4.40)", "0 < ρ < 1 (power-rate reaching, finite time)", false, 0, ""};
    r.margin = std::min(p.rho, 1.0 - p.rho);
    r.holds = r.margin > 0;
    r.detail = "ρ = " + std::to_string(p.rho);
    out.push_back(r);
  }
  out.push_back(greaterThan("beta_pos", "(4.7)", "β > 0", p.beta, 0));
  out.push_back(greaterThan("c1_pos", "(4.5)", "c1 > 0", p.c1, 0));
  out.push_back(greaterThan("W_pos", "(4.13)", "W > 0", p.W, 0));
  out.push_back(greaterThan("Gamma_pos", "(4.14)", "Γ > 0", p.Gamma, 0));
  out.push_back(greaterThan("eps_pos", "(4.14)", "ε > 0 (leakage keeps k̂ bounded)", p.eps, 0));

  // TDE contraction: 2M(q) − M̄ ≻ 0 over the sampled configurations.
  if (ctx_.nominal) {
    auto data = ctx_.nominal->makeData();
    double worst = std::numeric_limits<double>::infinity();
    Vec worstQ;
    for (const auto& q : sampleConfigurations(ctx_.dof)) {
      ctx_.nominal->computeMassMatrix(q, *data);
      Mat A = 2.0 * data->M;
      A.diagonal() -= p.Mbar;
      Eigen::SelfAdjointEigenSolver<Mat> es(A, Eigen::EigenvaluesOnly);
      const double l = es.eigenvalues().minCoeff();
      if (l < worst) {
        worst = l;
        worstQ = q;
      }
    }
    out.push_back({"tde_contraction", "(4.26), TDC",
                   "2 M(q) − M̄ ≻ 0 (‖I − M^(−½) M̄ M^(−½)‖ < 1: the TDE error stays bounded)", worst > 0, worst,
                   "M̄ = " + formatVec(p.Mbar) + "; smallest eigenvalue of 2M − M̄ over 65 configurations " +
                       std::to_string(worst) + " kg·m² at q = " + formatVec(worstQ)});
  }
  // L of (4.22) is a whole number of control periods by its parameter kind (integer): no condition.
  return out;
}

std::vector<SignalSpec> Abftsmc::signals() const {
  std::vector<SignalSpec> out;
  const int n = ctx_.dof;
  addJointSignals(out, n, "s", "rad", "fast terminal sliding variable s (4.9)");
  addJointSignals(out, n, "khat", "", "adaptive gain k̂ (4.14)");
  addJointSignals(out, n, "z1_", "rad", "z1 = q − q_d (4.3)");
  addJointSignals(out, n, "z2_", "rad/s", "z2 = ż1 + c1 z1 (4.6)");
  addJointSignals(out, n, "H", "N·m", "TDE Ĥ = τ(t−L) − M̄q̈(t−L) (4.23)");
  return out;
}

void Abftsmc::reset(const ControlInput&) {
  state_.khat = params_.khat0;
  state_.tauDelay.setZero();
  state_.qddDelay.setZero();
  state_.head = 0;
  state_.filled = 0;
}

ControlStatus Abftsmc::compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept {
  const auto& p = params_;
  const int n = ctx_.dof;
  auto& st = state_;

  // Delay buffer: push (τ(t − Ts), q̈(t − Ts)), read the pair of t − L.
  st.tauDelay.col(st.head) = in.tauPrev;
  st.qddDelay.col(st.head) = in.qdd;
  st.filled = std::min(st.filled + 1, kAbftsmcMaxDelay);
  const int m = std::clamp(static_cast<int>(std::lround(p.delay_steps)), 1, kAbftsmcMaxDelay);
  const int back = std::min(m, st.filled) - 1;
  const int col = (st.head - back + kAbftsmcMaxDelay) % kAbftsmcMaxDelay;
  st.head = (st.head + 1) % kAbftsmcMaxDelay;
  // Ĥ (4.23) with the diagonal M̄.
  H_ = st.tauDelay.col(col) - p.Mbar.cwiseProduct(st.qddDelay.col(col));

  z1_ = in.q - in.q_d;
  z1d_ = in.qd - in.qd_d;
  z2_ = z1d_ + p.c1.cwiseProduct(z1_);
  const double invDeltaBeta = 1.0 / (p.delta * p.beta);
  for (int i = 0; i < n; ++i) {
    const double az2 = std::abs(z2_[i]);
    // Surface (4.9).
    s_[i] = z1_[i] + p.beta * std::pow(az2, p.delta) * signOf(z2_[i]);
    // |z2|^(1−δ), regularised for δ > 1.
    const double factor = p.delta > 1 ? std::pow(az2 + p.eps_z, 1.0 - p.delta) : std::pow(az2, 1.0 - p.delta);
    const double reach = z1d_[i] + st.khat[i] * std::pow(std::abs(s_[i]), p.rho) * smoothSign(s_[i], p.D) +
                         p.W[i] * s_[i];
    // Law (4.24).
    double u = H_[i] + p.Mbar[i] * (in.qdd_d[i] - p.c1[i] * z1d_[i]) - invDeltaBeta * factor * p.Mbar[i] * reach;
    // Saturation (4.25).
    if (i < ctx_.torqueLimit.size() && std::isfinite(ctx_.torqueLimit[i]))
      u = std::clamp(u, -ctx_.torqueLimit[i], ctx_.torqueLimit[i]);
    tau[i] = u;
  }

  std::size_t k = 0;
  for (int i = 0; i < n; ++i) signals[k++] = s_[i];
  for (int i = 0; i < n; ++i) signals[k++] = st.khat[i];
  for (int i = 0; i < n; ++i) signals[k++] = z1_[i];
  for (int i = 0; i < n; ++i) signals[k++] = z2_[i];
  for (int i = 0; i < n; ++i) signals[k++] = H_[i];

  // Adaptive law (4.14), solved exactly over the period (see discrete.hpp).
  const double Ts = ctx_.controlPeriod;
  for (int i = 0; i < n; ++i)
    st.khat[i] = adaptiveLawStep(kAbftsmcKhatStep, st.khat[i], std::pow(std::abs(s_[i]), p.rho + 1.0), p.Gamma[i], p.eps[i], Ts);
  return tau.allFinite() ? ControlStatus::ok : ControlStatus::non_finite;
}

}  // namespace rl::ctrl
