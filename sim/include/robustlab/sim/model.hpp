// Rigid-body model interface: M(q) q̈ + C(q, q̇) q̇ + G(q) = τ.
//
// Model/data split (as in Pinocchio): a RigidBodyModel is immutable and may be
// shared between a plant and a controller's nominal model; every evaluation
// writes into a caller-owned ModelData workspace, preallocated once, so the
// evaluation functions never allocate.
//
// Conventions (SPEC 2): joint angles in rad, g = 9.81 m/s² along −z, C(q, q̇)
// always in Christoffel-symbol form so that Ṁ − 2C is skew symmetric.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace rl::sim {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using CVecRef = const Eigen::Ref<const Vec>&;
using VecRef = Eigen::Ref<Vec>;

inline constexpr double kGravity = 9.81;

// "q" + 1 → "q1" (written with += to dodge GCC 12's false -Wrestrict on
// operator+ of a literal and a temporary string).
inline std::string indexedName(std::string_view prefix, int index) {
  std::string s(prefix);
  s += std::to_string(index);
  return s;
}

// One physical parameter of a model (mass, length, inertia, payload, ...).
struct ModelParameter {
  std::string name;
  double value = 0.0;
  std::string unit;
  std::string description;
};

using ParameterMap = std::map<std::string, double>;

// Preallocated workspace for one model. Sized by RigidBodyModel::makeData().
struct ModelData {
  explicit ModelData(int dof);
  Mat M, C, Mdot, Cdot;
  Vec G, h, Gdot, qdd, tmp;
  // Scratch for the default numerical derivatives.
  Mat M2, C2;
  Vec G2, q2, qd2;
  Eigen::LLT<Mat> llt;
};

// d.qdd ← M⁻¹ d.qdd with the mass matrix in d.M (symmetric positive definite):
// Cholesky, closed form for two joints.
void solveMassMatrix(ModelData& d) noexcept;

class RigidBodyModel {
 public:
  virtual ~RigidBodyModel() = default;

  // Stable identifier of the model family, e.g. "two_link_point_mass".
  virtual std::string_view kind() const = 0;
  virtual int dof() const = 0;
  virtual std::vector<std::string> jointNames() const;

  // d.M = M(q)
  virtual void computeMassMatrix(CVecRef q, ModelData& d) const = 0;
  // d.C = C(q, q̇), Christoffel form
  virtual void computeCoriolisMatrix(CVecRef q, CVecRef qd, ModelData& d) const = 0;
  // d.G = G(q)
  virtual void computeGravity(CVecRef q, ModelData& d) const = 0;
  // d.h = C(q, q̇) q̇ + G(q). The default uses the two functions above.
  virtual void computeBias(CVecRef q, CVecRef qd, ModelData& d) const;
  // d.qdd = M⁻¹ (τ − h). Also leaves d.M and d.h filled.
  virtual void forwardDynamics(CVecRef q, CVecRef qd, CVecRef tau, ModelData& d) const;
  // Time derivatives along a trajectory (q, q̇, q̈): d.Mdot = Ṁ, d.Cdot = Ċ,
  // d.Gdot = Ġ. The default is a central difference along the motion
  // (step 1e−6 s in time); analytic models override it with exact formulas.
  virtual void computeTimeDerivatives(CVecRef q, CVecRef qd, CVecRef qdd, ModelData& d) const;

  virtual double kineticEnergy(CVecRef q, CVecRef qd, ModelData& d) const;
  virtual double potentialEnergy(CVecRef q) const = 0;

  // Named physical parameters, in a fixed order.
  virtual std::vector<ModelParameter> parameters() const = 0;
  // A copy with some parameters replaced. Throws std::invalid_argument naming
  // the unknown parameter and the allowed ones, or a non-physical value.
  virtual std::unique_ptr<RigidBodyModel> withParameters(const ParameterMap& values) const = 0;

  std::unique_ptr<ModelData> makeData() const { return std::make_unique<ModelData>(dof()); }
  double parameter(std::string_view name) const;
};

using ModelPtr = std::shared_ptr<const RigidBodyModel>;

// Builds an analytic model by kind with parameter overrides (defaults from
// SPEC 2). Throws std::invalid_argument listing the known kinds.
ModelPtr makeModel(std::string_view kind, const ParameterMap& overrides = {});
std::vector<std::string> modelKinds();

// Helper for withParameters(): validates names and positivity against the
// current parameter list, returns the merged values in declaration order.
std::vector<double> mergeParameters(const std::vector<ModelParameter>& current,
                                    const ParameterMap& overrides, std::string_view kind);

}  // namespace rl::sim
