#include "robustlab/controllers/absmc_impedance.hpp"

#include "robustlab/controllers/discrete.hpp"

#include "robustlab/controllers/conditions.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <cmath>
#include <stdexcept>

namespace rl::ctrl {

namespace {

using P = AbsmcImpedanceParams;

const std::vector<ParamField<P>>& table() {
  static const std::vector<ParamField<P>> t = {
      jointParam(&P::c1, {.name = "c1", .symbol = "c₁", .unit = "1/s", .defaultValue = 30, .min = 0, .max = 1e4,
                          .minExclusive = true, .tunable = true,
                          .description = "backstepping gain of z1 = ∫e_x (per task axis x, y, z)", .equation = "(3.55)"}),
      jointParam(&P::c2, {.name = "c2", .symbol = "c₂", .unit = "1/s", .defaultValue = 20, .min = 0, .max = 1e4,
                          .minExclusive = true, .tunable = true,
                          .description = "backstepping gain of z2 (c2⁰ of the variable c2)", .equation = "(3.61), (3.96)"}),
      jointParam(&P::eta, {.name = "eta", .symbol = "η", .unit = "1/m²", .defaultValue = 1, .min = 0, .max = 1e8,
                           .minExclusive = true, .tunable = true,
                           .description = "shape of the variable c2: c2 (1 − (1 − Σ) exp(−η z2²))", .equation = "(3.77)"}),
      jointParam(&P::Md, {.name = "Md", .symbol = "M_d", .unit = "kg", .defaultValue = 0.2, .min = 0, .max = 1e3,
                          .minExclusive = true, .tunable = true,
                          .description = "desired inertia of (3.48), realised through k_f = 1/M_d; B_d = M_d(c1 + c2), K_d = M_d c1 c2",
                          .equation = "(3.48), (3.65)"}),
      jointParam(&P::Gamma, {.name = "Gamma", .symbol = "Γ", .unit = "", .defaultValue = 100, .min = 0, .max = 1e6,
                             .minExclusive = true, .tunable = true,
                             .description = "adaptation gain of k̂", .equation = "(3.74)"}),
      jointParam(&P::epsilon, {.name = "epsilon", .symbol = "ε", .unit = "", .defaultValue = 0.1, .min = 0, .max = 1e3,
                               .minExclusive = true, .tunable = true,
                               .description = "leakage of the adaptive law", .equation = "(3.74)"}),
      jointParam(&P::W, {.name = "W", .symbol = "W", .unit = "N·s/m", .defaultValue = 10, .min = 0, .max = 1e5,
                         .minExclusive = true, .tunable = true,
                         .description = "proportional reaching gain of W s", .equation = "(3.73), (3.75)"}),
      jointParam(&P::MT, {.name = "MT", .symbol = "M̄_T", .unit = "kg", .defaultValue = 2.5, .min = 0, .max = 1e4,
                          .minExclusive = true, .tunable = true,
                          .description = "constant diagonal estimate of M_T (used when use_model_MT = 0)",
                          .equation = "3.3.3"}),
      jointParam(&P::k0, {.name = "k0", .symbol = "k̂(0)", .unit = "N", .defaultValue = 0, .min = 0, .max = 1e5,
                          .tunable = false, .description = "initial adaptive gain", .equation = "(3.74)"}),
      scalarParam(&P::lambda, {.name = "lambda", .symbol = "λ", .unit = "m²", .defaultValue = 1e-4, .min = 0, .max = 1,
                               .tunable = true,
                               .description = "damping of the pseudo-inverse J⁻¹ = Jᵀ(JJᵀ + λI)⁻¹", .equation = "(3.44)"}),
      scalarParam(&P::contactThreshold, {.name = "contact_threshold", .symbol = "F_th", .unit = "N", .defaultValue = 1e-6,
                                         .min = 0, .max = 1e3, .tunable = true,
                                         .description = "axis i is in contact (Σ_i = 0) when |F_e,i| > F_th",
                                         .equation = "(3.96)"}),
      scalarParam(&P::D, {.name = "D", .symbol = "D", .unit = "m/s", .defaultValue = 0, .min = 0, .max = 10,
                          .tunable = true, .description = "boundary layer: sign(s) → s/(|s| + D); 0 = exact sign",
                          .equation = "SPEC 3"}),
      scalarParam(&P::variableC2, {.name = "variable_c2", .symbol = "var c₂", .unit = "", .defaultValue = 1, .min = 0,
                                   .max = 1, .tunable = true,
                                   .description = "1: variable c2 of (3.96); 0: constant c2", .equation = "(3.96)"}),
      scalarParam(&P::useModelMT, {.name = "use_model_MT", .symbol = "M_T model", .unit = "", .defaultValue = 0,
                                   .min = 0, .max = 1, .tunable = true,
                                   .description = "1: M_T = J⁻ᵀMJ⁻¹ from the model; 0: the constant estimate MT",
                                   .equation = "(3.44)"}),
  };
  return t;
}

const char* const kAxis[3] = {"x", "y", "z"};

std::string axisName(const char* prefix, int i) {
  std::string s(prefix);
  s += kAxis[i];
  return s;
}

}  // namespace

const ControllerInfo& AbsmcImpedance::describe() {
  static const ControllerInfo info = [] {
    ControllerInfo i{"absmc_impedance", "ABSMC-PID hybrid impedance control (task space)", "(3.44)–(3.77), (3.96)",
                     "τ = Jᵀ(M_T ẍ_t + C_T ẋ_t + G_T + F_e − k̂∘sign(s) − W s),  s = ẋ − ẋ_t,  k̂̇ = Γ(|s| − εk̂)",
                     specsOf(table())};
    i.reference = ReferenceSpace::task;
    return i;
  }();
  return info;
}

AbsmcImpedance::AbsmcImpedance(const ControllerContext& ctx)
    : ControllerBase(ctx, table(), describe()),
      task_(dynamic_cast<const sim::TaskSpaceModel*>(ctx.nominal.get())),
      data_(ctx.nominal->makeData()) {
  if (!task_ || task_->taskDim() != 3 || ctx.dof != 3)
    throw std::invalid_argument(
        "absmc_impedance needs a 3-joint nominal model with task-space kinematics (e.g. model \"cool3\"); got '" +
        std::string(ctx.nominal->kind()) + "' with " + std::to_string(ctx.dof) + " joints");
  // The thesis's per-axis defaults of Section 3.3.3.
  params_.c1 << 30, 40, 20;
  params_.c2 << 20, 40, 20;
  params_.eta << 100, 1, 1;
  params_.MT << 2.5, 2.5, 10;
  J_ = Jdot_ = Mat::Zero(3, 3);
}

std::vector<ConditionResult> AbsmcImpedance::conditions() const {
  const auto& p = params_;
  std::vector<ConditionResult> out = {
      greaterThan("c1_pos", "(3.55)", "c1 > 0", p.c1, 0), greaterThan("c2_pos", "(3.61)", "c2⁰ > 0", p.c2, 0),
      greaterThan("Md_pos", "Theorem 6", "M_d constant, symmetric positive definite", p.Md, 0),
      greaterThan("W_pos", "(3.73)", "W > 0", p.W, 0), greaterThan("Gamma_pos", "(3.74)", "Γ > 0", p.Gamma, 0),
      greaterThan("epsilon_pos", "(3.74)", "ε > 0 (leakage bounds k̂)", p.epsilon, 0)};
  // Theorem 6, live on the last step's z2, ż2.
  const auto& st = state_;
  Vec ci(3), cii(3);
  for (int i = 0; i < 3; ++i) {
    const bool varies = p.variableC2 >= 0.5 && st.sigma[i] < 0.5;
    const double e = std::exp(-p.eta[i] * st.z2[i] * st.z2[i]);
    const double c2 = varies ? p.c2[i] * (1 - e) : p.c2[i];
    ci[i] = p.Md[i] * c2;  // B_d − c1 M_d = M_d c2
    cii[i] = varies ? p.Md[i] * p.c1[i] * p.c2[i] * (p.c1[i] * (1 - e) - 2 * p.eta[i] * st.z2[i] * st.z2dot[i] * e)
                    : p.Md[i] * p.c1[i] * p.c1[i] * p.c2[i];
  }
  out.push_back(greaterThan("thm6_i", "Theorem 6 (i), (3.89)",
                            "B_d(t) − c1 M_d > 0, i.e. c2(t) > 0 (live; 0 where z2 = 0 with a variable c2)", ci, 0));
  out.push_back(greaterThan("thm6_ii", "Theorem 6 (ii), (3.90)",
                            "c1 K_d − ½K̇_d − ½c1 Ḃ_d > 0, i.e. c1(1 − e^(−ηz2²)) > 2ηz2ż2 e^(−ηz2²) (live)", cii, 0));
  return out;
}

std::vector<SignalSpec> AbsmcImpedance::signals() const {
  std::vector<SignalSpec> out;
  for (int i = 0; i < 3; ++i) out.push_back({axisName("s_", i), "m/s", axisName("sliding variable s = ẋ − ẋ_t, ", i)});
  for (int i = 0; i < 3; ++i) out.push_back({axisName("khat_", i), "N", axisName("adaptive gain k̂, ", i)});
  for (int i = 0; i < 3; ++i) out.push_back({axisName("c2_", i), "1/s", axisName("current c2 (3.96), ", i)});
  for (int i = 0; i < 3; ++i) out.push_back({axisName("sigma_", i), "", axisName("selection Σ (1 free, 0 contact), ", i)});
  for (int i = 0; i < 3; ++i) out.push_back({axisName("bd_", i), "N·s/m", axisName("desired damping B_d(t), ", i)});
  for (int i = 0; i < 3; ++i) out.push_back({axisName("kd_", i), "N/m", axisName("desired stiffness K_d(t), ", i)});
  out.push_back({"thm6_i", "", "Theorem 6 (i) margin, min over axes of M_d c2(t)"});
  out.push_back({"thm6_ii", "", "Theorem 6 (ii) margin, min over axes"});
  return out;
}

void AbsmcImpedance::reset(const ControlInput&) {
  state_ = {};
  state_.khat = params_.k0;
  state_.c2 = params_.c2;
}

ControlStatus AbsmcImpedance::compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept {
  const auto& p = params_;
  auto& st = state_;
  const double Ts = ctx_.controlPeriod;
  const auto& nominal = *ctx_.nominal;
  if (!in.task || in.task->q.size() != 3) return ControlStatus::fault;  // needs the task-space reference
  const sim::ReferenceSample& ref = *in.task;

  Eigen::Vector3d x;
  task_->toolPosition(in.q, x);
  task_->toolJacobian(in.q, J_);
  task_->toolJacobianDot(in.q, in.qd, Jdot_);
  J3_ = J_;
  Jdot3_ = Jdot_;
  const Eigen::Vector3d xd = J3_ * in.qd.head<3>();
  Eigen::Vector3d Fe = Eigen::Vector3d::Zero();
  if (in.contactForce.size() == 3) Fe = in.contactForce;

  // Backstepping variables.
  const Eigen::Vector3d ex = x - ref.q.head<3>();
  const Eigen::Vector3d exd = xd - ref.qd.head<3>();
  const Eigen::Vector3d z2 = ex + p.c1.cwiseProduct(st.z1);
  const Eigen::Vector3d z2d = exd + p.c1.cwiseProduct(ex);
  Eigen::Vector3d c2, sigma;
  for (int i = 0; i < 3; ++i) {
    sigma[i] = std::abs(Fe[i]) > p.contactThreshold ? 0.0 : 1.0;
    c2[i] = p.variableC2 >= 0.5 ? p.c2[i] * (1 - (1 - sigma[i]) * std::exp(-p.eta[i] * z2[i] * z2[i])) : p.c2[i];
  }
  // k_f = M_d⁻¹: the declared M_d is the realised one (header, deviation 1).
  const Eigen::Vector3d kf = p.Md.head<3>().cwiseInverse();
  xddt_ = ref.qdd.head<3>() - p.c1.cwiseProduct(exd) - c2.cwiseProduct(z2d) - kf.cwiseProduct(Fe);       // (3.68)
  xdt_ = ref.qd.head<3>() - p.c1.cwiseProduct(ex) - c2.cwiseProduct(z2) - kf.cwiseProduct(st.intFe);     // (3.69)
  const Eigen::Vector3d s = xd - xdt_;                                                        // (3.66)

  // Task-space model with the damped pseudo-inverse.
  Eigen::Matrix3d JJt = J3_ * J3_.transpose();
  JJt.diagonal().array() += p.lambda;
  Jinv_ = J3_.transpose() * JJt.inverse();
  nominal.computeCoriolisMatrix(in.q, in.qd, *data_);
  nominal.computeGravity(in.q, *data_);
  if (p.useModelMT >= 0.5) {
    nominal.computeMassMatrix(in.q, *data_);
    C3_ = data_->M;
    MT_ = Jinv_.transpose() * C3_ * Jinv_;
  } else {
    MT_ = p.MT.asDiagonal();
  }
  C3_ = data_->C;
  CT_ = Jinv_.transpose() * C3_ * Jinv_ - MT_ * Jdot3_ * Jinv_;
  GT_ = Jinv_.transpose() * data_->G.head<3>();

  // (3.76)
  Fc_ = MT_ * xddt_ + CT_ * xdt_ + GT_ + Fe;
  for (int i = 0; i < 3; ++i) Fc_[i] -= st.khat[i] * smoothSign(s[i], p.D) + p.W[i] * s[i];
  tau.head<3>() = J3_.transpose() * Fc_;

  // Signals (this step's values).
  std::size_t k = 0;
  const auto put3 = [&](const Eigen::Vector3d& v) {
    for (int i = 0; i < 3; ++i) signals[k++] = v[i];
  };
  put3(s);
  put3(st.khat);
  put3(c2);
  put3(sigma);
  const Eigen::Vector3d bd = p.Md.cwiseProduct(p.c1 + c2), kd = p.Md.cwiseProduct(p.c1).cwiseProduct(c2);
  put3(bd);
  put3(kd);
  double m1 = 1e300, m2 = 1e300;
  for (int i = 0; i < 3; ++i) {
    const double e = std::exp(-p.eta[i] * z2[i] * z2[i]);
    m1 = std::min(m1, p.Md[i] * c2[i]);
    m2 = std::min(m2, p.variableC2 >= 0.5 && sigma[i] < 0.5
                          ? p.Md[i] * p.c1[i] * p.c2[i] * (p.c1[i] * (1 - e) - 2 * p.eta[i] * z2[i] * z2d[i] * e)
                          : p.Md[i] * p.c1[i] * p.c1[i] * p.c2[i]);
  }
  signals[k++] = m1;
  signals[k++] = m2;

  // Integrators over Ts.
  st.z1 += Ts * ex;
  st.intFe += Ts * Fe;
  for (int i = 0; i < 3; ++i)
    st.khat[i] = adaptiveLawStep(kImpedanceKhatStep, st.khat[i], std::abs(s[i]), p.Gamma[i], p.epsilon[i], Ts);
  st.z2 = z2;
  st.z2dot = z2d;
  st.c2 = c2;
  st.sigma = sigma;
  return tau.allFinite() ? ControlStatus::ok : ControlStatus::non_finite;
}

}  // namespace rl::ctrl
