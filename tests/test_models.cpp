// Physics invariants of every analytic model (SPEC 2): M symmetric positive
// definite, Ṁ − 2C skew symmetric, M q̈ + C q̇ + G = τ round trip, exact time
// derivatives against finite differences, energy conserved with τ = 0.
#include "robustlab/sim/analytic_models.hpp"
#include "robustlab/sim/plant.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <random>

using namespace rl::sim;

namespace {

struct ModelCase {
  std::string kind;
  ParameterMap params;
};

std::vector<ModelCase> cases() {
  return {{"two_link_point_mass", {}},
          {"two_link_point_mass", {{"payload", 0.5}, {"m1", 0.7}}},
          {"yang_two_link", {}},
          {"yang_two_link", {{"payload", 0.3}}},
          {"cart_pendulum", {}},
          {"cart_pendulum", {{"mp", 2.0}}}};
}

class ModelInvariants : public ::testing::TestWithParam<ModelCase> {
 protected:
  void SetUp() override {
    model = makeModel(GetParam().kind, GetParam().params);
    data = model->makeData();
  }
  Vec randomVec(double scale) {
    Vec v(model->dof());
    for (int i = 0; i < v.size(); ++i) v[i] = scale * (2 * uni(rng) - 1);
    return v;
  }
  ModelPtr model;
  std::unique_ptr<ModelData> data;
  std::mt19937_64 rng{42};
  std::uniform_real_distribution<double> uni{0.0, 1.0};
};

TEST_P(ModelInvariants, MassMatrixIsSymmetricPositiveDefinite) {
  for (int k = 0; k < 200; ++k) {
    const Vec q = randomVec(3.2);
    model->computeMassMatrix(q, *data);
    const Mat M = data->M;
    EXPECT_LT((M - M.transpose()).norm(), 1e-12);
    Eigen::SelfAdjointEigenSolver<Mat> es(M);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0) << "q = " << q.transpose();
  }
}

TEST_P(ModelInvariants, MdotMinusTwoCIsSkewSymmetric) {
  for (int k = 0; k < 200; ++k) {
    const Vec q = randomVec(3.2), qd = randomVec(4.0);
    // Ṁ by central difference of M along q̇ (independent of the model's own derivative).
    const double h = 1e-6;
    model->computeMassMatrix(q + h * qd, *data);
    const Mat Mp = data->M;
    model->computeMassMatrix(q - h * qd, *data);
    const Mat Mdot = (Mp - data->M) / (2 * h);
    model->computeCoriolisMatrix(q, qd, *data);
    const Mat N = Mdot - 2 * data->C;
    EXPECT_LT((N + N.transpose()).norm(), 1e-6 * (1 + Mdot.norm()));
    const Vec x = randomVec(1.0);
    EXPECT_NEAR(x.dot(N * x), 0.0, 1e-6 * (1 + N.norm()));
  }
}

TEST_P(ModelInvariants, ForwardDynamicsRoundTrip) {
  for (int k = 0; k < 200; ++k) {
    const Vec q = randomVec(3.0), qd = randomVec(3.0), tau = randomVec(50.0);
    model->forwardDynamics(q, qd, tau, *data);
    const Vec qdd = data->qdd;
    model->computeMassMatrix(q, *data);
    model->computeCoriolisMatrix(q, qd, *data);
    model->computeGravity(q, *data);
    const Vec back = data->M * qdd + data->C * qd + data->G;
    EXPECT_LT((back - tau).norm(), 1e-9 * (1 + tau.norm()));
    // h computed directly agrees with C q̇ + G.
    model->computeBias(q, qd, *data);
    EXPECT_LT((data->h - (data->C * qd + data->G)).norm(), 1e-10 * (1 + data->h.norm()));
  }
}

