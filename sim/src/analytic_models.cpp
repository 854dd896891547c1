#include "robustlab/sim/analytic_models.hpp"

#include <cmath>

namespace rl::sim {

// ---------------------------------------------------------------- SPEC 2.1
namespace {
// Two-link arms of SPEC 2.1 and 2.2 share one structure:
//   M = [[a + 2 c cos q2, d + c cos q2], [d + c cos q2, d]] + diag(e1, e2)
//   C = b [[−q̇2, −(q̇1+q̇2)], [q̇1, 0]],  b = c sin q2
//   G = [g1 cos q1 + g2 cos(q1+q2), g2 cos(q1+q2)]
struct TwoLinkCoefficients {
  double a, c, d, e1, e2, g1, g2;
};

void twoLinkMass(const TwoLinkCoefficients& k, CVecRef q, ModelData& d) {
  const double cq2 = std::cos(q[1]);
  d.M(0, 0) = k.a + 2 * k.c * cq2 + k.e1;
  d.M(0, 1) = d.M(1, 0) = k.d + k.c * cq2;
  d.M(1, 1) = k.d + k.e2;
}
void twoLinkCoriolis(const TwoLinkCoefficients& k, CVecRef q, CVecRef qd, ModelData& d) {
  const double b = k.c * std::sin(q[1]);
  d.C(0, 0) = -b * qd[1];
  d.C(0, 1) = -b * (qd[0] + qd[1]);
  d.C(1, 0) = b * qd[0];
  d.C(1, 1) = 0;
}
void twoLinkGravity(const TwoLinkCoefficients& k, CVecRef q, ModelData& d) {
  const double c12 = std::cos(q[0] + q[1]);
  d.G[0] = k.g1 * std::cos(q[0]) + k.g2 * c12;
  d.G[1] = k.g2 * c12;
}
void twoLinkBias(const TwoLinkCoefficients& k, CVecRef q, CVecRef qd, ModelData& d) {
  const double b = k.c * std::sin(q[1]);
  twoLinkGravity(k, q, d);
  d.h[0] = -b * (2 * qd[0] * qd[1] + qd[1] * qd[1]) + d.G[0];
  d.h[1] = b * qd[0] * qd[0] + d.G[1];
}
void twoLinkDerivatives(const TwoLinkCoefficients& k, CVecRef q, CVecRef qd, CVecRef qdd, ModelData& d) {
  const double s2 = std::sin(q[1]), c2 = std::cos(q[1]);
  const double b = k.c * s2, bdot = k.c * c2 * qd[1];
  d.Mdot(0, 0) = -2 * b * qd[1];
  d.Mdot(0, 1) = d.Mdot(1, 0) = -b * qd[1];
  d.Mdot(1, 1) = 0;
  d.Cdot(0, 0) = -bdot * qd[1] - b * qdd[1];
  d.Cdot(0, 1) = -bdot * (qd[0] + qd[1]) - b * (qdd[0] + qdd[1]);
  d.Cdot(1, 0) = bdot * qd[0] + b * qdd[0];
  d.Cdot(1, 1) = 0;
  const double s12 = std::sin(q[0] + q[1]), w12 = qd[0] + qd[1];
  d.Gdot[0] = -k.g1 * std::sin(q[0]) * qd[0] - k.g2 * s12 * w12;
  d.Gdot[1] = -k.g2 * s12 * w12;
  twoLinkMass(k, q, d);
  twoLinkCoriolis(k, q, qd, d);
  twoLinkGravity(k, q, d);
}
// M, G, h and q̈ = M⁻¹ (τ − h) in one pass: sin q2 and cos q2 from one sincos
// (the same values as std::sin and std::cos), the rest as the functions above.
void twoLinkForward(const TwoLinkCoefficients& k, CVecRef q, CVecRef qd, CVecRef tau, ModelData& d) {
  double s2, c2;
  ::sincos(q[1], &s2, &c2);
  d.M(0, 0) = k.a + 2 * k.c * c2 + k.e1;
  d.M(0, 1) = d.M(1, 0) = k.d + k.c * c2;
  d.M(1, 1) = k.d + k.e2;
  const double b = k.c * s2;
  twoLinkGravity(k, q, d);
  d.h[0] = -b * (2 * qd[0] * qd[1] + qd[1] * qd[1]) + d.G[0];
  d.h[1] = b * qd[0] * qd[0] + d.G[1];
  d.qdd = tau - d.h;
  solveMassMatrix(d);
}
double twoLinkPotential(const TwoLinkCoefficients& k, CVecRef q) {
  return k.g1 * std::sin(q[0]) + k.g2 * std::sin(q[0] + q[1]);
}

TwoLinkCoefficients coefficients(const TwoLinkPointMassArm::Params& p) {
  const double m2 = p.m2 + p.payload;
  return {(p.m1 + m2) * p.l1 * p.l1 + m2 * p.l2 * p.l2, m2 * p.l1 * p.l2, m2 * p.l2 * p.l2, p.J1, p.J2,
          (p.m1 + m2) * p.g * p.l1, m2 * p.g * p.l2};
}
}  // namespace

void TwoLinkPointMassArm::computeMassMatrix(CVecRef q, ModelData& d) const { twoLinkMass(coefficients(p_), q, d); }
void TwoLinkPointMassArm::computeCoriolisMatrix(CVecRef q, CVecRef qd, ModelData& d) const {
  twoLinkCoriolis(coefficients(p_), q, qd, d);
}
void TwoLinkPointMassArm::computeGravity(CVecRef q, ModelData& d) const { twoLinkGravity(coefficients(p_), q, d); }
void TwoLinkPointMassArm::computeBias(CVecRef q, CVecRef qd, ModelData& d) const {
  twoLinkBias(coefficients(p_), q, qd, d);
}
void TwoLinkPointMassArm::forwardDynamics(CVecRef q, CVecRef qd, CVecRef tau, ModelData& d) const {
  twoLinkForward(coefficients(p_), q, qd, tau, d);
}
void TwoLinkPointMassArm::computeTimeDerivatives(CVecRef q, CVecRef qd, CVecRef qdd, ModelData& d) const {
  twoLinkDerivatives(coefficients(p_), q, qd, qdd, d);
}
double TwoLinkPointMassArm::potentialEnergy(CVecRef q) const { return twoLinkPotential(coefficients(p_), q); }

std::vector<ModelParameter> TwoLinkPointMassArm::parameters() const {
  return {{"m1", p_.m1, "kg", "point mass at the tip of link 1"},
          {"m2", p_.m2, "kg", "point mass at the tip of link 2"},
          {"l1", p_.l1, "m", "length of link 1"},
          {"l2", p_.l2, "m", "length of link 2"},
          {"J1", p_.J1, "kg·m²", "inertia added to M11"},
          {"J2", p_.J2, "kg·m²", "inertia added to M22"},
          {"payload", p_.payload, "kg", "point mass at the tool (tip of link 2)"},
          {"g", p_.g, "m/s²", "gravity"}};
}

std::unique_ptr<RigidBodyModel> TwoLinkPointMassArm::withParameters(const ParameterMap& values) const {
  const auto v = mergeParameters(parameters(), values, kind());
  return std::make_unique<TwoLinkPointMassArm>(Params{v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]});
}

