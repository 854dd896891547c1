#include "robustlab/sim/plant.hpp"

#include <cmath>
#include <stdexcept>

namespace rl::sim {

SimulatedPlant::SimulatedPlant(SimulatedPlantConfig config) : config_(std::move(config)) {
  if (!config_.model) throw std::invalid_argument("simulated plant: no model");
  n_ = config_.model->dof();
  const double ratio = config_.controlPeriod / config_.dt;
  substeps_ = static_cast<int>(std::lround(ratio));
  if (!(config_.dt > 0) || !(config_.controlPeriod > 0) || substeps_ < 1 || std::abs(ratio - substeps_) > 1e-9 * ratio)
    throw std::invalid_argument("integration step dt = " + std::to_string(config_.dt) +
                                " s must be > 0 and divide the control period Ts = " +
                                std::to_string(config_.controlPeriod) + " s");
  for (const auto& c : config_.changes)
    if (!c.model || c.model->dof() != n_) throw std::invalid_argument("parameter change: model of another size");
  auto checkSize = [&](const Vec& v, const char* what) {
    if (v.size() != 0 && v.size() != n_)
      throw std::invalid_argument(std::string(what) + " has " + std::to_string(v.size()) + " entries; the plant has " +
                                  std::to_string(n_) + " joints");
  };
  checkSize(config_.friction.viscous, "friction.viscous");
  checkSize(config_.friction.coulomb, "friction.coulomb");
  checkSize(config_.torqueLimit, "torque_limit");
  for (const auto& dist : config_.disturbances)
    for (int j : dist.joints)
      if (j < 0 || j >= n_) throw std::invalid_argument("disturbance on joint " + std::to_string(j + 1) + ": out of range");
  limit_ = config_.torqueLimit.size() ? config_.torqueLimit : Vec::Constant(n_, INFINITY);
  for (Vec* v : {&q_, &qd_, &qdd_, &tauApplied_, &tauTotal_, &k1q_, &k1v_, &k2q_, &k2v_, &k3q_, &k3v_, &k4q_, &k4v_,
                 &qs_, &vs_})
    *v = Vec::Zero(n_);
  data_ = config_.model->makeData();
  current_ = config_.model.get();
}

void SimulatedPlant::reset(CVecRef q0, CVecRef qd0) {
  if (q0.size() != n_ || qd0.size() != n_) throw std::invalid_argument("initial state of the wrong size");
  q_ = q0;
  qd_ = qd0;
  qdd_.setZero();
  qddStale_ = false;
  tauApplied_.setZero();
  t_ = 0;
  stepCount_ = 0;
  nextChange_ = 0;
  current_ = config_.model.get();
}

void SimulatedPlant::derivative(double t, CVecRef q, CVecRef qd, VecRef qddOut) const noexcept {
  tauTotal_ = tauApplied_;
  for (const auto& d : config_.disturbances) {
    if (t < d.from || t >= d.to) continue;
    const double value = d.amplitude * std::sin(d.omega * t + d.phase) + d.offset;
    for (int j : d.joints) tauTotal_[j] += value;
  }
  const auto& f = config_.friction;
  for (int i = 0; i < n_; ++i) {
    if (f.viscous.size()) tauTotal_[i] -= f.viscous[i] * qd[i];
    if (f.coulomb.size()) tauTotal_[i] -= f.coulomb[i] * ((qd[i] > 0) - (qd[i] < 0));
  }
  current_->forwardDynamics(q, qd, tauTotal_, *data_);
  qddOut = data_->qdd;
}

PlantStepResult SimulatedPlant::step(CVecRef tau) noexcept {
  for (int i = 0; i < n_; ++i) {
    const double u = tau[i];
    tauApplied_[i] = u > limit_[i] ? limit_[i] : (u < -limit_[i] ? -limit_[i] : u);
  }
  if (!tauApplied_.allFinite()) return {PlantStatus::diverged, "non-finite torque command"};
  const double h = config_.dt;
  for (int s = 0; s < substeps_; ++s) {
    while (nextChange_ < config_.changes.size() && t_ + 1e-12 >= config_.changes[nextChange_].t)
      current_ = config_.changes[nextChange_++].model.get();
    if (config_.integrator == Integrator::rk4) {
      k1q_ = qd_;
      derivative(t_, q_, qd_, k1v_);
      qs_ = q_ + 0.5 * h * k1q_;
      vs_ = qd_ + 0.5 * h * k1v_;
      k2q_ = vs_;
      derivative(t_ + 0.5 * h, qs_, vs_, k2v_);
      qs_ = q_ + 0.5 * h * k2q_;
      vs_ = qd_ + 0.5 * h * k2v_;
      k3q_ = vs_;
      derivative(t_ + 0.5 * h, qs_, vs_, k3v_);
      qs_ = q_ + h * k3q_;
      vs_ = qd_ + h * k3v_;
      k4q_ = vs_;
      derivative(t_ + h, qs_, vs_, k4v_);
      q_ += (h / 6.0) * (k1q_ + 2 * k2q_ + 2 * k3q_ + k4q_);
      qd_ += (h / 6.0) * (k1v_ + 2 * k2v_ + 2 * k3v_ + k4v_);
    } else {
      derivative(t_, q_, qd_, k1v_);
      qd_ += h * k1v_;
      q_ += h * qd_;
    }
    ++stepCount_;
    t_ = static_cast<double>(stepCount_) * h;
  }
  qddStale_ = true;  // the acceleration at the new state is evaluated only when asked (qdd())
  if (!q_.allFinite() || !qd_.allFinite()) return {PlantStatus::diverged, "non-finite plant state"};
  if (q_.cwiseAbs().maxCoeff() > config_.stateBound || qd_.cwiseAbs().maxCoeff() > config_.stateBound)
    return {PlantStatus::diverged, "plant state beyond the scenario bound"};
  return {};
}

const Vec& SimulatedPlant::qdd() const {
  if (qddStale_) {
    derivative(t_, q_, qd_, qdd_);
    qddStale_ = false;
  }
  return qdd_;
}

double SimulatedPlant::totalEnergy() {
  return current_->kineticEnergy(q_, qd_, *data_) + current_->potentialEnergy(q_);
}

}  // namespace rl::sim
