// The run loop: plant, sensing, reference and controller at a fixed control
// period, recording every sample, with thread-safe stop and live parameter
// changes applied at the next control step.
//
// Deterministic for a given seed. The step itself (Run::step) does not
// allocate, lock, throw or block; problems end the run with a status:
//   completed — the duration elapsed;
//   stopped   — requestStop() was called;
//   diverged  — non-finite state or command, or a state beyond the scenario bound;
//   failed    — the plant or the controller reported a fault.
// Two more statuses are given by the server, which knows what the loop does
// not: degraded (a hardware run whose commands saturated for most of it, or
// that overran its period too often) and estopped (an emergency stop).
#pragma once

#include "robustlab/controllers/controller.hpp"
#include "robustlab/lab/recorder.hpp"
#include "robustlab/lab/scenario.hpp"
#include "robustlab/sim/plant.hpp"
#include "robustlab/sim/reference.hpp"
#include "robustlab/sim/sensing.hpp"
#include "robustlab/sim/task_space.hpp"

#include <array>
#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace rl::lab {

enum class RunStatus : std::uint8_t { running, completed, stopped, diverged, failed, aborted, degraded, estopped };
const char* toString(RunStatus s);
// Every status name, in enum order (API filters, database, dashboard badges).
const std::vector<std::string>& runStatusNames();

inline constexpr int kMaxDof = 8;

// What a run event is: a gain change applied by the loop, plain news from
// the plant, or a safety event of the plant (hardware: saturation, overrun,
// fault, hold, emergency stop).
enum class EventKind : std::uint8_t { gain, plant, safety };
const char* toString(EventKind k);

// One run event. Gain changes: time, parameter index, old and new values.
// Plant and safety events: time, the plant's event (static texts).
struct ParamEvent {
  double t = 0;
  EventKind kind = EventKind::gain;
  int paramIndex = -1;
  int count = 0;
  std::array<double, kMaxDof> oldValues{};
  std::array<double, kMaxDof> newValues{};
  sim::PlantEvent plant;  // kind plant / safety
  bool scheduled = false;  // a gain change the request scheduled (RunOptions::gainChanges), not a live one
};
using RunEvent = ParamEvent;

// A gain change at a given time of the run, as if made live (PATCH …/params):
// "Run again" repeats a run's gain changes with it. It applies at the start of
// the first control step at or after t, where a live change posted before that
// step would have applied, so a repeated run is the same run.
struct GainChangeRequest {
  double t = 0;                // s, in [0, duration)
  std::string name;            // a tunable parameter of the controller
  std::vector<double> value;   // one value, or one per joint
};

struct RunOptions {
  std::optional<double> duration;   // default: the scenario's
  std::optional<std::uint64_t> seed;  // default: the scenario's
  ctrl::ParamValues params;           // over the scenario's gains for this controller
  std::string controller;             // default: the scenario's first
  // The preset entry whose gains to start from (ComparedController::variant);
  // default: the first entry of `controller`. Its controller must be `controller` when both are given.
  std::string variant;
  // Run on the controller's nominal model: no parameter changes, friction,
  // disturbances or sensor noise (conformance and robustness tests, and users
  // who want the ideal case).
  bool idealPlant = false;
  // Gain changes at given times, in any order (at most kMaxGainChanges).
  std::vector<GainChangeRequest> gainChanges;
};

inline constexpr std::size_t kMaxGainChanges = 1000;

// A validated gain change of the request, at its control step.
struct ScheduledChange {
  long long step = 0;
  int index = -1;  // the parameter's index in the controller's specs
  int count = 0;   // values, expanded to the stored size
  std::array<double, kMaxDof> values{};
};

// Everything a run is made of. Built by buildExperiment() from a scenario.
struct Experiment {
  const Scenario* scenario = nullptr;
  std::string controllerId;
  std::string variant;  // the preset entry the gains came from ("" if none)
  std::unique_ptr<sim::Plant> plant;
  std::unique_ptr<sim::Sensor> sensor;
  // Joint-space presets: q_d per joint. Task-space presets: nullptr, and
  // taskReference is x_d per axis with `kinematics` (the plant model's tool
  // kinematics) giving the recorded x = x(q) from the measured q.
  std::unique_ptr<sim::JointSpaceReference> reference;
  std::unique_ptr<sim::JointSpaceReference> taskReference;
  sim::ModelPtr kinematicsModel;
  const sim::TaskSpaceModel* kinematics = nullptr;
  std::unique_ptr<ctrl::Controller> controller;
  sim::Vec q0, qd0;
  double duration = 0;
  std::uint64_t seed = 1;
  double stateBound = 1e6;
  std::vector<ScheduledChange> schedule;  // the request's gain changes, in step order
  // What the run changed of the request and why (a duration rounded to whole
  // control periods); printed by labctl as "note:" lines, in the run JSON as "notes".
  std::vector<std::string> notes;
};

// Throws ScenarioError (unknown controller, bad parameter, …).
Experiment buildExperiment(const Scenario& scenario, const RunOptions& options);

