// ABSMC-PID hybrid impedance control in task space, thesis Section 3.3,
// (3.44)–(3.77) with the variable c2 of (3.96); SPEC 3 row `absmc_impedance`.
//
// Task space: x = tool position (3 axes, world frame) from the nominal model's
// TaskSpaceModel (UrdfModel); J = ∂x/∂q, ẋ = J q̇. The reference is the
// task-space reference of the preset ("reference": {"space": "task", "axes":
// [...]}), read from ControlInput::task (x_d, ẋ_d, ẍ_d); the controller
// declares ReferenceSpace::task, so the run loop refuses joint-space presets
// for it and it returns ControlStatus::fault when no task reference is given.
// The arm's number of joints must equal the task dimension (3). Per-joint
// parameters are per task axis (x, y, z). F_e = in.contactForce (the force
// the tool exerts on the environment, zero when the plant reports none).
//
// Desired impedance (3.48): M_d (ẍ − ẍ_d) + B_d (ẋ − ẋ_d) + K_d (x − x_d) = −F_e
// with B_d = M_d (c1 + c2), K_d = M_d c1 c2 (3.65).
//
// Control law:
//   e_x = x − x_d,  z1 = ∫ e_x dt,  z2 = e_x + c1 z1                    (3.52)–(3.56)
//   ż1 = e_x,  z̈1 = ė_x,  ż2 = ė_x + c1 e_x                              (3.53), (3.57)
//   c2,i = c2,i⁰ [1 − (1 − Σ_i) exp(−η_i z2,i²)]   (variable_c2 = 1)     (3.77), (3.96)
//          c2,i⁰                                    (variable_c2 = 0)
//   Σ_i = 1 in free motion, 0 in contact along axis i (|F_e,i| > contact_threshold)
//   k_f = M_d⁻¹                                                           (see deviation 1)
//   ẍ_t = ẍ_d − c1 z̈1 − c2 ż2 − k_f F_e                                  (3.68)
//   ẋ_t = ẋ_d − c1 ż1 − c2 z2 − k_f ∫ F_e dt                             (3.69)
//   s = ẋ − ẋ_t                                                           (3.66)
//   F_c = M_T ẍ_t + C_T ẋ_t + G_T + F_e − k̂∘sign(s) − W s                (3.72), (3.75)
//   k̂̇ = Γ (|s| − ε k̂)                                                    (3.74)
//   τ = Jᵀ F_c                                                            (3.44)
// so that on s = ṡ = 0 the motion obeys (3.48) with the parameter Md:
//   ë_x + (c1 + c2) ė_x + c1 c2 e_x = −M_d⁻¹ F_e.
// M_T = J⁻ᵀ M J⁻¹ (use_model_MT = 1) or the constant diagonal estimate
// diag(MT) (use_model_MT = 0, the thesis's diag{2.5, 2.5, 10}), C_T = J⁻ᵀ C J⁻¹ −
// M_T J̇ J⁻¹ (the second term uses the same M_T), G_T = J⁻ᵀ G, and the damped
// pseudo-inverse J⁻¹ = Jᵀ (J Jᵀ + λ I)⁻¹ (regularisation λ, SPEC 3).
//
// Deviations from the printed equations, each on purpose:
//  1. k_f = M_d⁻¹, not the printed k_f = 1 (3.64). Comparing ṡ = 0 of (3.64)
//     with (3.48) multiplied by M_d⁻¹ gives k_f = M_d⁻¹; with k_f = 1 the loop
//     realises M_d = 1 kg whatever M_d is declared, and the thesis's printed
//     B_d = diag{10, 16, 8}, K_d = diag{120, 320, 80} (from M_d = 0.2) would be
//     5× off (50, 80, 40 and 600, 1600, 400). With k_f = M_d⁻¹ the declared
//     M_d is the one realised and the reported B_d, K_d and Theorem 6 margins
//     are those of the closed loop. (k_f is therefore not a parameter.) The
//     ch3-impedance preset sets M_d = 1 kg, the inertia the thesis's own law
//     (k_f = 1) realises, and so reports B_d = M_d(c1 + c2) = diag{50, 80, 40}
//     N·s/m and K_d = diag{600, 1600, 400} N/m; with M_d = 0.2 made real
//     (--set Md=0.2, k_f = 5) the impact peaks drop to 12.2 / 13.0 N and the
//     variable-c2 advantage almost vanishes (docs/reproduction/ch3-impedance.md).
//  2. F_c uses c1 z̈1 = c1 ė_x as in ẍ_t of (3.68); (3.76) prints c1 ż1 = c1 e_x
//     inside M_T(…), a typo: it adds a position error (m) to accelerations
//     (m/s²), while (3.68) is the time derivative of (3.69) and what (3.71)
//     needs.
//  3. The ċ2 z2 term is dropped, as the thesis does: d/dt of (3.69) is
//     ẍ_d − c1 z̈1 − c2 ż2 − ċ2 z2 − k_f F_e, but (3.68) omits ċ2 z2. Hence
//     ṡ = ẍ − ẍ_t + ċ2 z2: the reaching law (3.73) holds exactly where c2 is
//     constant (variable_c2 = 0, or free motion Σ_i = 1), and in contact with a
//     variable c2 the term ċ2,i z2,i = 2 c2,i⁰ η_i z2,i² ż2,i e^(−η_i z2,i²)
//     acts as a bounded matched disturbance (η z2² e^(−η z2²) ≤ 1/e, so
//     |ċ2 z2| ≤ 2 c2⁰ |ż2| / e = 0.74 c2⁰ |ż2|) that k̂ sign(s) must absorb.
//     Jumps of Σ (contact made or lost) are not differentiable at all.
//
// Discretisation: z1 and ∫F_e advance with forward Euler at Ts; k̂ by the
// exact solution of the leaky law (3.74) over Ts (adaptiveLawStep,
// AdaptiveStep::exact, discrete.hpp). Why exact for (3.74): the thesis's
// Γ = 100, ε = 0.1 give ΓεTs = 1e−3 at the preset's Ts = 0.1 ms, where both
// methods agree to 1e−6, but Euler would turn k̂ negative (a switching gain
// of the wrong sign) for ΓεTs > 1, e.g. Γ = 1e4 at 1 ms. sign() is exact for
// D = 0, s/(|s| + D) otherwise.
//
// Parameters: c1, c2 (c2⁰ of (3.96)), eta (η), Md, Gamma (Γ), epsilon (ε), W,
// MT, k0 (k̂(0)) per axis; lambda, contact_threshold, D, variable_c2,
// use_model_MT scalars. Defaults: Section 3.3.3 where it is one number per
// axis; the preset sets the per-axis values (c1 = diag{30, 40, 20}, c2 =
// diag{20, 40, 20}, η = diag{100, 1, 1}, M_d = 0.2 I, Γ = 100 I, ε = 0.1 I,
// W = 10 I, M_T = diag{2.5, 2.5, 10}).
//
// Stability conditions: c1, c2⁰, M_d, W, Γ, ε > 0; Theorem 6 evaluated live on
// the last step's z2, ż2: (i) B_d − c1 M_d > 0 ⟺ c2,i(t) > 0 (3.89) and
// (ii) c1 K_d − ½ K̇_d − ½ c1 Ḃ_d > 0 ⟺ c1 (1 − e_i) > 2 η z2 ż2 e_i with
// e_i = exp(−η z2,i²) on the axes where c2 varies (variable c2 and Σ_i = 0)
// (3.90); elsewhere c2 is constant and (ii) is c1² c2 M_d > 0. Before the first step the live conditions use z2 = ż2 = 0.
// Signals: s_x.. (sliding variable), khat_x.., c2_x.., sigma_x.., bd_x..,
// kd_x.. (the live B_d, K_d of the realised impedance), thm6_i and thm6_ii
// (live margins). x, x_d, e_x and F_e are the run's task-space channels
// (groups x, x_d, e_x, force), not controller signals.
#pragma once

