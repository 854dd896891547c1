#include "robustlab/controllers/ibsmc_cartpole.hpp"

#include "robustlab/controllers/cartpole_nominal.hpp"
#include "robustlab/controllers/conditions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace rl::ctrl {

namespace {
using P = IbsmcCartpoleParams;

ParamSpec spec(const char* name, const char* symbol, const char* unit, double def, double lo, double hi, bool loExcl,
               const char* description, const char* equation) {
  return {.name = name, .symbol = symbol, .unit = unit, .defaultValue = def, .min = lo, .max = hi,
          .minExclusive = loExcl, .tunable = true, .description = description, .equation = equation};
}

const std::vector<ParamField<P>>& table() {
  static const std::vector<ParamField<P>> t = {
      scalarParam(&P::k1, spec("k1", "k1", "rad/m", 0.5, -100, 100, false,
                               "weight of the cart position in z1 = θ + k1 y + k2(m12 ẏ + m22 θ̇)", "(A.21)")),
      scalarParam(&P::k2, spec("k2", "k2", "rad·s/(kg·m²)", 22, -1e4, 1e4, false, "weight of the momentum in z1",
                               "(A.21)")),
      scalarParam(&P::c1, spec("c1", "c1", "1/s", 20, 0, 1e3, true, "first backstepping gain, α1", "(A.25)")),
      scalarParam(&P::c2, spec("c2", "c2", "1/s", 0.1, 0, 1e3, true, "second backstepping gain, α_v", "(A.33)")),
      scalarParam(&P::sigma1, spec("sigma1", "σ1", "1/s²", 0.2, 0, 1e4, false, "surface weight of z1 in s", "(A.41)")),
      scalarParam(&P::sigma2, spec("sigma2", "σ2", "1/s", 40, 0, 1e4, false, "surface weight of z2 in s", "(A.41)")),
      scalarParam(&P::W, spec("W", "W", "rad/s³", 2, 0, 1e5, false, "switching gain W sign(s)", "(A.47)")),
      scalarParam(&P::kappa, spec("kappa", "κ", "1/s", 33, 0, 1e5, false, "proportional reaching gain κ s", "(A.47)")),
      scalarParam(&P::h3, spec("h3bar", "h̄3", "1/s", 0.5, 0, 1e3, false,
                               "bound term of α1 (z1 h̄3), h̄3 > |h3m|", "(A.25)")),
      scalarParam(&P::h4, spec("h4bar", "h̄4", "1/s", 0.5, 0, 1e3, false,
                               "bound term of α_v (z2 h̄4), h̄4 > |h4m|", "(A.33)")),
      scalarParam(&P::eps, spec("eps", "ε", "rad/m", 0.05, 0, 100, true, "singularity guard: |η̄2| ≥ ε", "(A.48)")),
      scalarParam(&P::f1bar, spec("f1bar", "f̄1", "N", 50, 0, 1e4, true, "force saturation f1 = f̄1 sat(f1/f̄1)",
                                  "(A.52)")),
      scalarParam(&P::antiWindup, spec("anti_windup", "AW", "", 1, 0, 1, false,
                                       "1 = hold v = ∫ξ at the value the saturated force realises; 0 = plain (A.49)",
                                       "(A.49), (A.52)")),
      scalarParam(&P::D, spec("D", "D", "rad/s²", 0, 0, 100, false,
                              "boundary layer: sign(s) → s/(|s| + D); 0 = the exact sign", "not in the thesis")),
      scalarParam(&P::kRho, spec("k_rho", "k_ρ", "", 5, 0, 1e3, false,
                                 "swing-up gain on the energy deficit ρ − ρ_t", "swing-up (deviation)")),
      scalarParam(&P::aMax, spec("a_max", "a_max", "m/s²", 10, 0, 1e3, true, "swing-up cart acceleration limit",
                                 "swing-up (deviation)")),
      scalarParam(&P::omega0, spec("omega0", "ω0", "rad/s", 0.5, 0, 100, true,
                                   "swing-up: v ∝ sat(θ̇ cos θ/ω0), the smoothing of sign(θ̇ cos θ)",
                                   "swing-up (deviation)")),
      scalarParam(&P::rhoAway, spec("rho_away", "ρ_away", "", 0.05, 0, 1, false,
                                    "deficit kept while the pendulum moves away from θ = 0 (it must not reach ±2π)",
                                    "swing-up (deviation)")),
      scalarParam(&P::kcy, spec("k_cy", "k_cy", "1/s²", 2, 0, 1e3, false, "swing-up cart centring, position",
                                "swing-up (deviation)")),
      scalarParam(&P::kcv, spec("k_cv", "k_cv", "1/s", 3, 0, 1e3, false, "swing-up cart centring, velocity",
                                "swing-up (deviation)")),
      scalarParam(&P::thetaCatch, spec("theta_catch", "θ_catch", "rad", 0.5, 0, 10, true,
                                       "IBSMC takes over when |θ| < θ_catch (≥ π: IBSMC only, no swing-up)",
                                       "swing-up (deviation)")),
      scalarParam(&P::thetaDrop, spec("theta_drop", "θ_drop", "rad", 1.2, 0, 10, true,
                                      "back to swing-up when |θ| > θ_drop", "swing-up (deviation)")),
  };
  return t;
}

// Forward-mode dual number: value and time derivative.
struct Dual {
  double v, d;
};
inline Dual operator+(Dual a, Dual b) { return {a.v + b.v, a.d + b.d}; }
inline Dual operator-(Dual a, Dual b) { return {a.v - b.v, a.d - b.d}; }
inline Dual operator-(Dual a) { return {-a.v, -a.d}; }
inline Dual operator*(Dual a, Dual b) { return {a.v * b.v, a.d * b.v + a.v * b.d}; }
inline Dual operator*(double a, Dual b) { return {a * b.v, a * b.d}; }
inline Dual operator/(Dual a, double b) { return {a.v / b, a.d / b}; }
inline Dual sin(Dual a) { return {std::sin(a.v), std::cos(a.v) * a.d}; }
inline Dual cos(Dual a) { return {std::cos(a.v), -std::sin(a.v) * a.d}; }

template <class T>
T constant(double x) {
  if constexpr (std::is_same_v<T, double>) return x;
  else return T{x, 0.0};
}

struct Model {
  double mp, l, J, g;
};

// η1, η2 of (A.30) and ζ of (A.23) at (θ, ẏ, θ̇); T is double or Dual.
template <class T>
void etas(const Model& m, double k1, double k2, T th, T yd, T thd, T& eta1, T& eta2, T& zeta) {
  using std::cos;
  using std::sin;
  const double ml = m.mp * m.l, m22 = m.J + m.mp * m.l * m.l, mgl = m.mp * m.g * m.l;
  const T s = sin(th), c = cos(th);
  zeta = constant<T>(1.0) - (k2 * ml) * (yd * s);
  eta1 = -(k2 * ml) * (yd * thd * thd * c) + (k2 * mgl) * (thd * c) + (mgl / m22) * (zeta * s);
  eta2 = -(ml / m22) * (zeta * c) - (k2 * ml) * (thd * s) + constant<T>(k1);
}

}  // namespace

