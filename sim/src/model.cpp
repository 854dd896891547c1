#include "robustlab/sim/model.hpp"

#include "robustlab/sim/analytic_models.hpp"
#include "robustlab/sim/urdf_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rl::sim {

ModelData::ModelData(int n)
    : M(Mat::Zero(n, n)),
      C(Mat::Zero(n, n)),
      Mdot(Mat::Zero(n, n)),
      Cdot(Mat::Zero(n, n)),
      G(Vec::Zero(n)),
      h(Vec::Zero(n)),
      Gdot(Vec::Zero(n)),
      qdd(Vec::Zero(n)),
      tmp(Vec::Zero(n)),
      M2(Mat::Zero(n, n)),
      C2(Mat::Zero(n, n)),
      G2(Vec::Zero(n)),
      q2(Vec::Zero(n)),
      qd2(Vec::Zero(n)),
      llt(n) {}

std::vector<std::string> RigidBodyModel::jointNames() const {
  std::vector<std::string> names;
  for (int i = 0; i < dof(); ++i) names.push_back(indexedName("q", i + 1));
  return names;
}

void RigidBodyModel::computeBias(CVecRef q, CVecRef qd, ModelData& d) const {
  computeCoriolisMatrix(q, qd, d);
  computeGravity(q, d);
  d.h.noalias() = d.C * qd;
  d.h += d.G;
}

void RigidBodyModel::forwardDynamics(CVecRef q, CVecRef qd, CVecRef tau, ModelData& d) const {
  computeMassMatrix(q, d);
  computeBias(q, qd, d);
  d.qdd = tau - d.h;
  solveMassMatrix(d);
}

void solveMassMatrix(ModelData& d) noexcept {
  if (d.M.rows() == 2) {
    // The same operations as Eigen's LLT and its two triangular solves, in the
    // same order (so the same result, bit for bit), without the dynamic-size
    // machinery that took a fifth of a two-link step.
    const double l11 = std::sqrt(d.M(0, 0));
    const double l21 = d.M(1, 0) / l11;
    const double l22 = std::sqrt(d.M(1, 1) - l21 * l21);
    const double y1 = d.qdd[0] / l11;
    const double y2 = (d.qdd[1] - l21 * y1) / l22;
    d.qdd[1] = y2 / l22;
    d.qdd[0] = (y1 - l21 * d.qdd[1]) / l11;
    return;
  }
  d.llt.compute(d.M);
  d.llt.solveInPlace(d.qdd);
}

void RigidBodyModel::computeTimeDerivatives(CVecRef q, CVecRef qd, CVecRef qdd, ModelData& d) const {
  // Central difference along the motion: x(t ± h) ≈ x ± h ẋ + h²/2 ẍ.
  const double h = 1e-6;
  d.q2 = q + h * qd + 0.5 * h * h * qdd;
  d.qd2 = qd + h * qdd;
  computeMassMatrix(d.q2, d);
  d.M2 = d.M;
  computeCoriolisMatrix(d.q2, d.qd2, d);
  d.C2 = d.C;
  computeGravity(d.q2, d);
  d.G2 = d.G;
  d.q2 = q - h * qd + 0.5 * h * h * qdd;
  d.qd2 = qd - h * qdd;
  computeMassMatrix(d.q2, d);
  computeCoriolisMatrix(d.q2, d.qd2, d);
  computeGravity(d.q2, d);
  d.Mdot = (d.M2 - d.M) / (2 * h);
  d.Cdot = (d.C2 - d.C) / (2 * h);
  d.Gdot = (d.G2 - d.G) / (2 * h);
  // Leave M, C, G at the nominal point.
  computeMassMatrix(q, d);
  computeCoriolisMatrix(q, qd, d);
  computeGravity(q, d);
}

double RigidBodyModel::kineticEnergy(CVecRef q, CVecRef qd, ModelData& d) const {
  computeMassMatrix(q, d);
  return 0.5 * qd.dot(d.M * qd);
}

double RigidBodyModel::parameter(std::string_view name) const {
  for (const auto& p : parameters())
    if (p.name == name) return p.value;
  throw std::invalid_argument("model '" + std::string(kind()) + "' has no parameter '" + std::string(name) + "'");
}

std::vector<double> mergeParameters(const std::vector<ModelParameter>& current, const ParameterMap& overrides,
                                    std::string_view kind) {
  std::vector<double> values;
  for (const auto& p : current) values.push_back(p.value);
  for (const auto& [name, value] : overrides) {
    auto it = std::find_if(current.begin(), current.end(), [&](const ModelParameter& p) { return p.name == name; });
    if (it == current.end()) {
      std::string allowed;
      for (const auto& p : current) allowed += (allowed.empty() ? "" : ", ") + p.name;
      throw std::invalid_argument("model '" + std::string(kind) + "' has no parameter '" + name +
                                  "'; allowed: " + allowed);
    }
    if (!std::isfinite(value) || value < 0 || (value == 0 && it->name != "payload")) {
      throw std::invalid_argument("model '" + std::string(kind) + "' parameter '" + name + "' = " +
                                  std::to_string(value) + " is not physical; it must be finite and > 0" +
                                  (it->name == "payload" ? " (payload ≥ 0)" : ""));
    }
    values[static_cast<std::size_t>(it - current.begin())] = value;
  }
  return values;
}

std::vector<std::string> modelKinds() { return {"two_link_point_mass", "yang_two_link", "cart_pendulum", "cool3", "cool7"}; }

ModelPtr makeModel(std::string_view kind, const ParameterMap& overrides) {
  std::unique_ptr<RigidBodyModel> base;
  if (kind == "two_link_point_mass") base = std::make_unique<TwoLinkPointMassArm>();
  else if (kind == "yang_two_link") base = std::make_unique<YangTwoLinkArm>();
  else if (kind == "cart_pendulum") base = std::make_unique<CartPendulum>();
  else if (kind == "cool3" || kind == "cool7") {
    // The COOL right arm of robots/cool_arm.urdf: joints 1R, 4R, 7R (others
    // locked at 0), or all seven.
    UrdfModel::Options o;
    o.kind = std::string(kind);
    if (kind == "cool3") o.activeJoints = {1, 4, 7};
    base = std::make_unique<UrdfModel>(loadUrdfChain(robotsDirectory() + "/cool_arm.urdf", "tool"), o);
  }
  else {
    std::string allowed;
    for (const auto& k : modelKinds()) allowed += (allowed.empty() ? "" : ", ") + k;
    throw std::invalid_argument("unknown model '" + std::string(kind) + "'; allowed: " + allowed);
  }
  if (overrides.empty()) return ModelPtr(std::move(base));
  return ModelPtr(base->withParameters(overrides));
}

}  // namespace rl::sim