#include "robustlab/controllers/controller.hpp"
#include "robustlab/controllers/discrete.hpp"
#include "robustlab/sim/task_space.hpp"

namespace rl::ctrl {

struct AbsmcImpedanceParams {
  Vec c1, c2, eta, Md, Gamma, epsilon, W, MT, k0;
  double lambda = 1e-4, contactThreshold = 1e-6, D = 0, variableC2 = 1, useModelMT = 0;
};

struct AbsmcImpedanceState {
  Eigen::Vector3d z1 = Eigen::Vector3d::Zero();
  Eigen::Vector3d intFe = Eigen::Vector3d::Zero();
  Eigen::Vector3d khat = Eigen::Vector3d::Zero();
  Eigen::Vector3d z2 = Eigen::Vector3d::Zero();    // last step's, for the live conditions
  Eigen::Vector3d z2dot = Eigen::Vector3d::Zero();
  Eigen::Vector3d c2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma = Eigen::Vector3d::Ones();
};

// How (3.74) is discretised (see the header comment).
inline constexpr AdaptiveStep kImpedanceKhatStep = AdaptiveStep::exact;

class AbsmcImpedance final : public ControllerBase<AbsmcImpedanceParams, AbsmcImpedanceState> {
 public:
  // Throws std::invalid_argument unless the nominal model is a 3-joint
  // TaskSpaceModel (e.g. "cool3").
  explicit AbsmcImpedance(const ControllerContext& ctx);
  static const ControllerInfo& describe();
  std::vector<ConditionResult> conditions() const override;
  std::vector<SignalSpec> signals() const override;
  void reset(const ControlInput& in) override;
  ControlStatus compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept override;

 private:
  const sim::TaskSpaceModel* task_;
  std::unique_ptr<sim::ModelData> data_;
  Mat J_, Jdot_;  // 3 × 3, filled by the TaskSpaceModel
  Eigen::Matrix3d J3_, Jdot3_, Jinv_, MT_, CT_, C3_;
  Eigen::Vector3d GT_, Fc_, xdt_, xddt_;
};

}  // namespace rl::ctrl