const ControllerInfo& IbsmcCartpole::describe() {
  static const ControllerInfo info{
      "ibsmc_cartpole", "Integral backstepping SMC of the cart-pendulum (swing-up and stabilisation)",
      "(A.16)-(A.52)",
      "f1 = f̄1 sat(((d/m22) v + θ̇ C12 − m12 g21/m22)/f̄1), v = ∫ξ, ξ = −(1/η̄2)[σ1ż1 + σ2ż2 + η̇2 v + η̇1 + a1 z̈1 + "
      "a2 ż2 + W sign(s) + κ s]; energy swing-up while |θ| ≥ θ_catch; τ = [f1, 0]",
      specsOf(table())};
  return info;
}

IbsmcCartpole::IbsmcCartpole(const ControllerContext& ctx) : ControllerBase(ctx, table(), describe()) {
  std::tie(mc_, mp_, l_, J_, g_) = cartPendulumNominal(ctx, "ibsmc_cartpole");
}

std::vector<ConditionResult> IbsmcCartpole::conditions() const {
  const auto& p = params_;
  const double a1 = p.c1 + p.h3, a2 = p.c2 + p.h4, b = k1Bound();
  std::vector<ConditionResult> out;
  {
    const double margin = std::min({p.k1, b - p.k1, p.k2});
    out.push_back({"min_phase", "(A.21), (A.51)",
                   "0 < k1 < m_p l/(J + m_p l²) and k2 > 0 (linearised zero dynamics of z1 Hurwitz)", margin > 0,
                   margin,
                   "k1 = " + std::to_string(p.k1) + ", bound " + std::to_string(b) + ", k2 = " + std::to_string(p.k2)});
  }
  out.push_back(greaterThan("c_pos", "(A.25), (A.33)", "c1 > 0 and c2 > 0", std::min(p.c1, p.c2), 0));
  out.push_back(greaterThan("hbar_pos", "(A.25), (A.33)",
                            "h̄3 > 0 and h̄4 > 0 (must exceed the uncertainty bounds |h3m|, |h4m|)",
                            std::min(p.h3, p.h4), 0));
  {
    const double m = std::min(a1 + a2 + p.sigma2, a1 * a2 + p.sigma2 * a1 + p.sigma1);
    out.push_back({"surface_hurwitz", "(A.40)",
                   "s = 0 is Hurwitz: c1+h̄3 + c2+h̄4 + σ2 > 0 and (c1+h̄3)(c2+h̄4) + σ2(c1+h̄3) + σ1 > 0", m > 0, m,
                   "a1 = " + std::to_string(a1) + ", a2 = " + std::to_string(a2)});
  }
  {
    Mat Q(3, 3);
    Q << a1, (p.sigma1 - 1) / 2, 0, (p.sigma1 - 1) / 2, a2 + p.sigma2, -0.5, 0, -0.5, p.kappa;
    out.push_back(positiveDefinite("V3_negative", "(A.44)",
                                   "Q = [[c1+h̄3, (σ1−1)/2, 0], [(σ1−1)/2, c2+h̄4+σ2, −½], [0, −½, κ]] > 0 (V̇3 < 0)", Q));
  }
  out.push_back(greaterThan("W_kappa_pos", "(A.47)", "W > 0 (must exceed the bound |h5m|) and κ > 0",
                            std::min(p.W, p.kappa), 0));
  {
    // (A.52) assumes f1 = f̄1 sat(f1/f̄1) is what the cart receives; a tighter
    // actuator limit makes the anti-windup back-calculation wrong.
    const double limit = ctx_.torqueLimit.size() > 0 ? ctx_.torqueLimit[0] : std::numeric_limits<double>::infinity();
    const bool finite = std::isfinite(limit);
    const double margin = finite ? limit - p.f1bar : p.f1bar;
    out.push_back({"f1bar_within_actuator", "(A.52)", "f̄1 ≤ the actuator's force limit", margin >= 0, margin,
                   finite ? "f̄1 = " + std::to_string(p.f1bar) + " N, limit " + std::to_string(limit) + " N"
                          : std::string("no actuator limit")});
  }
  out.push_back(greaterThan("eps_below_eta2", "(A.48)", "ε < |η2| at the upright = m_p l/(J + m_p l²) − k1",
                            std::abs(b - p.k1) - p.eps, 0));
  return out;
}

