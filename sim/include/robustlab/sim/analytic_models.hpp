// Analytic plant models of SPEC 2.1–2.3, with the thesis's typos resolved as
// the spec says. Each exposes its physical parameters by name so that the true
// plant and a controller's nominal model can differ (e.g. m1 +40%).
#pragma once

#include "robustlab/sim/model.hpp"

namespace rl::sim {

// SPEC 2.1, eq. (2.36)/(A.75): two-link planar arm with point masses at the
// link tips, angles from the horizontal, rotor/link inertias J1, J2 added on the
// diagonal. Defaults m = (0.5, 1.5) kg, l = (1, 0.8) m, J1 = J2 = 5 kg·m².
// `payload` is a point mass at the tip of link 2 (adds to m2).
class TwoLinkPointMassArm final : public RigidBodyModel {
 public:
  struct Params {
    double m1 = 0.5, m2 = 1.5, l1 = 1.0, l2 = 0.8, J1 = 5.0, J2 = 5.0, payload = 0.0, g = kGravity;
  };
  TwoLinkPointMassArm() = default;
  explicit TwoLinkPointMassArm(const Params& p) : p_(p) {}

  std::string_view kind() const override { return "two_link_point_mass"; }
  int dof() const override { return 2; }
  void computeMassMatrix(CVecRef q, ModelData& d) const override;
  void computeCoriolisMatrix(CVecRef q, CVecRef qd, ModelData& d) const override;
  void computeGravity(CVecRef q, ModelData& d) const override;
  void computeBias(CVecRef q, CVecRef qd, ModelData& d) const override;
  void forwardDynamics(CVecRef q, CVecRef qd, CVecRef tau, ModelData& d) const override;
  void computeTimeDerivatives(CVecRef q, CVecRef qd, CVecRef qdd, ModelData& d) const override;
  double potentialEnergy(CVecRef q) const override;
  std::vector<ModelParameter> parameters() const override;
  std::unique_ptr<RigidBodyModel> withParameters(const ParameterMap& values) const override;
  const Params& params() const { return p_; }

 private:
  Params p_;
};

// SPEC 2.2, Appendix A.7, Table A.1: Yang et al.'s two-link arm with
// distributed links (centre of mass lc, inertia J about the centre of mass).
// `payload` is a point mass at the tip of link 2 (lumped into m2, lc2, J2).
class YangTwoLinkArm final : public RigidBodyModel {
 public:
  struct Params {
    double m1 = 4.0, m2 = 2.0, l1 = 0.5, l2 = 0.25, lc1 = 0.25, lc2 = 0.15, J1 = 1.0, J2 = 0.8,
           payload = 0.0, g = kGravity;
  };
  YangTwoLinkArm() = default;
  explicit YangTwoLinkArm(const Params& p) : p_(p) {}

  std::string_view kind() const override { return "yang_two_link"; }
  int dof() const override { return 2; }
  void computeMassMatrix(CVecRef q, ModelData& d) const override;
  void computeCoriolisMatrix(CVecRef q, CVecRef qd, ModelData& d) const override;
  void computeGravity(CVecRef q, ModelData& d) const override;
  void computeBias(CVecRef q, CVecRef qd, ModelData& d) const override;
  void forwardDynamics(CVecRef q, CVecRef qd, CVecRef tau, ModelData& d) const override;
  void computeTimeDerivatives(CVecRef q, CVecRef qd, CVecRef qdd, ModelData& d) const override;
  double potentialEnergy(CVecRef q) const override;
  std::vector<ModelParameter> parameters() const override;
  std::unique_ptr<RigidBodyModel> withParameters(const ParameterMap& values) const override;

  // Lumped link-2 values including the payload.
  double m2eff() const;
  double lc2eff() const;
  double J2eff() const;

 private:
  Params p_;
};

// SPEC 2.3, Appendix A.3, Table 2.1: cart-pendulum, q = [y, θ], θ = 0 upright,
// input F = [f1, 0]. Defaults mc = 1.12 kg, mp = 0.11 kg, l = 0.1407 m,
// J = 0.0038 kg·m².
class CartPendulum final : public RigidBodyModel {
 public:
  struct Params {
    double mc = 1.12, mp = 0.11, l = 0.1407, J = 0.0038, g = kGravity;
  };
  CartPendulum() = default;
  explicit CartPendulum(const Params& p) : p_(p) {}

  std::string_view kind() const override { return "cart_pendulum"; }
  int dof() const override { return 2; }
  std::vector<std::string> jointNames() const override { return {"y", "theta"}; }
  void computeMassMatrix(CVecRef q, ModelData& d) const override;
  void computeCoriolisMatrix(CVecRef q, CVecRef qd, ModelData& d) const override;
  void computeGravity(CVecRef q, ModelData& d) const override;
  void computeTimeDerivatives(CVecRef q, CVecRef qd, CVecRef qdd, ModelData& d) const override;
  double potentialEnergy(CVecRef q) const override;
  std::vector<ModelParameter> parameters() const override;
  std::unique_ptr<RigidBodyModel> withParameters(const ParameterMap& values) const override;
  const Params& params() const { return p_; }

 private:
  Params p_;
};

}  // namespace rl::sim
