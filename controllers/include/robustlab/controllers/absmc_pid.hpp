// Adaptive backstepping sliding mode control with a PID sliding surface
// (ABSMC-PID), thesis Section 3.2, (3.7)–(3.42), and its variant with a
// nonlinear PID surface (ABSMC-NPID), Section 5.5. One implementation with a
// surface option; two registrations (`absmc_pid`, `absmc_npid`).
//
// Backstepping variables (e = q − q_d, the tracking error):
//   z1 = ∫e dt                                                  (3.7)
//   z2 = e + c1 z1                                              (3.13)
//   s  = ė + (c1 + c2) e + c1 c2 ∫e dt   (PID surface)          (3.20)
// Control law (nominal model M, C, G of the scenario):
//   τ_eq = C q̇ + G + M (q̈_d − (c1 + c2) ė − c1 c2 e)          (3.28)
//   τ_sw = −M (k̂∘sign(s) + W s)                                (3.29)
//   τ    = τ_eq + τ_sw                                          (3.30)
// Adaptive switching gain with leakage:
//   dk̂/dt = Γ (|s| − ε k̂)                                      (3.27)
// On the nominal model this gives the reaching law ṡ = −k̂∘sign(s) − W s (3.26).
//
// Surface option:
//   pid            c1 constant (absmc_pid);
//   nonlinear_pid  c1,i(e_i) = c1 (1 − exp(−a |e_i|)), a = 100 1/rad in the
//                  thesis (absmc_npid, Section 5.5). The thesis writes c1(z1)
//                  but calls it "tracking error dependent"; SPEC 3 fixes e.
//                  The varying c1 is used pointwise in s and τ_eq; the terms
//                  of ċ1 in ṡ are neglected, as in the thesis's experiment.
//
// Parameters: c1, c2 (surface gains, per joint, 1/s), W (proportional
// reaching gain, 1/s), Γ (adaptation rate), ε (leakage), k̂(0), D (boundary
// layer: sign(s) → s/(|s| + D)), and for the nonlinear surface a (rate of the
// exponential). Defaults: absmc_pid (3.42): c1 = 20, c2 = 0.1, W = 60,
// Γ = 10, ε = 0.001, D = 0.001 (Section 3.2.4); absmc_npid: Section 5.5,
// c1 = 15, c2 = 20, W = 10, Γ = 100, ε = 1, a = 100, D = 0.
//
// Stability conditions (evaluated by conditions()):
//   c1, c2, W, Γ, ε > 0                                        (3.11), (3.18), (3.26), (3.27)
//   Q of (3.40) positive definite; per joint the blocks are
//     [[c1, −½, 0], [−½, c2, −½], [0, −½, W]] and ½ε,
//   i.e. c1 > 0, c1 c2 > ¼, W (c1 c2 − ¼) > c1/4 (margin = λ_min(Q)).
//   For the nonlinear surface Q is evaluated with the saturated value
//   c1,i = c1 (large errors); near e = 0, c1,i → 0 and (3.40) no longer
//   holds: the thesis gives no proof for that variant (stated in the
//   condition's text).
//   The remaining requirement k > |M⁻¹| F̄ (3.39) is on the unknown
//   uncertainty bound and is met by adaptation; it is not evaluated.
//
// Discretisation: after τ is computed, ∫e advances with forward Euler at Ts
// and k̂ with the exact solution of (3.27) over Ts (adaptiveLawStep,
// AdaptiveStep::exact, discrete.hpp). Why exact for (3.27): forward Euler's
// factor 1 − ΓεTs is −3.8 with the Section 5.5 gains (Γ = 100, ε = 1) at
// 48 ms, which made k̂ alternate in sign and diverge; reset() sets ∫e = 0 and k̂ = k̂(0) (parameter khat0, default 0).
//
// Signals: s_i (sliding variable), khat_i (k̂), z1_i (∫e), z2_i, and for
// the nonlinear surface c1_i (the current c1,i(e_i)).
#pragma once

#include "robustlab/controllers/controller.hpp"
#include "robustlab/controllers/discrete.hpp"

namespace rl::ctrl {

enum class AbsmcSurface : std::uint8_t { pid, nonlinear_pid };

struct AbsmcParams {
  Vec c1, c2, W, Gamma, eps, khat0;
  double D = 0;
  double a = 100;  // nonlinear surface only
};

struct AbsmcState {
  Vec integral;  // z1 = ∫e dt
  Vec khat;      // adaptive switching gain
};

// Shared implementation; the surface is fixed by the derived class.
// How (3.27) is discretised (see the header comment).
inline constexpr AdaptiveStep kKhatStep = AdaptiveStep::exact;

class Absmc : public ControllerBase<AbsmcParams, AbsmcState> {
 public:
  Absmc(const ControllerContext& ctx, AbsmcSurface surface, const std::vector<ParamField<AbsmcParams>>& table,
        const ControllerInfo& info);
  std::vector<ConditionResult> conditions() const override;
  std::vector<SignalSpec> signals() const override;
  void reset(const ControlInput& in) override;
  ControlStatus compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept override;
  AbsmcSurface surface() const { return surface_; }

 private:
  double c1At(int i, double e) const noexcept;
  AbsmcSurface surface_;
  std::unique_ptr<sim::ModelData> data_;
  Vec e_, ed_, s_, v_, c1_;
};

// absmc_pid: the PID surface of Section 3.2.
class AbsmcPid final : public Absmc {
 public:
  explicit AbsmcPid(const ControllerContext& ctx);
  static const ControllerInfo& describe();
};

// absmc_npid: the nonlinear PID surface of Section 5.5.
class AbsmcNpid final : public Absmc {
 public:
  explicit AbsmcNpid(const ControllerContext& ctx);
  static const ControllerInfo& describe();
};

}  // namespace rl::ctrl
