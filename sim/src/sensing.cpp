#include "robustlab/sim/sensing.hpp"

#include <cmath>
#include <stdexcept>

namespace rl::sim {

Sensor::Sensor(int dof, double controlPeriod, SensingConfig config)
    : n_(dof), Ts_(controlPeriod), config_(config), rng_(config.seed) {
  if (!(config_.noise >= 0) || !(config_.quantum >= 0))
    throw std::invalid_argument("sensing: noise and quantum must be ≥ 0");
  if (config_.velocity == VelocitySource::pseudo_differentiator && !(config_.filterT > 0))
    throw std::invalid_argument("sensing: the pseudo-differentiator needs T > 0");
  for (Vec* v : {&qPrev_, &vPrev_, &aPrev_, &vTruePrev_, &qm_}) *v = Vec::Zero(n_);
}

void Sensor::reset(CVecRef q0, CVecRef qd0) {
  rng_.seed(config_.seed);
  qPrev_ = q0;
  vPrev_ = qd0;
  vTruePrev_ = qd0;
  aPrev_.setZero();
  first_ = true;
}

void Sensor::estimate(const Vec& qm, CVecRef qdTrue, Measurement& out) noexcept {
  out.q = qm;
  if (first_ && config_.velocity == VelocitySource::pseudo_differentiator) {
    // The filter starts in the steady state of the initial motion: the first
    // estimate is q̇(0) itself (no derivative kick from the first difference,
    // and no lag: a motion at constant velocity is estimated exactly from the
    // first sample on), the acceleration estimate 0.
    qPrev_ = qm;
    first_ = false;
    out.qd = vPrev_;
    out.qdd.setZero();
    aPrev_.setZero();
    return;
  }
  if (first_) {
    qPrev_ = qm;
    first_ = false;
  }
  if (config_.velocity == VelocitySource::exact) {
    out.qd = qdTrue;
    out.qdd = (qdTrue - vTruePrev_) / Ts_;
    vTruePrev_ = qdTrue;
    return;
  }
  const auto [a, b] = velocityFilter();
  for (int i = 0; i < n_; ++i) {
    const double v = a * vPrev_[i] + b * (qm[i] - qPrev_[i]);
    out.qdd[i] = a * aPrev_[i] + b * (v - vPrev_[i]);
    out.qd[i] = v;
  }
  aPrev_ = out.qdd;
  vPrev_ = out.qd;
  qPrev_ = qm;
}

void Sensor::measure(CVecRef qTrue, CVecRef qdTrue, Measurement& out) noexcept {
  for (int i = 0; i < n_; ++i) {
    double x = qTrue[i];
    if (config_.noise > 0) {
      // 53-bit uniform in [0, 1), mapped to [−noise, +noise): same numbers on every platform.
      const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
      x += config_.noise * (2 * u - 1);
    }
    if (config_.quantum > 0) x = config_.quantum * std::round(x / config_.quantum);
    qm_[i] = x;
  }
  estimate(qm_, qdTrue, out);
}

void Sensor::measureReading(CVecRef qRead, CVecRef qdRead, Measurement& out) noexcept {
  qm_ = qRead;
  estimate(qm_, qdRead, out);
}

}  // namespace rl::sim