std::vector<SignalSpec> IbsmcCartpole::signals() const {
  return {{"z1", "rad", "regulatory variable z1 = θ + k1 y + k2(m12 ẏ + m22 θ̇) (A.21)"},
          {"z2", "rad/s", "z2 = ż1 + (c1 + h̄3) z1 (A.26)"},
          {"z3", "rad/s²", "z3 = η2 v − α_v (A.34)"},
          {"s", "rad/s²", "sliding variable s = σ1 z1 + σ2 z2 + z3 (A.41)"},
          {"v", "m/s²", "cart acceleration command v = ∫ξ (A.49)"},
          {"xi", "m/s³", "ξ = v̇ (A.48); 0 during swing-up"},
          {"eta2", "", "η2 (A.30), before regularisation"},
          {"E", "J", "nominal pendulum energy ½ m22 θ̇² + m_p g l (cos θ − 1)"},
          {"rho", "", "swing-up energy deficit (1 − cos θ_apex)/2 at the last apex"},
          {"mode", "", "0 = energy swing-up, 1 = IBSMC"}};
}

void IbsmcCartpole::reset(const ControlInput& in) {
  state_ = {};
  state_.stabilising = std::abs(in.q[1] - in.q_d[1]) < params_.thetaCatch;
  state_.rho = 0.5 * (1.0 - std::cos(in.q[1]));
}

