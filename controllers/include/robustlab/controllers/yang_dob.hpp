// Decentralized adaptive robust control with disturbance observers of Yang,
// Fukushima and Qin (IEEE TCST 2012), as given in the thesis, Appendix A.8,
// (A.57)–(A.59). Used in Sections 2.3.4.2 and 3.2.4 as the comparison method.
//
// Each joint i is controlled from its own signals only (decentralized):
//   e = q − q_d,  r_i = ė_i + φ_i e_i
//   u_i = −k_i r_i − ρ_i r_i³ − σ_i |ŵ_i| r_i − ŵ_i − η̂_i² r_i/(η̂_i |r_i| + δ_i)   (A.57)
//   dη̂_i/dt = γ_i (|r_i| − ε_i η̂_i)                                        (A.58)
//   ŵ_i = sat_{w̄_i}( Q_i(s) (m_oi s r_i − u_i) ),  Q_i(s) = 1/(1 + λ_i s)²    (A.59)
// The local model is m_oi ṙ_i = u_i + w_i with w_i the lumped coupling and
// uncertainty; the observer low-passes w_i = m_oi ṙ_i − u_i. SPEC 3: the
// robust term uses η̂ in the numerator (the thesis prints η_it², a typo).
// No model of the arm is used: the nominal model is ignored.
//
// Implementation of the observer without differentiating r: with
// p = r/(1 + λs) (a first-order lag of r) and ū = u/(1 + λs),
//   (m_o s r − u)/(1 + λs) = (m_o/λ)(r − p) − ū =: v,
// and ŵ_raw = v/(1 + λs). Each first-order lag x' = (in − x)/λ advances with
// the control period Ts by its exact zero-order-hold step
//   x ← x + (1 − e^(−Ts/λ)) (in − x),
// which is stable for every λ > 0. u in the observer is the torque the plant
// received during the last period (after saturation), the input the local
// model actually saw. ŵ = ŵ_raw clipped to ±w̄ (the saturation is part of the
// law (A.59)); the filters themselves are not clipped. η̂ advances by the
// exact solution of the leaky law (A.58) over Ts (adaptiveLawStep,
// AdaptiveStep::exact, discrete.hpp), like every adaptive law here: with
// γε = 0.05 1/s at Ts = 0.5 ms it equals Euler to 1e−10 relative, and it
// stays stable and positive for any γ, ε, Ts a user may set (Euler's factor
// 1 − γεTs would turn negative beyond γεTs = 1).
// Initial state: p = r(0), ū = 0, ŵ_raw = 0, η̂ = η̂(0) (parameter eta0).
//
// Parameters (defaults: Yang et al.'s values listed after (A.59)):
//   φ [1/s] = 10, k [N·m·s/rad] = 20, ρ [N·m·s³/rad³] = 5, σ [s/rad] = 5,
//   δ [N·m·rad/s] = 0.05, γ [N·m/rad] = 50, ε [rad/(N·m·s)] = 0.001,
//   λ [s] = 0.02, m_o [kg·m²] = 1,
//   w̄ [N·m] = 150 — not given in the thesis: chosen to cover the lumped
//   disturbance of the A.7 arm on the ch2 trajectory (gravity ≤ 23 N·m,
//   M q̈_d ≤ 30 N·m, friction ≤ 23 N·m, ×1.5 after the parameter change),
//   below the ±200 N·m actuator limit;
//   eta0 = 0 — η̂(0), not given in the thesis.
//
// Stability conditions (A.57)–(A.59), as stated in the thesis: k, ρ, σ, δ > 0,
// γ ≥ 0, ε ≥ 0, λ > 0, w̄ > 0, φ > 0, m_o > 0. The parameter ranges admit
// k = ρ = σ = φ = w̄ = m_o = 0 (to switch a term off and study it), which the
// conditions then report as failing; δ > 0 and λ > 0 are enforced by the
// ranges because the law divides by them.
//
// Signals per joint i: r_i, what_i (ŵ), etahat_i (η̂), robust_i (the
// η̂-term of (A.57), N·m).
#pragma once

#include "robustlab/controllers/controller.hpp"
#include "robustlab/controllers/discrete.hpp"

namespace rl::ctrl {

struct YangDobParams {
  Vec phi, k, rho, sigma, delta, gamma, eps, lambda, wbar, mo, eta0;
};

struct YangDobState {
  Vec etaHat;   // adaptive gain η̂
  Vec rLag;     // p = r/(1 + λs)
  Vec uLag;     // ū = u/(1 + λs)
  Vec wRaw;     // Q(s)(m_o s r − u), before saturation
};

// How (A.58) is discretised (see the header comment).
inline constexpr AdaptiveStep kEtaHatStep = AdaptiveStep::exact;

class YangDob final : public ControllerBase<YangDobParams, YangDobState> {
 public:
  explicit YangDob(const ControllerContext& ctx);
  static const ControllerInfo& describe();
  std::vector<ConditionResult> conditions() const override;
  std::vector<SignalSpec> signals() const override;
  void reset(const ControlInput& in) override;
  ControlStatus compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept override;
};

}  // namespace rl::ctrl
