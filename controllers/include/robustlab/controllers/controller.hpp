// The controller interface.
//
// A controller is its immutable description (ControllerInfo), its parameters
// (a Params struct bound to a declare-once table, see params.hpp) and its
// mutable state (integrators, adaptive gains, filters, delay buffers) kept in
// an explicit State struct, so reset, replay and snapshots are copies.
//
// compute() runs once per control period Ts. It is real-time safe: it does not
// allocate, lock, throw or do I/O; problems are returned as a ControlStatus.
#pragma once

#include "robustlab/controllers/params.hpp"
#include "robustlab/sim/model.hpp"
#include "robustlab/sim/plant.hpp"
#include "robustlab/sim/reference.hpp"

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rl::ctrl {

using sim::Mat;
using sim::ModelPtr;
using VecRef = Eigen::Ref<Vec>;

// What the controller sees at step k (all measured or reference quantities).
struct ControlInput {
  double t;
  const Vec& q;         // measured position
  const Vec& qd;        // velocity estimate
  const Vec& qdd;       // acceleration estimate (for time-delay estimation)
  const Vec& q_d;       // reference and its derivatives
  const Vec& qd_d;
  const Vec& qdd_d;
  const Vec& qddd_d;
  const Vec& tauPrev;   // torque applied during the previous period
  const Vec& contactForce;  // task-space contact force (empty if none)
  // Task-space reference x_d, ẋ_d, ẍ_d, x⃛_d of a preset whose reference is in
  // task space (nullptr otherwise; q_d… are then zero).
  const sim::ReferenceSample* task = nullptr;
};

// Which reference a controller tracks: joint positions q_d or the tool's
// task-space position x_d. The run loop pairs a controller only with presets
// of its space.
enum class ReferenceSpace : std::uint8_t { joint, task };

enum class ControlStatus : std::uint8_t { ok, non_finite, fault };

struct SignalSpec {
  std::string name;  // channel name, e.g. "s1", "khat2"
  std::string unit;
  std::string description;
  int joint = -1;    // 0-based joint of a per-joint signal, −1 otherwise
};

// Appends one signal per joint: `name`1..`name`dof, described as "`what`, joint i".
void addJointSignals(std::vector<SignalSpec>& out, int dof, std::string_view name, std::string_view unit,
                     std::string_view what);

struct ConditionResult {
  std::string id;         // short id, e.g. "c1_gt_sigma"
  std::string equation;   // thesis equation, e.g. "(2.15)"
  std::string statement;  // the condition in words/symbols
  bool holds = false;
  double margin = 0.0;    // > 0 holds, ≤ 0 fails; same unit as the statement
  std::string detail;     // the numbers it was evaluated with
};

// What every controller is built from.
struct ControllerContext {
  int dof = 0;
  double controlPeriod = 5e-4;  // Ts
  ModelPtr nominal;             // the controller's model (may differ from the plant)
  Vec torqueLimit;              // actuator limit per joint (+inf where none)
};

struct ControllerInfo {
  std::string id;          // registry id, e.g. "smc"
  std::string name;        // e.g. "Conventional sliding mode control"
  std::string equations;   // e.g. "(2.34), (2.80)"
  std::string law;         // control law in one or two lines
  std::vector<ParamSpec> params;
  // What compute() writes: joint torques, or servo goal positions.
  sim::CommandKind command = sim::CommandKind::torque;
  ReferenceSpace reference = ReferenceSpace::joint;
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual const ControllerInfo& info() const = 0;
  virtual int dof() const = 0;

  // Parameters. setParam takes values already validated and expanded to the
  // stored size; it is real-time safe and may be called between steps.
  virtual void setParam(int index, std::span<const double> values) noexcept = 0;
  virtual std::size_t getParam(int index, std::span<double> out) const noexcept = 0;
  ParamValues params() const;
  // Validates and applies a partial assignment. Not real-time (allocates).
  std::optional<ParamError> apply(const ParamValues& values);

  // Stability conditions of the thesis evaluated for the current parameters.
  virtual std::vector<ConditionResult> conditions() const = 0;
  // Internal signals reported every step (sliding variables, adaptive gains…).
  virtual std::vector<SignalSpec> signals() const = 0;

  // Sets the state to its initial value from the first input.
  virtual void reset(const ControlInput& in) = 0;
  // τ for this period; writes signals().size() values into `signals`.
  virtual ControlStatus compute(const ControlInput& in, VecRef tau, std::span<double> signals) noexcept = 0;
};

// Base for controllers with a Params struct P (bound by a static table) and a
// State struct S. Provides the parameter plumbing.
template <class P, class S>
class ControllerBase : public Controller {
 public:
  using Params = P;
  using State = S;

  ControllerBase(const ControllerContext& ctx, const std::vector<ParamField<P>>& table, const ControllerInfo& info)
      : ctx_(ctx), table_(table), info_(info), params_(defaultsOf(table, ctx.dof)) {}

  const ControllerInfo& info() const override { return info_; }
  int dof() const override { return ctx_.dof; }
  void setParam(int index, std::span<const double> values) noexcept override {
    writeField(table_, params_, index, values);
  }
  std::size_t getParam(int index, std::span<double> out) const noexcept override {
    return readField(table_, params_, index, out);
  }
  const P& parameters() const { return params_; }
  const S& state() const { return state_; }
  void restore(const S& snapshot) { state_ = snapshot; }

 protected:
  ControllerContext ctx_;
  const std::vector<ParamField<P>>& table_;
  const ControllerInfo& info_;
  P params_;
  S state_;
};

// Regularised sign: exact sign when D = 0, s/(|s| + D) otherwise (SPEC 3).
inline double smoothSign(double s, double D) noexcept {
  if (D > 0) return s / (std::abs(s) + D);
  return (s > 0) - (s < 0);
}

inline bool allFinite(const VecRef& v) noexcept { return v.allFinite(); }

}  // namespace rl::ctrl
