// Integral adaptive dynamic surface control (IADSC), thesis Section 2.3,
// (2.37)–(2.76).
//
// The plant is augmented with an integrator, τ̇ = u (2.5):
//   z1 = q − q_d,  ż1 = q̇ − q̇_d                                      (2.37)
//   s1 = z2 = ż1 + c1 z1                                              (2.42)
//   α_τ = C q̇ + G − M (c1 ż1 − q̈_d + k1∘s1/(|s1| + D) + W1 s1)       (2.61)
//   α̇_f = (α_τ − α_f)/T_f   (first-order dynamic-surface filter)      (2.49)
//   s2 = τ − α_f                                                      (2.52)
//   u  = (α_τ − α_f)/T_f − k̂2∘sign(s2) − W2 s2                        (2.59)
//   dk̂2/dt = Γ (|s2| − ε k̂2)   (adaptive gain with leakage ε)         (2.58)
//   τ  = ∫ u dt                                                       (2.60)
// with the nominal model M, C, G. (2.61) is (2.47) with sign(s1) replaced by
// the boundary layer s1/(|s1| + D), 0 < D < 1 (the thesis's regularisation,
// so that τ, which contains α_τ, does not chatter). sign(s2) stays exact: it
// is integrated once more before it reaches τ. All gains are diagonal, given
// per joint.
//
// Discrete implementation (SPEC 3): the three states α_f, k̂2 and τ advance
// with the control period Ts: α_f and τ by explicit Euler steps,
//   α_f ← α_f + Ts (α_τ − α_f)/T_f,  τ ← τ + Ts u,
// and k̂2 by the exact solution of the leaky law (2.58) over Ts
// (adaptiveLawStep, AdaptiveStep::exact, discrete.hpp):
//   k̂2 ← a k̂2 + (1 − a)|s2|/ε,  a = e^(−ΓεTs).
// Why exact for (2.58): with the presets' Γε = 10 1/s at Ts = 0.5 ms
// (ΓεTs = 0.005) it differs from Euler by O((ΓεTs)²) ≈ 1e−5 relative, but a
// user who tunes Γ or Ts up (ΓεTs > 2, e.g. Γ = 1e4 at 1 ms) would make the
// Euler update alternate in sign and diverge; the exact step cannot.
// all evaluated at sample k; the new τ is commanded for the coming period.
// Because u contains the same (α_τ − α_f)/T_f that moves α_f, the discrete
// surface obeys s2 ← s2 − Ts (k̂2 sign(s2) + W2 s2) exactly. The explicit filter
// step is stable for Ts < 2 T_f. Initial state: τ = 0 (2.60 integrates from
// 0), α_f = 0 (the filter starts at rest), k̂2 = k̂2(0) (parameter khat0).
// Anti-windup: where the actuator has a finite limit the integrator τ is
// held inside ±limit. The adaptation law is the thesis's, unchanged: while τ
// is held at the limit |s2| cannot vanish and k̂2 grows (at most to
// max|s2|/ε); the leakage brings it back at the rate Γε once τ is free.
//
// Parameters (defaults: the 2.3.4.1 regulation experiment; the
// ch2-yang-tracking preset sets those of (2.78)):
//   c1 [1/s] = 5, k1 [rad/s²] = 30, W1 [1/s] = 10, W2 [1/s] = 100,
//   ε [s] = 0.1 (leakage), Γ [1/s²] = 100 (adaptation gain), D [rad/s] = 0.001,
//   T_f [s] = 0.029, khat0 [N·m/s] = 0.
// Analysis-only parameters (they change no torque, only the conditions):
//   fbar [N·m] = 10   bound f1 on the unmodelled torques (friction, model
//                     error), (2.4); 10 N·m covers the ch2-regulation mass
//                     error (|ΔG| ≤ 7.4 N·m). ch2-yang-tracking sets its
//                     friction bound.
//   ybar [N·m] = 1    bound ȳ on the filter error |α_f − α_τ| (2.51); the
//                     signal y_i shows the value reached in a run.
//   z1bar [rad] = 1   bound on |z1| in (2.69) (Remark 5 takes
//                     max|q| + max|q_d|); 1 rad is the ch2-regulation step.
//   k2d [N·m/s] = 2   the comparison gain k_2d of (2.63) used in (2.68) and
//                     in the ultimate bound (2.74)–(2.76).
//
// Stability conditions (per joint; margin = smallest over joints):
//   (2.68)  k_2d > μ_min⁻¹ s̄1,  s̄1 = c1 z̄1 (|s1| at rest with |z1| = z̄1)
//   (2.69)  k1 > μ_min⁻¹ (f̄ + ȳ) + z̄1   — the k1 bound of Remark 5
//   (2.71)  ½ Γ ε > 0
//   (2.72)  c1, W1, W2 > 0
//   (2.74)  ρ/(2ψ) < 1 with ρ = ½ k_2dᵀ ε k_2d, ψ = λ_min(P⁻¹Q)
//           = min(c1, W1, W2, ½Γε); the detail gives the bound (2.76)
//           |z1| ≤ √(ρ/ψ).
//   0 < D < 1 (the boundary layer of (2.61)); Ts < 2 T_f (discrete filter).
// μ_min is the smallest eigenvalue of the nominal M(q) over sampled
// configurations (every joint over [−π, π]).
//
// Signals per joint i: z1_i, s1_i, s2_i, khat2_i (k̂2), alphaf_i (α_f),
// y_i (= α_f − α_τ, the filter error of (2.50)).
#pragma once

#include "robustlab/controllers/controller.hpp"
#include "robustlab/controllers/discrete.hpp"

namespace rl::ctrl {

struct IadscParams {
  Vec c1, k1, W1, W2, Gamma, eps, khat0;
  double D = 0.001, Tf = 0.029;
  double fbar = 10, ybar = 1, z1bar = 1, k2d = 2;
};

struct IadscState {
  Vec tau, alphaF, khat2;
};

// How (2.58) is discretised (see the header comment).
inline constexpr AdaptiveStep kKhat2Step = AdaptiveStep::exact;

class Iadsc final : public ControllerBase<IadscParams, IadscState> {
 public:
  explicit Iadsc(const ControllerContext& ctx);
  static const ControllerInfo& describe();
  std::vector<ConditionResult> conditions() const override;
  std::vector<SignalSpec> signals() const override;
  void reset(const ControlInput& in) override;
  ControlStatus compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept override;

  // Smallest eigenvalue of the nominal inertia matrix over sampled configurations.
  double muMin() const { return muMin_; }

 private:
  std::unique_ptr<sim::ModelData> data_;
  double muMin_ = 0;
  Vec z1_, dz1_, s1_, s2_, a_, alphaTau_, dAlphaF_, u_, y_;
};

// Smallest eigenvalue of M(q) over a deterministic set of configurations
// (a grid for up to two joints, plus fixed pseudo-random samples).
double inertiaLowerBound(const sim::RigidBodyModel& model);

}  // namespace rl::ctrl