// The two-joint models solve M q̈ = τ − h in closed form and in one pass;
// the general path (mass matrix, bias, Eigen's LLT) must give the same q̈ bit
// for bit, so that runs are the same whatever the path.
TEST_P(ModelInvariants, ForwardDynamicsEqualsTheGeneralPathBitForBit) {
  auto general = model->makeData();
  for (int k = 0; k < 500; ++k) {
    const Vec q = randomVec(3.0), qd = randomVec(3.0), tau = randomVec(50.0);
    model->forwardDynamics(q, qd, tau, *data);
    model->computeMassMatrix(q, *general);
    model->computeBias(q, qd, *general);
    Eigen::LLT<Mat> llt(general->M);
    Vec qdd = tau - general->h;
    llt.solveInPlace(qdd);
    for (int i = 0; i < qdd.size(); ++i) EXPECT_EQ(data->qdd[i], qdd[i]) << "q̈" << i + 1 << " at sample " << k;
  }
}

TEST(MassMatrixSolve, TwoJointsEqualEigensLltBitForBit) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ModelData d(2);
  for (int k = 0; k < 10000; ++k) {
    // Symmetric positive definite, from well to badly conditioned.
    Mat A(2, 2);
    A << u(rng), u(rng), u(rng), u(rng);
    const Mat M = A * A.transpose() + std::pow(10.0, -6 * std::abs(u(rng))) * Mat::Identity(2, 2);
    const Vec b = Vec::Random(2) * 100;
    d.M = M;
    d.qdd = b;
    solveMassMatrix(d);
    Vec x = b;
    Eigen::LLT<Mat>(M).solveInPlace(x);
    ASSERT_EQ(d.qdd[0], x[0]) << k;
    ASSERT_EQ(d.qdd[1], x[1]) << k;
  }
}

TEST_P(ModelInvariants, GravityIsGradientOfPotential) {
  for (int k = 0; k < 50; ++k) {
    const Vec q = randomVec(3.0);
    model->computeGravity(q, *data);
    for (int i = 0; i < model->dof(); ++i) {
      Vec dq = Vec::Zero(model->dof());
      dq[i] = 1e-6;
      const double grad = (model->potentialEnergy(q + dq) - model->potentialEnergy(q - dq)) / 2e-6;
      EXPECT_NEAR(data->G[i], grad, 1e-6 * (1 + std::abs(grad)));
    }
  }
}

TEST_P(ModelInvariants, TimeDerivativesMatchFiniteDifferences) {
  for (int k = 0; k < 100; ++k) {
    const Vec q = randomVec(3.0), qd = randomVec(3.0), qdd = randomVec(5.0);
    model->computeTimeDerivatives(q, qd, qdd, *data);
    const Mat Mdot = data->Mdot, Cdot = data->Cdot;
    const Vec Gdot = data->Gdot;
    // Finite differences along x(t ± h) = x ± h ẋ + h²/2 ẍ.
    const double h = 1e-5;
    auto at = [&](double s, Mat& M, Mat& C, Vec& G) {
      const Vec qs = q + s * qd + 0.5 * s * s * qdd, qds = qd + s * qdd;
      model->computeMassMatrix(qs, *data);
      M = data->M;
      model->computeCoriolisMatrix(qs, qds, *data);
      C = data->C;
      model->computeGravity(qs, *data);
      G = data->G;
    };
    Mat Mp, Cp, Mm, Cm;
    Vec Gp, Gm;
    at(h, Mp, Cp, Gp);
    at(-h, Mm, Cm, Gm);
    const Mat MdotFd = (Mp - Mm) / (2 * h), CdotFd = (Cp - Cm) / (2 * h);
    const Vec GdotFd = (Gp - Gm) / (2 * h);
    EXPECT_LE((Mdot - MdotFd).norm(), 1e-6 * std::max(1.0, MdotFd.norm()));
    EXPECT_LE((Cdot - CdotFd).norm(), 1e-6 * std::max(1.0, CdotFd.norm()));
    EXPECT_LE((Gdot - GdotFd).norm(), 1e-6 * std::max(1.0, GdotFd.norm()));
  }
}