// ---------------------------------------------------------------- SPEC 2.2
double YangTwoLinkArm::m2eff() const { return p_.m2 + p_.payload; }
double YangTwoLinkArm::lc2eff() const { return (p_.m2 * p_.lc2 + p_.payload * p_.l2) / m2eff(); }
double YangTwoLinkArm::J2eff() const {
  const double c = lc2eff();
  return p_.J2 + p_.m2 * (p_.lc2 - c) * (p_.lc2 - c) + p_.payload * (p_.l2 - c) * (p_.l2 - c);
}

namespace {
TwoLinkCoefficients coefficients(const YangTwoLinkArm& arm, const YangTwoLinkArm::Params& p) {
  const double m2 = arm.m2eff(), lc2 = arm.lc2eff(), J2 = arm.J2eff();
  // a + e1 = m1 lc1² + m2 (l1² + lc2²) + J1 + J2, d + e2 = m2 lc2² + J2.
  const double dd = m2 * lc2 * lc2 + J2;
  return {p.m1 * p.lc1 * p.lc1 + m2 * p.l1 * p.l1 + p.J1 + dd, m2 * p.l1 * lc2, dd, 0.0, 0.0,
          p.g * (p.m1 * p.lc1 + m2 * p.l1), m2 * p.g * lc2};
}
}  // namespace

