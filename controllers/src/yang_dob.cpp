#include "robustlab/controllers/yang_dob.hpp"

#include "robustlab/controllers/discrete.hpp"

#include "robustlab/controllers/conditions.hpp"

#include <algorithm>
#include <cmath>

namespace rl::ctrl {

namespace {
ParamSpec spec(const char* name, const char* symbol, const char* unit, double def, double min, double max,
               bool minExclusive, const char* description, const char* equation) {
  return {.name = name, .symbol = symbol, .unit = unit, .defaultValue = def, .min = min, .max = max,
          .minExclusive = minExclusive, .tunable = true, .description = description, .equation = equation};
}

const std::vector<ParamField<YangDobParams>>& table() {
  using P = YangDobParams;
  static const std::vector<ParamField<P>> t = {
      jointParam(&P::phi, spec("phi", "φ", "1/s", 10, 0, 1e4, false, "slope of r = ė + φ e", "(A.57)")),
      jointParam(&P::k, spec("k", "k", "N·m·s/rad", 20, 0, 1e5, false, "linear gain of −k r", "(A.57)")),
      jointParam(&P::rho, spec("rho", "ρ", "N·m·s³/rad³", 5, 0, 1e5, false, "nonlinear damping −ρ r³", "(A.57)")),
      jointParam(&P::sigma, spec("sigma", "σ", "s/rad", 5, 0, 1e4, false, "nonlinear damping −σ |ŵ| r", "(A.57)")),
      jointParam(&P::delta, spec("delta", "δ", "N·m·rad/s", 0.05, 0, 1e4, true,
                                 "smoothing of the robust term η̂² r/(η̂|r| + δ)", "(A.57)")),
      jointParam(&P::gamma, spec("gamma", "γ", "N·m/rad", 50, 0, 1e6, false, "adaptation gain of η̂", "(A.58)")),
      jointParam(&P::eps, spec("eps", "ε", "rad/(N·m·s)", 0.001, 0, 1e3, false, "leakage of the η̂ law", "(A.58)")),
      jointParam(&P::lambda, spec("lambda", "λ", "s", 0.02, 0, 10, true,
                                  "time constant of the observer filter Q(s) = 1/(1 + λs)²", "(A.59)")),
      jointParam(&P::wbar, spec("wbar", "w̄", "N·m", 150, 0, 1e5, false,
                                "saturation of the disturbance estimate ŵ (not given in the thesis; see the header)",
                                "(A.59)")),
      jointParam(&P::mo, spec("mo", "m_o", "kg·m²", 1, 0, 1e4, false, "nominal inertia of the local model m_o ṙ = u + w",
                              "(A.59)")),
      jointParam(&P::eta0, {.name = "eta0", .symbol = "η̂(0)", .unit = "N·m", .defaultValue = 0, .min = 0, .max = 1e5,
                            .tunable = false, .description = "initial value of the adaptive gain η̂ (not given in the thesis)",
                            .equation = "(A.58)"}),
  };
  return t;
}
}  // namespace

const ControllerInfo& YangDob::describe() {
  static const ControllerInfo info{
      "yang_dob", "Decentralized adaptive robust control with disturbance observer (Yang et al.)", "(A.57)–(A.59)",
      "u = −k r − ρ r³ − σ|ŵ| r − ŵ − η̂² r/(η̂|r| + δ),  r = ė + φe,  ŵ = sat_w̄(Q(s)(m_o s r − u)),  "
      "dη̂/dt = γ(|r| − ε η̂)",
      specsOf(table())};
  return info;
}

YangDob::YangDob(const ControllerContext& ctx) : ControllerBase(ctx, table(), describe()) {
  const Vec zero = Vec::Zero(ctx.dof);
  state_.etaHat = state_.rLag = state_.uLag = state_.wRaw = zero;
}

std::vector<ConditionResult> YangDob::conditions() const {
  const auto& p = params_;
  Vec kRhoSigmaDelta(4 * ctx_.dof);
  kRhoSigmaDelta << p.k, p.rho, p.sigma, p.delta;
  Vec filter(3 * ctx_.dof);
  filter << p.lambda, p.wbar, p.mo;
  Vec adapt(2 * ctx_.dof);
  adapt << p.gamma, p.eps;
  return {greaterThan("phi_pos", "(A.57)", "φ > 0 (r = ė + φe is a stable filter of e)", p.phi, 0),
          greaterThan("gains_pos", "(A.57)", "k, ρ, σ, δ > 0", kRhoSigmaDelta, 0),
          atLeast("adaptation_nonneg", "(A.58)", "γ ≥ 0, ε ≥ 0", adapt, 0),
          greaterThan("observer_pos", "(A.59)", "λ > 0, w̄ > 0, m_o > 0", filter, 0)};
}

std::vector<SignalSpec> YangDob::signals() const {
  std::vector<SignalSpec> out;
  const int n = ctx_.dof;
  addJointSignals(out, n, "r", "rad/s", "filtered error r = ė + φe");
  addJointSignals(out, n, "what", "N·m", "disturbance estimate ŵ (A.59)");
  addJointSignals(out, n, "etahat", "N·m", "adaptive gain η̂ (A.58)");
  addJointSignals(out, n, "robust", "N·m", "robust term −η̂² r/(η̂|r| + δ) (A.57)");
  return out;
}

void YangDob::reset(const ControlInput& in) {
  const auto& p = params_;
  state_.rLag = (in.qd - in.qd_d) + p.phi.cwiseProduct(in.q - in.q_d);
  state_.uLag.setZero();
  state_.wRaw.setZero();
  state_.etaHat = p.eta0;
}

ControlStatus YangDob::compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept {
  const auto& p = params_;
  auto& st = state_;
  const int n = ctx_.dof;
  const double Ts = ctx_.controlPeriod;

  for (int i = 0; i < n; ++i) {
    const double a = 1.0 - std::exp(-Ts / p.lambda[i]);
    const double r = (in.qd[i] - in.qd_d[i]) + p.phi[i] * (in.q[i] - in.q_d[i]);
    // The torque held during the last period enters ū = u/(1 + λs).
    st.uLag[i] += a * (in.tauPrev[i] - st.uLag[i]);
    const double v = p.mo[i] / p.lambda[i] * (r - st.rLag[i]) - st.uLag[i];
    const double w = std::clamp(st.wRaw[i], -p.wbar[i], p.wbar[i]);
    const double eta = st.etaHat[i];
    const double robust = -eta * eta * r / (eta * std::abs(r) + p.delta[i]);
    tau[i] = -p.k[i] * r - p.rho[i] * r * r * r - p.sigma[i] * std::abs(w) * r - w + robust;

    // Observer lags and the adaptive gain advance with Ts.
    st.rLag[i] += a * (r - st.rLag[i]);
    st.wRaw[i] += a * (v - st.wRaw[i]);
    st.etaHat[i] = adaptiveLawStep(kEtaHatStep, eta, std::abs(r), p.gamma[i], p.eps[i], Ts);
    const auto j = static_cast<std::size_t>(i), m = static_cast<std::size_t>(n);
    signals[j] = r;
    signals[m + j] = w;
    signals[2 * m + j] = eta;
    signals[3 * m + j] = robust;
  }
  return tau.allFinite() ? ControlStatus::ok : ControlStatus::non_finite;
}

}  // namespace rl::ctrl
