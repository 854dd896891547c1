// Integral backstepping sliding mode control (IBSMC) of the cart-pendulum,
// thesis Section 2.2.4.1 and Appendix A.4, (A.16)–(A.52), with the SPEC 2.3
// model (C12 = −m_p l θ̇ sin θ; the fd2 signs of (A.15), (A.17) corrected).
// q = [y, θ], θ = 0 upright; output τ = [f1, 0]. All model terms come from the
// controller's nominal model. It is a regulator: y and θ below are the errors
// y − y_d, θ − θ_d for a constant q_d (the presets use q_d = [0, 0]; θ_d ≠ 0 is
// not an equilibrium), and the model terms use the measured θ. θ is not
// wrapped (see the swing-up below).
//
// Control law (stabilisation about the upright; the swing-up is below):
// 1. Partial feedback linearisation (A.16): f1 = (d/m22) v + θ̇ C12 − m12 g21/m22
//    turns the plant into ÿ = v + h1, θ̈ = m_p g l sin θ/m22 − (m12/m22) v + h2 (A.17).
// 2. Backstepping (A.21)–(A.37), with a1 = c1 + h̄3 and a2 = c2 + h̄4:
//    z1 = θ + k1 y + k2 (m12 ẏ + m22 θ̇)                       (A.21)
//    ż1 = ζ θ̇ + k1 ẏ + k2 m_p g l sin θ,  ζ = 1 − k2 m_p l ẏ sin θ   (A.23)
//    z2 = ż1 + a1 z1                      (= ζθ̇ − α1, (A.25)–(A.26))
//    z̈1 = η1 + η2 v                                              (A.30)
//      η1 = −k2 m_p l ẏ θ̇² cos θ + k2 m_p g l θ̇ cos θ + ζ m_p g l sin θ/m22
//      η2 = −ζ m12/m22 − k2 m_p l θ̇ sin θ + k1
//    z3 = η2 v + η1 + a1 ż1 + a2 z2       (= η2 v − α_v, (A.33)–(A.34))
// 3. Sliding surface (A.41) s = σ1 z1 + σ2 z2 + z3 and control (A.48)
//    ξ = −(1/η̄2)[σ1 ż1 + σ2 ż2 + η̇2 v + η̇1 + a1 z̈1 + a2 ż2 + W sign(s) + κ s]
//    with ż2 = z̈1 + a1 ż1, so that ṡ = −W sign(s) − κ s on the nominal model.
//    (The thesis prints "z̈3 h̄3" in (A.46)/(A.48) for z̈1 h̄3, a typo.)
//    η̇1, η̇2 are exact time derivatives along ÿ = v, θ̈ from (A.17b)
//    (forward-mode automatic differentiation).
// 4. Integral block (A.49): v = ∫ξ dt (advanced with Ts), then f1 from (A.50)
//    and the saturation (A.52) f1 = f̄1 sat(f1/f̄1).
//
// Regularisations: η̄2 = sign(η2)·max(|η2|, ε) (A.48, the thesis's piecewise
// definition); sign() exact unless the boundary layer D > 0 (SPEC 3);
// anti-windup (not in the thesis, parameter anti_windup, default on): while
// (A.52) saturates f1, the integrator state v is set to the v that the
// saturated force realises on the nominal model, v = (f1 − θ̇ C12 + m12 g21/m22)
// m22/d. With the default gains both presets give the same result with and
// without it (TV 218.4 vs 215.3 N); after a failed catch it keeps the command
// finite (k_cy = k_cv = 0 on ch2-cartpole-matched: non-finite f1 at 1.2 s
// without it, a bounded — though failed — run with it).
//
// Swing-up (a documented deviation from the thesis). The IBSMC above is a
// local design: η2 = k1 − ζ m12/m22 − … is k1 + m_p l/m22 > 0 hanging and
// k1 − m_p l/m22 < 0 upright, so it passes through 0 on the way up, where
// only ε keeps ξ finite. With the IBSMC alone from θ = π (theta_catch =
// theta_drop = 10) the nominal pendulum is thrown over the top and keeps
// rotating (θ = 688 rad at 40 s on ch2-cartpole-matched), although the 2 kg
// one of ch2-cartpole-mismatched happens to be caught (see
// docs/reproduction/ch2-cartpole.md). The thesis's swing-up is the
// saturation (A.52) plus the sentence that f̄1 must "pump enough energy"; it
// gives no law. Here, while |θ| ≥ θ_catch, the same linearised plant (A.16)
// is driven by an energy-pumping cart acceleration
//    v = −a_max sat(k_ρ (ρ − ρ_t)) sat(θ̇ cos θ/ω0) − k_cy y − k_cv ẏ,
// clipped to ±a_max, where ρ = (1 − cos θ_apex)/2 ∈ [0, 1] is the energy
// deficit read at the last apex (θ̇ = 0). Pumping with −θ̇ cos θ adds energy
// (Ė = −m_p l cos θ θ̇ ÿ for the pendulum), and ρ needs no model, so the
// swing-up also works when the true m_p is 18× the nominal one (a model-based
// energy ½ m22 θ̇² + m_p g l (cos θ − 1) does not: with the nominal m_p its
// zero is below the true homoclinic orbit and the 2 kg pendulum never gets
// up). ρ_t = 0 while the pendulum moves towards θ = 0 (θ θ̇ < 0) and ρ_away
// while it moves away, so it arrives at the unwrapped θ = 0, not at ±2π:
// the metrics of e2 = θ are then meaningful. At rest hanging a kick
// v = a_max/2 starts the swing. When |θ| < θ_catch the IBSMC takes over with
// v(0) = the last swing-up v (bumpless, f1 does not jump); when |θ| > θ_drop
// it falls back to the swing-up with ρ = 0 (brake first).
//
// Parameters: k1, k2, c1, c2, σ1, σ2, W, κ, h̄3, h̄4, ε, f̄1 (thesis symbols,
// no values given), D, anti_windup; swing-up: k_ρ, a_max, ω0, ρ_away, k_cy,
// k_cv, θ_catch, θ_drop. Defaults (tuned, the thesis gives none):
//   k1 = 0.5, k2 = 22, c1 = 20, c2 = 0.1, σ1 = 0.2, σ2 = 40, W = 2, κ = 33,
//   h̄3 = h̄4 = 0.5, ε = 0.05, f̄1 = 50 N (= the preset's force limit);
//   k_ρ = 5, a_max = 10 m/s², ω0 = 0.5 rad/s, ρ_away = 0.05, k_cy = 2 s⁻²,
//   k_cv = 3 s⁻¹, θ_catch = 0.5 rad, θ_drop = 1.2 rad.
// How they were found: (1) a random search (20 000 sets) over k1, k2, c1, c2,
// σ1, σ2, κ of the largest real part of the closed loop (W = 0) linearised
// about the upright, on the nominal plant and on m_p = 0.5, 1, 2 kg; the
// chosen set has max Re λ = −2.07 s⁻¹ for both 0.11 and 2 kg (the thesis
// design, k1 = 1, k2 = 20, gives −2.47 nominal but +1.01 at 2 kg). With
// these gains the zeros of v → z1, roots of (b − k1) p² + k2 m_p l a p + k1 a
// (a = m_p g l/m22 = 25.4 s⁻², b = m_p l/m22 = 2.589 rad/m), are −2.07 ± 1.34j,
// and the motion on s = 0, z̈1 + (a1 + a2 + σ2) ż1 + (a1 a2 + σ2 a1 + σ1) z1 = 0,
// has poles −20.5, −40.6 s⁻¹. (2) A `labctl run` sweep of the swing-up on
// both presets (Ts = 0.5 ms) over k_ρ ∈ {4, 5, 7}, a_max ∈ {8, …, 12},
// k_cy ∈ {1, 2}, k_cv ∈ {2, 3, 4}: 44 of 90 sets succeed on both; the
// defaults k_ρ = 5, a_max = 10 succeed for all six (k_cy, k_cv), a_max = 12
// for none (the catch fails on the nominal pendulum). The swing-up is a
// sequence of discrete swings, so success is not monotone in the gains; the
// table is in docs/reproduction/ch2-cartpole.md.
//
// Stability conditions (conditions()):
//   (A.21)/(A.51) minimum phase: 0 < k1 < m_p l/(J + m_p l²) and k2 > 0 —
//        the linearised zero dynamics of z1 are Hurwitz (derived here; the
//        thesis only says k1, k2 come "from the momentum equations");
//   (A.25), (A.33): c1 > 0, c2 > 0, h̄3 > 0, h̄4 > 0 (h̄ must exceed the
//        uncertainty bounds |h3m|, |h4m|, which are not known numerically);
//   (A.40) the surface is Hurwitz: a1 + a2 + σ2 > 0 and a1 a2 + σ2 a1 + σ1 > 0;
//   (A.44) V̇3 < 0: Q = [[a1, (σ1−1)/2, 0], [(σ1−1)/2, a2+σ2, −½], [0, −½, κ]] > 0
//        (V̇3 = −[z1 z2 s] Q [z1 z2 s]ᵀ − W|s| on the nominal model);
//   (A.47) W > 0, κ > 0;  (A.48) ε > 0 and ε < |η2(0)| = b − k1 (else the
//        regularisation is active at the upright itself);
//   (A.52) f̄1 ≤ the actuator's force limit (with the presets' 50 N and
//        f̄1 = 50 N: holds, margin 0; at a 30 N limit the catch fails).
// Signals: z1, z2, z3, s, v, xi, eta2, E (nominal energy, for plots), rho,
// mode (0 swing-up, 1 IBSMC).
#pragma once

