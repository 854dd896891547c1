// Sensing chain between the true plant state and what a controller sees.
//
// Position: q_m = quantise(q + n), n ~ U(−noise, +noise) from a seeded
// generator (std::mt19937_64, so a seed gives the same run on every machine
// with the same standard library), quantise(x) = quantum · round(x / quantum).
//
// Velocity, one of:
//  - exact: the true q̇ (noise-free), for idealised studies;
//  - pseudo_differentiator: v = a/(T a + 1) q_m, the thesis's filtered
//    derivative, discretised with the bilinear (Tustin) transform at Ts:
//      v[k] = ((2T − Ts) v[k−1] + 2 (q_m[k] − q_m[k−1])) / (2T + Ts).
//    Tustin keeps the filter stable for every T > 0 and matches the
//    continuous filter's phase well below the Nyquist frequency.
//    Start-up: reset(q0, q̇0) puts the filter in the steady state of a motion
//    at q̇0, so the first estimate is exactly q̇0 (v[0] = q̇0, not the
//    (2T − Ts)/(2T + Ts) q̇0 a filter at rest would give) and a constant
//    velocity is estimated exactly from the first sample on.
//
// Acceleration estimate (for time-delay estimation): the same filter applied
// to the velocity estimate (exact mode: backward difference of the true q̇).
#pragma once

#include "robustlab/sim/model.hpp"

#include <cstdint>
#include <random>

namespace rl::sim {

enum class VelocitySource : std::uint8_t { exact, pseudo_differentiator };

struct SensingConfig {
  double noise = 0.0;    // uniform position noise half-width, rad
  double quantum = 0.0;  // position quantisation step, rad (0 = none)
  VelocitySource velocity = VelocitySource::exact;
  double filterT = 1e-3;  // T of a/(T a + 1), s
  std::uint64_t seed = 1;
};

struct Measurement {
  Vec q, qd, qdd;
};

class Sensor {
 public:
  Sensor(int dof, double controlPeriod, SensingConfig config);
  // Starts the filters on the initial state: the first velocity estimate is q̇0.
  void reset(CVecRef q0, CVecRef qd0);
  // One sample per control period. Never allocates.
  void measure(CVecRef qTrue, CVecRef qdTrue, Measurement& out) noexcept;
  // Pass-through for plants that measure themselves (hardware): no noise, but
  // the velocity and acceleration estimates still run.
  void measureReading(CVecRef qRead, CVecRef qdRead, Measurement& out) noexcept;
  const SensingConfig& config() const { return config_; }
  // The pseudo-differentiator as it runs each period: v[k] = a·v[k−1] + b·(q[k] − q[k−1]),
  // the same for the acceleration from v (Tustin's discretisation of s/(T s + 1)).
  struct Filter {
    double a, b;
  };
  Filter velocityFilter() const noexcept {
    const double T = config_.filterT;
    return {(2 * T - Ts_) / (2 * T + Ts_), 2.0 / (2 * T + Ts_)};
  }

 private:
  void estimate(const Vec& qm, CVecRef qdTrue, Measurement& out) noexcept;
  int n_;
  double Ts_;
  SensingConfig config_;
  std::mt19937_64 rng_;
  Vec qPrev_, vPrev_, aPrev_, vTruePrev_, qm_;
  bool first_ = true;
};

}  // namespace rl::sim
