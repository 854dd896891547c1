#include "robustlab/controllers/park_chwa_csmc.hpp"

#include "robustlab/controllers/cartpole_nominal.hpp"
#include "robustlab/controllers/conditions.hpp"

#include <Eigen/Eigenvalues>

#include <stdexcept>

namespace rl::ctrl {

namespace {
using P = ParkChwaCsmcParams;
const std::vector<ParamField<P>>& table() {
  static const std::vector<ParamField<P>> t = {
      scalarParam(&P::cx, {.name = "c_x", .symbol = "c_x", .unit = "1/s", .defaultValue = 0.3, .min = 0, .max = 100,
                           .minExclusive = true, .description = "cart surface slope, s_a = ẏ + c_x y",
                           .equation = "(A.54)"}),
      scalarParam(&P::ctheta, {.name = "c_theta", .symbol = "c_θ", .unit = "1/s", .defaultValue = 3.1077, .min = 0,
                               .max = 100, .minExclusive = true,
                               .description = "pendulum surface slope, s_u = θ̇ + c_θ θ", .equation = "(A.54)"}),
      scalarParam(&P::lambda, {.name = "lambda", .symbol = "λ", .unit = "rad/m", .defaultValue = 0.1, .min = 0,
                               .max = 100, .description = "coupling of the surfaces, s = λ s_a + s_u",
                               .equation = "(A.54)"}),
      scalarParam(&P::k, {.name = "k", .symbol = "k", .unit = "rad/s²", .defaultValue = 20, .min = 0, .max = 1e4,
                          .description = "switching gain, u_sw = −k sign(s)/(λ_u g_x + g_θ)", .equation = "(A.54)"}),
      scalarParam(&P::lambdaU, {.name = "lambda_u", .symbol = "λ_u", .unit = "rad/m", .defaultValue = -1, .min = -1,
                                .max = 100,
                                .description = "weight of u_x^eq in u_eq; negative = use λ (not given in the thesis; "
                                               "λ_u = λ gives ṡ = −k sign(s))",
                                .equation = "(A.54)"}),
      scalarParam(&P::epsDen, {.name = "eps_den", .symbol = "ε_D", .unit = "1/kg", .defaultValue = 1e-3, .min = 0,
                               .max = 10, .minExclusive = true,
                               .description = "regularisation: |λ_u g_x + g_θ| is held ≥ ε_D near θ ≈ ±88°",
                               .equation = "(A.54)"}),
      scalarParam(&P::Db, {.name = "D", .symbol = "D", .unit = "rad/s", .defaultValue = 0, .min = 0, .max = 10,
                           .description = "boundary layer: sign(s) → s/(|s| + D); 0 = the exact sign", .equation = "not in the thesis"}),
  };
  return t;
}

// Nominal cart-pendulum terms at (θ, θ̇).
struct Terms {
  double m11, m12, m22, d, C12, g21;
};
Terms terms(double mc, double mp, double l, double J, double g, double th, double thd) {
  Terms r{};
  r.m11 = mc + mp;
  r.m12 = mp * l * std::cos(th);
  r.m22 = J + mp * l * l;
  r.d = r.m11 * r.m22 - r.m12 * r.m12;
  r.C12 = -mp * l * thd * std::sin(th);
  r.g21 = -mp * g * l * std::sin(th);
  return r;
}
}  // namespace

const ControllerInfo& ParkChwaCsmc::describe() {
  static const ControllerInfo info{
      "park_chwa_csmc", "Coupled sliding mode control of the cart-pendulum (Park & Chwa)", "(A.53), (A.54)",
      "f1 = (λ_u(−f_x − c_x ẏ) − f_θ − c_θ θ̇ − k sign(s))/(λ_u g_x + g_θ),  s = λ(ẏ + c_x y) + θ̇ + c_θ θ;  τ = [f1, 0]",
      specsOf(table())};
  return info;
}

ParkChwaCsmc::ParkChwaCsmc(const ControllerContext& ctx) : ControllerBase(ctx, table(), describe()) {
  std::tie(mc_, mp_, l_, J_, g_) = cartPendulumNominal(ctx, "park_chwa_csmc");
}

double ParkChwaCsmc::slidingMotionMaxRealPart() const {
  const auto& p = params_;
  const double lu = effectiveLambdaU();
  const Terms t0 = terms(mc_, mp_, l_, J_, g_, 0.0, 0.0);
  // Linearisation about the upright: ÿ = Fx θ + gx u, θ̈ = Ft θ + gt u.
  const double Fx = (mp_ * l_) * (-mp_ * g_ * l_) / t0.d;
  const double Ft = -t0.m11 * (-mp_ * g_ * l_) / t0.d;
  const double gx = t0.m22 / t0.d, gt = -t0.m12 / t0.d;
  const double den = lu * gx + gt;
  // u_eq = Ku · [y, θ, ẏ, θ̇]
  Eigen::RowVector4d Ku(0.0, (-lu * Fx - Ft) / den, -lu * p.cx / den, -p.ctheta / den);
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  A(0, 2) = 1;
  A(1, 3) = 1;
  A.row(2) = gx * Ku;
  A(2, 1) += Fx;
  A.row(3) = gt * Ku;
  A(3, 1) += Ft;
  // On s = 0: θ̇ = −λ c_x y − c_θ θ − λ ẏ; reduced state [y, θ, ẏ].
  Eigen::Matrix<double, 4, 3> T = Eigen::Matrix<double, 4, 3>::Zero();
  T(0, 0) = 1;
  T(1, 1) = 1;
  T(2, 2) = 1;
  T.row(3) << -p.lambda * p.cx, -p.ctheta, -p.lambda;
  const Eigen::Matrix3d R = (A * T).topRows<3>();
  Eigen::EigenSolver<Eigen::Matrix3d> es(R, false);
  return es.eigenvalues().real().maxCoeff();
}

std::vector<ConditionResult> ParkChwaCsmc::conditions() const {
  const auto& p = params_;
  std::vector<ConditionResult> out;
  out.push_back(greaterThan("k_pos", "(A.54)", "k > 0 (reaching law ṡ = −k sign(s))", p.k, 0));
  const double lu = effectiveLambdaU();
  constexpr double tolerance = 1e-9;
  const double eqMargin = tolerance - std::abs(lu - p.lambda);
  ConditionResult eq{"lambda_u_eq_lambda", "(A.54)",
                     "λ_u = λ within 1e−9 (then ṡ = −k sign(s) exactly on the nominal model)", eqMargin > 0, eqMargin,
                     "λ_u = " + std::to_string(lu) + ", λ = " + std::to_string(p.lambda)};
  out.push_back(eq);
  const double re = slidingMotionMaxRealPart();
  out.push_back({"sliding_motion_hurwitz", "(A.54), linearised",
                 "the sliding motion on s = 0, linearised about the upright, is Hurwitz (max Re λ < 0)", re < 0, -re,
                 "max Re λ = " + std::to_string(re) + " 1/s"});
  return out;
}

std::vector<SignalSpec> ParkChwaCsmc::signals() const {
  return {{"s", "rad/s", "coupled sliding variable s = λ s_a + s_u (A.54)"},
          {"s_a", "m/s", "cart surface s_a = ẏ + c_x y"},
          {"s_u", "rad/s", "pendulum surface s_u = θ̇ + c_θ θ"},
          {"u_eq", "N", "equivalent control u_eq (A.54)"},
          {"u_sw", "N", "switching control u_sw (A.54)"},
          {"den", "1/kg", "λ_u g_x + g_θ after regularisation"}};
}

ControlStatus ParkChwaCsmc::compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept {
  const auto& p = params_;
  const double y = in.q[0] - in.q_d[0], th = in.q[1] - in.q_d[1];
  const double yd = in.qd[0] - in.qd_d[0], thd = in.qd[1] - in.qd_d[1];
  const Terms t = terms(mc_, mp_, l_, J_, g_, in.q[1], in.qd[1]);
  const double gx = t.m22 / t.d, gt = -t.m12 / t.d;
  const double fx = -(t.C12 * t.m22 * in.qd[1] - t.m12 * t.g21) / t.d;
  const double ft = -(-t.C12 * t.m12 * in.qd[1] + t.m11 * t.g21) / t.d;
  const double lu = effectiveLambdaU();
  const double sa = yd + p.cx * y, su = thd + p.ctheta * th;
  const double s = p.lambda * sa + su;
  double den = lu * gx + gt;
  if (std::abs(den) < p.epsDen) den = den < 0 ? -p.epsDen : p.epsDen;
  // g_x u_x^eq = −f_x − c_x ẏ and g_θ u_θ^eq = −f_θ − c_θ θ̇.
  const double ueq = (lu * (-fx - p.cx * yd) + (-ft - p.ctheta * thd)) / den;
  const double usw = -p.k * smoothSign(s, p.Db) / den;
  tau[0] = ueq + usw;
  tau[1] = 0.0;
  signals[0] = s;
  signals[1] = sa;
  signals[2] = su;
  signals[3] = ueq;
  signals[4] = usw;
  signals[5] = den;
  return tau.allFinite() ? ControlStatus::ok : ControlStatus::non_finite;
}

}  // namespace rl::ctrl