// The channel layout of a run.
//  Joint-space reference: t, per joint (q, qd, e, tau), the controller's
//  signals, then per joint q_true, dq, dq_true, dqd (q̇_d).
//  Task-space reference: t, per joint (q, tau), per axis (x, xd, ex, f: tool
//  position, x_d, e_x = x − x_d in m, contact force in N; groups "x", "x_d",
//  "e_x", "force", joint = the axis index), the signals, then per joint
//  q_true, dq, dq_true.
std::vector<Channel> channelLayout(const Experiment& e);

struct RunEnd {
  RunStatus status = RunStatus::running;
  double t = 0;         // time at which the run ended
  const char* cause = "";  // why (static text: ending a run never allocates)
  long long steps = 0;
};

class Run {
 public:
  explicit Run(Experiment experiment);
  Run(const Run&) = delete;
  Run& operator=(const Run&) = delete;

  // One control period; returns false once the run has ended.
  bool step() noexcept;
  // Steps until the end (fast mode).
  const RunEnd& runToEnd() noexcept;
  // Allocates the recorder's next chunk when the loop nears the end of the
  // current one; for the thread that paces step(), between steps.
  bool reserveAhead() noexcept { return recorder_.reserveAhead(); }

  // Thread-safe controls.
  void requestStop() noexcept { stopRequested_.store(true, std::memory_order_release); }
  bool stopRequested() const noexcept { return stopRequested_.load(std::memory_order_acquire); }
  // Queues a validated change (values expanded to the stored size). Returns
  // false when the queue is full. Applied at the start of the next step.
  bool postParamChange(int paramIndex, std::span<const double> values);

  RunStatus status() const noexcept { return status_.load(std::memory_order_acquire); }
  const RunEnd& end() const { return end_; }  // valid once status() != running
  const Recorder& recorder() const { return recorder_; }
  const Experiment& experiment() const { return exp_; }
  double time() const noexcept { return time_.load(std::memory_order_acquire); }
  long long totalSteps() const { return totalSteps_; }

  // Events so far (gain changes and the plant's events, in the order the loop
  // saw them); events below eventCount() are complete.
  std::size_t eventCount() const noexcept { return eventsPublished_.load(std::memory_order_acquire); }
  const ParamEvent& event(std::size_t i) const { return events_[i]; }
  // Collects the plant's pending events (the loop does it after every step;
  // call it once the loop has ended for what the plant reported since).
  // Not concurrent with step().
  void drainPlantEvents() noexcept;

 private:
  void finish(RunStatus s, const char* cause) noexcept;
  void record() noexcept;
  void applyPendingChanges() noexcept;
  void applyScheduledChanges() noexcept;
  void applyChange(int index, int count, const std::array<double, kMaxDof>& values, bool scheduled) noexcept;

  Experiment exp_;
  Recorder recorder_;
  int n_;
  double Ts_;
  long long totalSteps_;
  long long k_ = 0;
  bool started_ = false;
  sim::Measurement meas_;
  sim::ReferenceSample ref_, taskRef_;
  bool task_ = false;
  std::vector<std::size_t> tauColumn_;  // channel of tau_i
  sim::Vec tau_, tauPrev_, e_, empty_;
  std::vector<double> signals_;
  std::atomic<bool> stopRequested_{false};
  std::atomic<RunStatus> status_{RunStatus::running};
  std::atomic<double> time_{0.0};
  RunEnd end_;

  // Pending changes: multi-producer (mutex, never taken by the loop except
  // through try_lock), single consumer.
  struct Pending {
    int index;
    int count;
    std::array<double, kMaxDof> values;
  };
  std::mutex pendingMutex_;
  std::array<Pending, 64> pending_{};
  std::size_t pendingCount_ = 0;
  std::atomic<bool> hasPending_{false};  // set with the mutex held; read without it

  std::size_t nextScheduled_ = 0;   // the next of exp_.schedule to apply
  std::vector<ParamEvent> events_;  // preallocated
  std::atomic<std::size_t> eventsPublished_{0};
  std::array<sim::PlantEvent, 32> plantEvents_{};
};

// Metrics of a finished (or partial) run, per joint. For a task-space run the
// joints carry the control-effort metrics only (their error metrics are null
// with the reason); taskMetrics() gives the error metrics per axis (m) with
// the contact force as the axis's effort (N).
std::vector<JointMetrics> runMetrics(const Run& run);
std::vector<JointMetrics> taskMetrics(const Run& run);

// JSON of one event: gain {t, kind: "gain", name, old, new}; plant/safety
// {t, kind, type, joint, value, limit, duration?, detail?}.
nlohmann::json eventJson(const ParamEvent& ev, const std::vector<ctrl::ParamSpec>& specs);

// JSON of one run as printed by `labctl run --json` and served by the API:
// "joints": [{name, unit, effort_unit, metrics, reasons}], and for task-space
// runs "axes" of the same form (unit "m", effort_unit "N").
nlohmann::json runJson(const Run& run, const std::vector<JointMetrics>& metrics);

}  // namespace rl::lab