ControlStatus IbsmcCartpole::compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept {
  const auto& p = params_;
  const Model m{mp_, l_, J_, g_};
  const double y = in.q[0] - in.q_d[0], yd = in.qd[0] - in.qd_d[0];
  const double th = in.q[1], thd = in.qd[1];
  const double e2 = in.q[1] - in.q_d[1];
  const double ml = mp_ * l_, mgl = mp_ * g_ * l_;
  const double m11 = mc_ + mp_, m12 = ml * std::cos(th), m22 = J_ + mp_ * l_ * l_;
  const double d = m11 * m22 - m12 * m12;
  const double C12 = -ml * thd * std::sin(th), g21 = -mgl * std::sin(th);
  const double a1 = p.c1 + p.h3, a2 = p.c2 + p.h4;

  // Mode switching with hysteresis (swing-up ↔ IBSMC).
  if (!state_.stabilising && std::abs(e2) < p.thetaCatch) state_.stabilising = true;
  else if (state_.stabilising && std::abs(e2) > p.thetaDrop) {
    // A failed catch: the pendulum has (at least) enough energy; brake first.
    state_.stabilising = false;
    state_.rho = 0;
  }

  const double E = 0.5 * m22 * thd * thd + mgl * (std::cos(th) - 1.0);
  double z1 = 0, z2 = 0, z3 = 0, s = 0, xi = 0, eta2v = 0;
  double v = state_.v;

  // Backstepping variables (A.21)–(A.34) at the current state and v.
  double eta1 = 0, eta2 = 0, zeta = 0;
  etas<double>(m, p.k1, p.k2, th, yd, thd, eta1, eta2, zeta);
  eta2v = eta2;
  z1 = e2 + p.k1 * y + p.k2 * (m12 * yd + m22 * thd);
  const double z1dot = zeta * thd + p.k1 * yd + p.k2 * mgl * std::sin(th);
  z2 = z1dot + a1 * z1;
  const double z1ddot = eta1 + eta2 * v;
  const double z2dot = z1ddot + a1 * z1dot;
  z3 = z1ddot + a1 * z1dot + a2 * z2;
  s = p.sigma1 * z1 + p.sigma2 * z2 + z3;

  if (state_.stabilising) {
    // η̇1, η̇2 along ÿ = v, θ̈ = m_p g l sin θ/m22 − (m12/m22) v (A.17).
    const double thdd = mgl * std::sin(th) / m22 - (m12 / m22) * v;
    Dual e1d{}, e2d{}, zd{};
    etas<Dual>(m, p.k1, p.k2, Dual{th, thd}, Dual{yd, v}, Dual{thd, thdd}, e1d, e2d, zd);
    double eta2bar = eta2;
    if (std::abs(eta2bar) < p.eps) eta2bar = eta2bar < 0 ? -p.eps : p.eps;
    xi = -(p.sigma1 * z1dot + p.sigma2 * z2dot + e2d.d * v + e1d.d + a1 * z1ddot + a2 * z2dot +
           p.W * smoothSign(s, p.D) + p.kappa * s) /
         eta2bar;
    state_.v = v + ctx_.controlPeriod * xi;
  } else {
    // Swing-up through the same linearisation (A.16). The energy deficit
    // ρ = (1 − cos θ_apex)/2 is read from the last apex (θ̇ = 0), so it needs no
    // model: it is right for any pendulum mass. ρ_t = 0 while approaching θ = 0,
    // ρ_away while moving away.
    if (thd * state_.prevThd < 0 || (thd == 0 && state_.prevThd != 0)) state_.rho = 0.5 * (1.0 - std::cos(th));
    state_.prevThd = thd;
    const double rhoT = e2 * thd < 0 ? 0.0 : p.rhoAway;
    const double pump = std::clamp(p.kRho * (state_.rho - rhoT), -1.0, 1.0);
    double vs = -p.aMax * pump * std::clamp(thd * std::cos(th) / p.omega0, -1.0, 1.0) - p.kcy * y - p.kcv * yd;
    if (state_.rho > 0.95 && std::abs(thd) < 1e-3) vs = 0.5 * p.aMax;
    v = state_.v = std::clamp(vs, -p.aMax, p.aMax);
  }

  // Force (A.50) from the v applied this period, saturated (A.52).
  const double f1 = (d / m22) * v + thd * C12 - m12 * g21 / m22;
  tau[0] = p.f1bar * std::clamp(f1 / p.f1bar, -1.0, 1.0);
  // Anti-windup: while f1 is saturated the integrator holds the v that the
  // saturated force realises on the nominal model (back-calculation of (A.50)).
  if (p.antiWindup > 0 && tau[0] != f1 && state_.stabilising)
    state_.v = (tau[0] - thd * C12 + m12 * g21 / m22) * (m22 / d);
  tau[1] = 0.0;

  signals[0] = z1;
  signals[1] = z2;
  signals[2] = z3;
  signals[3] = s;
  signals[4] = v;
  signals[5] = xi;
  signals[6] = eta2v;
  signals[7] = E;
  signals[8] = state_.rho;
  signals[9] = state_.stabilising ? 1.0 : 0.0;
  return tau.allFinite() && std::isfinite(state_.v) ? ControlStatus::ok : ControlStatus::non_finite;
}

}  // namespace rl::ctrl