void YangTwoLinkArm::computeMassMatrix(CVecRef q, ModelData& d) const { twoLinkMass(coefficients(*this, p_), q, d); }
void YangTwoLinkArm::computeCoriolisMatrix(CVecRef q, CVecRef qd, ModelData& d) const {
  twoLinkCoriolis(coefficients(*this, p_), q, qd, d);
}
void YangTwoLinkArm::computeGravity(CVecRef q, ModelData& d) const { twoLinkGravity(coefficients(*this, p_), q, d); }
void YangTwoLinkArm::computeBias(CVecRef q, CVecRef qd, ModelData& d) const {
  twoLinkBias(coefficients(*this, p_), q, qd, d);
}
void YangTwoLinkArm::forwardDynamics(CVecRef q, CVecRef qd, CVecRef tau, ModelData& d) const {
  twoLinkForward(coefficients(*this, p_), q, qd, tau, d);
}
void YangTwoLinkArm::computeTimeDerivatives(CVecRef q, CVecRef qd, CVecRef qdd, ModelData& d) const {
  twoLinkDerivatives(coefficients(*this, p_), q, qd, qdd, d);
}
double YangTwoLinkArm::potentialEnergy(CVecRef q) const { return twoLinkPotential(coefficients(*this, p_), q); }

std::vector<ModelParameter> YangTwoLinkArm::parameters() const {
  return {{"m1", p_.m1, "kg", "mass of link 1"},
          {"m2", p_.m2, "kg", "mass of link 2"},
          {"l1", p_.l1, "m", "length of link 1"},
          {"l2", p_.l2, "m", "length of link 2"},
          {"lc1", p_.lc1, "m", "joint 1 to centre of mass of link 1"},
          {"lc2", p_.lc2, "m", "joint 2 to centre of mass of link 2"},
          {"J1", p_.J1, "kg·m²", "inertia of link 1 about its centre of mass"},
          {"J2", p_.J2, "kg·m²", "inertia of link 2 about its centre of mass"},
          {"payload", p_.payload, "kg", "point mass at the tool (tip of link 2)"},
          {"g", p_.g, "m/s²", "gravity"}};
}

std::unique_ptr<RigidBodyModel> YangTwoLinkArm::withParameters(const ParameterMap& values) const {
  const auto v = mergeParameters(parameters(), values, kind());
  return std::make_unique<YangTwoLinkArm>(Params{v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9]});
}

// ---------------------------------------------------------------- SPEC 2.3
void CartPendulum::computeMassMatrix(CVecRef q, ModelData& d) const {
  const double c = p_.mp * p_.l * std::cos(q[1]);
  d.M(0, 0) = p_.mc + p_.mp;
  d.M(0, 1) = d.M(1, 0) = c;
  d.M(1, 1) = p_.J + p_.mp * p_.l * p_.l;
}
void CartPendulum::computeCoriolisMatrix(CVecRef q, CVecRef qd, ModelData& d) const {
  d.C.setZero();
  d.C(0, 1) = -p_.mp * p_.l * qd[1] * std::sin(q[1]);
}
void CartPendulum::computeGravity(CVecRef q, ModelData& d) const {
  d.G[0] = 0;
  d.G[1] = -p_.mp * p_.g * p_.l * std::sin(q[1]);
}
void CartPendulum::computeTimeDerivatives(CVecRef q, CVecRef qd, CVecRef qdd, ModelData& d) const {
  const double s = std::sin(q[1]), c = std::cos(q[1]), ml = p_.mp * p_.l;
  d.Mdot.setZero();
  d.Mdot(0, 1) = d.Mdot(1, 0) = -ml * s * qd[1];
  d.Cdot.setZero();
  d.Cdot(0, 1) = -ml * (qdd[1] * s + qd[1] * qd[1] * c);
  d.Gdot[0] = 0;
  d.Gdot[1] = -p_.mp * p_.g * p_.l * c * qd[1];
  computeMassMatrix(q, d);
  computeCoriolisMatrix(q, qd, d);
  computeGravity(q, d);
}
double CartPendulum::potentialEnergy(CVecRef q) const { return p_.mp * p_.g * p_.l * std::cos(q[1]); }

std::vector<ModelParameter> CartPendulum::parameters() const {
  return {{"mc", p_.mc, "kg", "cart mass"},
          {"mp", p_.mp, "kg", "pendulum mass"},
          {"l", p_.l, "m", "pivot to pendulum centre of mass"},
          {"J", p_.J, "kg·m²", "pendulum inertia about its centre of mass"},
          {"g", p_.g, "m/s²", "gravity"}};
}

std::unique_ptr<RigidBodyModel> CartPendulum::withParameters(const ParameterMap& values) const {
  const auto v = mergeParameters(parameters(), values, kind());
  return std::make_unique<CartPendulum>(Params{v[0], v[1], v[2], v[3], v[4]});
}

}  // namespace rl::sim