#include "robustlab/controllers/controller.hpp"

namespace rl::ctrl {

struct IbsmcCartpoleParams {  // defaults: the table in ibsmc_cartpole.cpp
  double k1, k2, c1, c2, sigma1, sigma2, W, kappa, h3, h4, eps, f1bar, antiWindup, D;
  double kRho, aMax, omega0, rhoAway, kcy, kcv, thetaCatch, thetaDrop;
};
struct IbsmcCartpoleState {
  double v = 0;     // cart acceleration command, v = ∫ξ (A.49)
  bool stabilising = false;
  double rho = 1;      // swing-up: energy deficit (1 − cos θ_apex)/2 at the last apex
  double prevThd = 0;  // swing-up: θ̇ of the previous period (apex detection)
};

class IbsmcCartpole final : public ControllerBase<IbsmcCartpoleParams, IbsmcCartpoleState> {
 public:
  // Throws std::invalid_argument unless the nominal model is a cart_pendulum.
  explicit IbsmcCartpole(const ControllerContext& ctx);
  static const ControllerInfo& describe();
  std::vector<ConditionResult> conditions() const override;
  std::vector<SignalSpec> signals() const override;
  void reset(const ControlInput& in) override;
  ControlStatus compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept override;

  // m_p l/(J + m_p l²) of the nominal model: the upper bound of k1.
  double k1Bound() const { return mp_ * l_ / (J_ + mp_ * l_ * l_); }

 private:
  double mc_, mp_, l_, J_, g_;
};

}  // namespace rl::ctrl
