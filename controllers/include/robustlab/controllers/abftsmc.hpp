// Adaptive backstepping fast terminal sliding mode control with time-delay
// estimation (ABFTSMC), thesis Chapter 4, (4.3)–(4.25), as stated in SPEC 3.
//
// Backstepping variables and surface (e = q − q_d):
//   z1 = q − q_d,  z2 = ż1 + c1 z1                               (4.3), (4.6)
//   s  = z1 + β |z2|^δ ∘ sign(z2)                                (4.9)
// Control law with time-delay estimation (TDE) of H = C q̇ + G + τ_f:
//   Ĥ = τ(t − L) − M̄ q̈(t − L)                                    (4.23)
//   τ = Ĥ + M̄ (q̈_d − c1 ż1)
//         − (δβ)⁻¹ |z2|^(1−δ) ∘ M̄ (ż1 + k̂∘|s|^ρ∘sign(s) + W s)   (4.24)
//   τ_applied = sat_{τ_L}(τ)                                     (4.25)
//   dk̂/dt = Γ (|s|^(ρ+1) − ε k̂)                                 (4.14)
// M̄ is a constant diagonal estimate of the inertia matrix (Section 4.3:
// diag{0.5, 0.1}); the controller uses no other model term.
//
// TDE inputs: τ(t − L) is ControlInput.tauPrev (the torque applied during
// the previous period, i.e. after saturation) and q̈(t − L) is
// ControlInput.qdd (the sensor's acceleration estimate over that period).
// With L = Ts (delay_steps = 1) these are used directly; for L = m·Ts the
// pairs are kept in a fixed-size delay buffer in the State (m ≤ 16). At the
// first step τ(t − L) = 0 and q̈(t − L) = 0, so Ĥ starts at 0.
//
// Regularisation: for δ > 1 the factor |z2|^(1−δ) is singular at z2 = 0
// while z1 ≠ 0; it is replaced by (|z2| + ε_z)^(1−δ), ε_z > 0 (parameter
// eps_z, default 1e−3 rad/s: the factor is then at most ε_z^(1−δ), e.g.
// 2.0 for δ = 1.1, 31.6 for δ = 1.5). For δ ≤ 1 the factor is bounded and
// used exactly. sign(s) is exact unless the boundary layer D > 0.
//
// Discretisation of (4.14): the exact solution of the leaky law over Ts with
// |s|^(ρ+1) held (adaptiveLawStep, AdaptiveStep::exact, discrete.hpp). Why
// exact: the Section 5.6 gains (Γ = 20, ε = 1) at 48 ms give ΓεTs = 0.96,
// where Euler's factor 1 − ΓεTs = 0.04 is a step from sign reversal
// (ΓεTs > 1) and two from instability (> 2).
//
// Parameters: β (surface weight), δ (terminal exponent), c1 (first
// backstepping gain, per joint), W (proportional reaching gain), Γ
// (adaptation rate), ε (leakage), ρ (power-rate exponent), M̄ (diagonal
// inertia estimate, per joint), k̂(0), eps_z, D, delay_steps (L/Ts).
// Defaults: Section 4.3 (the experiment where the controller first appears):
// β = 1.5, δ = 5/7, c1 = 3, W = 1, Γ = 10, ε = 0.1, ρ = 0.3, L = Ts.
// M̄ defaults to 0.5 on every joint because a declared default is one value
// per parameter; the Section 4.3 presets set M̄ = [0.5, 0.1].
//
// Stability conditions (conditions()):
//   1 < δ < 2 (4.7): the non-singular terminal surface; Section 4.3 prints
//     δ = 5/7, which FAILS it: the control law (4.24) stays bounded, but ṡ
//     (4.16) contains |z2|^(δ−1) = |z2|^(−2/7), so the reaching-law argument
//     (4.27)–(4.40) does not hold at z2 = 0. Supported and flagged.
//   0 < ρ < 1 (4.13), (4.40); β > 0 (4.7); c1 > 0 (4.5); W > 0 (4.13);
//   Γ > 0, ε > 0 (4.14);
//   TDE: 2 M(q) − M̄ ≻ 0 (equivalently ‖I − M^(−½) M̄ M^(−½)‖ < 1, the
//     time-delay-control contraction condition of Youcef-Toumi & Ito that
//     keeps ΔH (4.26) bounded), evaluated on the nominal model over a fixed
//     set of configurations; margin = smallest eigenvalue, kg·m²;
//   delay_steps is a whole number (L a multiple of Ts).
// The bound (4.33) on k is on the unknown TDE error and is not evaluated.
//
// Signals: s_i, khat_i, z1_i, z2_i, H_i (Ĥ).
#pragma once

#include "robustlab/controllers/controller.hpp"
#include "robustlab/controllers/discrete.hpp"

namespace rl::ctrl {

struct AbftsmcParams {
  Vec c1, W, Gamma, eps, Mbar, khat0;
  double beta = 1.5, delta = 5.0 / 7.0, rho = 0.3, eps_z = 1e-3, D = 0, delay_steps = 1;
};

inline constexpr int kAbftsmcMaxDelay = 16;

struct AbftsmcState {
  Vec khat;
  Mat tauDelay;  // columns: past τ(t − jTs), ring buffer
  Mat qddDelay;  // columns: past q̈(t − jTs)
  int head = 0;    // next column to write
  int filled = 0;  // columns written so far (≤ kAbftsmcMaxDelay)
};

// How (4.14) is discretised (see the header comment).
inline constexpr AdaptiveStep kAbftsmcKhatStep = AdaptiveStep::exact;

class Abftsmc final : public ControllerBase<AbftsmcParams, AbftsmcState> {
 public:
  explicit Abftsmc(const ControllerContext& ctx);
  static const ControllerInfo& describe();
  std::vector<ConditionResult> conditions() const override;
  std::vector<SignalSpec> signals() const override;
  void reset(const ControlInput& in) override;
  ControlStatus compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept override;

 private:
  Vec z1_, z1d_, z2_, s_, H_;
};

}  // namespace rl::ctrl