TEST_P(ModelInvariants, EnergyIsConservedWithoutInputOrFriction) {
  SimulatedPlantConfig cfg;
  cfg.model = model;
  cfg.controlPeriod = 1e-4;
  cfg.dt = 1e-4;
  SimulatedPlant plant(cfg);
  Vec q0 = Vec::Constant(model->dof(), 0.3), qd0 = Vec::Constant(model->dof(), 0.5);
  plant.reset(q0, qd0);
  const double e0 = plant.totalEnergy();
  const Vec zero = Vec::Zero(model->dof());
  double worst = 0;
  for (int k = 0; k < 100000; ++k) {  // 10 s at 0.1 ms
    ASSERT_EQ(plant.step(zero).status, PlantStatus::ok);
    if (k % 100 == 0) worst = std::max(worst, std::abs(plant.totalEnergy() - e0));
  }
  worst = std::max(worst, std::abs(plant.totalEnergy() - e0));
  EXPECT_LT(worst / std::abs(e0), 1e-6) << "E0 = " << e0;
  // The motion is not trivial: the state moved.
  EXPECT_GT((plant.q() - q0).norm(), 0.1);
}

INSTANTIATE_TEST_SUITE_P(AnalyticModels, ModelInvariants, ::testing::ValuesIn(cases()),
                         [](const auto& p) { return p.param.kind + "_" + std::to_string(p.index); });

TEST(AnalyticModels, SpecFormulasAtAKnownState) {
  // SPEC 2.1 at q = (0.3, 0.7): hand-evaluated entries.
  auto arm = makeModel("two_link_point_mass");
  auto d = arm->makeData();
  Vec q(2), qd(2);
  q << 0.3, 0.7;
  qd << 0.4, -0.9;
  arm->computeMassMatrix(q, *d);
  const double m1 = 0.5, m2 = 1.5, l1 = 1, l2 = 0.8, J = 5, g = 9.81;
  EXPECT_NEAR(d->M(0, 0), (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2 * m2 * l1 * l2 * std::cos(0.7) + J, 1e-12);
  EXPECT_NEAR(d->M(0, 1), m2 * l2 * l2 + m2 * l1 * l2 * std::cos(0.7), 1e-12);
  EXPECT_NEAR(d->M(1, 1), m2 * l2 * l2 + J, 1e-12);
  arm->computeBias(q, qd, *d);
  const double b = m2 * l1 * l2 * std::sin(0.7);
  EXPECT_NEAR(d->h[0], -b * (2 * 0.4 * -0.9 + 0.81) + (m1 + m2) * g * l1 * std::cos(0.3) + m2 * g * l2 * std::cos(1.0), 1e-12);
  EXPECT_NEAR(d->h[1], b * 0.16 + m2 * g * l2 * std::cos(1.0), 1e-12);
  // SPEC 2.3: M12 = mp l cos θ, h1 = −mp l θ̇² sin θ.
  auto cp = makeModel("cart_pendulum");
  auto dc = cp->makeData();
  cp->computeMassMatrix(q, *dc);
  EXPECT_NEAR(dc->M(0, 1), 0.11 * 0.1407 * std::cos(0.7), 1e-14);
  cp->computeBias(q, qd, *dc);
  EXPECT_NEAR(dc->h[0], -0.11 * 0.1407 * 0.81 * std::sin(0.7), 1e-14);
  EXPECT_NEAR(dc->h[1], -0.11 * g * 0.1407 * std::sin(0.7), 1e-14);
}

TEST(AnalyticModels, UnknownNamesAndNonPhysicalValuesAreRefused) {
  EXPECT_THROW(makeModel("three_link"), std::invalid_argument);
  try {
    makeModel("two_link_point_mass", {{"mass", 1.0}});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("allowed: m1, m2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(makeModel("yang_two_link", {{"m1", -1.0}}), std::invalid_argument);
}

}  // namespace
