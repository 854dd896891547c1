// Integral backstepping sliding mode control (IBSMC), thesis Section 2.2,
// (2.5)–(2.30), with the correction of SPEC 3 to (2.17).
//
// The plant is augmented with an integrator, τ̇ = u (2.5), and backstepping
// runs over z1 → z2 → z3.
//
// Control law:
//   z1 = q − q_d,  ż1 = q̇ − q̇_d                                       (2.6)
//   z2 = ż1 + c1 z1                                                    (2.10)
//   α2 = C(q, q̇) q̇ + G(q) + M(q) (q̈_d − c2 z2 − c1 ż1)                (2.13)
//   z3 = τ − α2                                                        (2.16)
//   s  = σ1 z1 + σ2 z2 + z3                                            (2.19)
//   u  = η − σ1 ż1 − σ2 ż2 − k∘sign(s) − W s                           (2.22)
//   τ  = ∫ u dt                                                        (2.23)
// with η = dα2/dt (2.17), written out exactly:
//   η = Ċ q̇ + C q̈ + Ġ + Ṁ (q̈_d − c2 z2 − c1 ż1) + M (q⃛_d − c2 ż2 − c1 z̈1)
// where ż2 = z̈1 + c1 ż1 and z̈1 = q̈ − q̈_d. The thesis prints the Ṁ bracket
// with ż2 and ż1 (a typo, SPEC 3); the M bracket is the exact derivative of
// the α2 bracket. q̈ is not measured: it comes from the nominal model with
// the torque now acting, q̈ = M⁻¹(τ − C q̇ − G). Ṁ, Ċ, Ġ come from
// RigidBodyModel::computeTimeDerivatives (exact for the analytic models).
// All gains are diagonal and given per joint (c1 = diag(c1_i), …).
//
// Discrete implementation (SPEC 3): at sample k the controller computes u_k
// from the measurement and the torque τ_k applied during the last period,
// then integrates explicitly with the control period, τ_{k+1} = τ_k + Ts u_k,
// and commands τ_{k+1} for the coming period (zero-order hold). τ_0 = 0, as
// (2.23) integrates from 0. Anti-windup: where the actuator has a finite
// limit, the integrator state is held inside ±limit (the torque the plant can
// deliver), so z3 and q̈ use the torque actually applied.
// sign() is exact for D = 0, s/(|s| + D) with a boundary layer D > 0.
//
// Parameters (defaults: the 2.2.4.2 experiment, (2.33), k = [8, 8]):
//   c1 [1/s] = 20   convergence rate of z1 (2.8)
//   c2 [1/s] = 30   convergence rate of z2 (2.13)
//   σ1 [1/s²] = 10, σ2 [1/s] = 10   sliding-surface weights of z1, z2 (2.19)
//   k [N·m/s] = 8   switching gain of u (2.21), k ≥ h* bounds the uncertainty (2.24)
//   W [1/s] = 100   proportional reaching gain (2.21)
//   D [N·m] = 0     boundary layer of sign(s)
//
// Stability conditions (evaluated per joint, margin = smallest over joints):
//   (2.15)  c1 > ¼ c2⁻¹                      Step II, V̇2 < 0
//   (2.29)  c2 + σ2 > ¼ W⁻¹                  Schur complement of Q (Lemma 3)
//   (2.30)  c1 > ¼ (1 − σ1)² (c2 + σ2 − ¼ W⁻¹)⁻¹
//   Lemma 3 Q positive definite (smallest eigenvalue of the 3n×3n Q of (2.28))
//   (2.19)–(2.24) σ1, σ2, c1, c2, k, W > 0 (Hurwitz surface, reaching law)
//   Ts W < 2 (discrete reaching law s_{k+1} ≈ (1 − Ts W) s_k stays stable)
//
// Signals per joint i: z1_i, z2_i, z3_i, s_i, eta_i (η = dα2/dt, N·m/s),
// alpha2_i (N·m).
#pragma once

#include "robustlab/controllers/controller.hpp"

namespace rl::ctrl {

struct IbsmcParams {
  Vec c1, c2, sigma1, sigma2, k, W;
  double D = 0;
};

// The integrator state: τ_k, the torque commanded for the current period.
struct IbsmcState {
  Vec tau;
};

class Ibsmc final : public ControllerBase<IbsmcParams, IbsmcState> {
 public:
  explicit Ibsmc(const ControllerContext& ctx);
  static const ControllerInfo& describe();
  std::vector<ConditionResult> conditions() const override;
  std::vector<SignalSpec> signals() const override;
  void reset(const ControlInput& in) override;
  ControlStatus compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept override;

 private:
  std::unique_ptr<sim::ModelData> data_;
  Vec z1_, dz1_, ddz1_, z2_, dz2_, z3_, s_, qdd_, v_, dv_, alpha2_, eta_, u_;
};

}  // namespace rl::ctrl
