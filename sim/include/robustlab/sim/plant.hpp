// The plant interface shared by every backend (analytic rigid-body simulation,
// Bullet, servo-driven arms, real hardware), and the fixed-step simulated plant.
//
// A plant is stepped once per control period Ts with the command held constant
// (zero-order hold). Stepping never allocates and never throws: problems come
// back as a PlantStatus.
#pragma once

#include "robustlab/sim/model.hpp"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace rl::sim {

enum class PlantStatus : std::uint8_t { ok, diverged, fault };

// What a controller's output means to the plant: joint torques (the default),
// or goal positions for position-commanded servos (the `servo_direct` baseline).
enum class CommandKind : std::uint8_t { torque, position };

// Something a plant reports during a run — for hardware a saturation
// episode, an overrun, a fault, a hold, an emergency stop. Texts are static
// (never allocated), so the run loop can collect events without allocating.
struct PlantEvent {
  double t = 0;            // plant time the event refers to (an episode: its start), s
  bool safety = false;     // a safety event (limits, faults, stops) or plain plant news
  const char* type = "";   // "saturation", "overrun", "emergency_stop", …
  int joint = -1;          // −1: the plant as a whole
  double value = 0, limit = 0, duration = 0;
  const char* detail = ""; // e.g. what saturated: "torque, speed"
};

struct PlantStepResult {
  PlantStatus status = PlantStatus::ok;
  // Static text naming the cause when status != ok (never allocated).
  const char* cause = "";
};

class Plant {
 public:
  virtual ~Plant() = default;
  virtual int dof() const = 0;
  virtual std::vector<std::string> jointNames() const = 0;
  // Control period Ts the plant is stepped with.
  virtual double controlPeriod() const = 0;
  virtual void reset(CVecRef q0, CVecRef qd0) = 0;
  // Advance by one control period holding `tau` (joint torques, N·m or N).
  virtual PlantStepResult step(CVecRef tau) noexcept = 0;
  virtual double time() const = 0;
  // True state for simulations; the best available reading for hardware.
  virtual const Vec& q() const = 0;
  virtual const Vec& qd() const = 0;
  // Torque delivered during the last period (after actuator saturation).
  virtual const Vec& appliedTorque() const = 0;
  // Actuator limit per joint (+inf where none).
  virtual const Vec& torqueLimit() const = 0;
  // Optional measured external (contact) force in the task frame; empty when
  // the plant has no contact sensing.
  virtual const Vec& contactForce() const { return empty_; }
  // True when the plant's readings are real measurements (hardware) so that
  // sensing noise must not be added again.
  virtual bool measuresItself() const { return false; }
  // Events since the previous call, at most out.size() (call again while it
  // fills `out`). The run loop collects them after every step. Default: none.
  virtual std::size_t pollEvents(std::span<PlantEvent> out) noexcept {
    (void)out;
    return 0;
  }

 private:
  Vec empty_;
};

// Per-joint friction f = viscous ∘ q̇ + coulomb ∘ sign(q̇), opposing motion.
struct Friction {
  Vec viscous;  // N·m·s/rad
  Vec coulomb;  // N·m
  bool empty() const { return viscous.size() == 0 && coulomb.size() == 0; }
};

// An external torque disturbance τ_d(t) = amplitude sin(ω t + φ) + offset on
// the listed joints while from ≤ t < to; added to the actuator torque.
struct Disturbance {
  std::vector<int> joints;
  double amplitude = 0.0;
  double omega = 0.0;
  double phase = 0.0;
  double offset = 0.0;
  double from = 0.0;
  double to = 1e300;
};

// The true plant's parameters change at time t (e.g. masses ×1.5 at 40 s).
struct ParameterChange {
  double t = 0.0;
  ModelPtr model;  // the model in force from t on
  std::string description;
};

enum class Integrator : std::uint8_t {
  rk4,               // classic 4th-order Runge–Kutta (default)
  semi_implicit_euler // q̇ += dt q̈; q += dt q̇ — one dynamics evaluation per step
};

struct SimulatedPlantConfig {
  ModelPtr model;                          // true plant at t = 0
  std::vector<ParameterChange> changes;    // sorted by t
  Friction friction;
  std::vector<Disturbance> disturbances;
  Vec torqueLimit;                         // empty = unlimited
  double controlPeriod = 5e-4;             // Ts
  double dt = 5e-4;                        // integration step; must divide Ts
  Integrator integrator = Integrator::rk4;
  double stateBound = 1e6;                 // |q|, |q̇| beyond it = diverged
};

// Analytic rigid-body plant: M q̈ + C q̇ + G + f(q̇) = sat(τ) + τ_d(t).
class SimulatedPlant final : public Plant {
 public:
  // Throws std::invalid_argument when dt does not divide Ts, sizes mismatch, etc.
  explicit SimulatedPlant(SimulatedPlantConfig config);

  int dof() const override { return n_; }
  std::vector<std::string> jointNames() const override { return config_.model->jointNames(); }
  double controlPeriod() const override { return config_.controlPeriod; }
  void reset(CVecRef q0, CVecRef qd0) override;
  PlantStepResult step(CVecRef tau) noexcept override;
  double time() const override { return t_; }
  const Vec& q() const override { return q_; }
  const Vec& qd() const override { return qd_; }
  const Vec& appliedTorque() const override { return tauApplied_; }
  const Vec& torqueLimit() const override { return limit_; }
  // True acceleration at the end of the last step (for oracles and tests;
  // evaluated when asked, not by every step).
  const Vec& qdd() const;
  const RigidBodyModel& currentModel() const { return *current_; }
  double totalEnergy();

 private:
  void derivative(double t, CVecRef q, CVecRef qd, VecRef qddOut) const noexcept;

  SimulatedPlantConfig config_;
  int n_;
  int substeps_;
  const RigidBodyModel* current_;
  std::size_t nextChange_ = 0;
  double t_ = 0.0;
  long long stepCount_ = 0;
  Vec q_, qd_, tauApplied_, limit_;
  mutable Vec qdd_, tauTotal_;
  mutable bool qddStale_ = false;
  // RK4 stages
  Vec k1q_, k1v_, k2q_, k2v_, k3q_, k3v_, k4q_, k4v_, qs_, vs_;
  std::unique_ptr<ModelData> data_;
};

}  // namespace rl::sim
