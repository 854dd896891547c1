#include "robustlab/lab/run.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/json_util.hpp"
#include "robustlab/lab/numbers.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/lab/plants.hpp"

#include <cmath>

namespace rl::lab {

using namespace json_util;

const char* toString(RunStatus s) {
  switch (s) {
    case RunStatus::running: return "running";
    case RunStatus::completed: return "completed";
    case RunStatus::stopped: return "stopped";
    case RunStatus::diverged: return "diverged";
    case RunStatus::failed: return "failed";
    case RunStatus::aborted: return "aborted";
    case RunStatus::degraded: return "degraded";
    case RunStatus::estopped: return "estopped";
  }
  return "unknown";
}

const std::vector<std::string>& runStatusNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (int i = 0; i <= static_cast<int>(RunStatus::estopped); ++i) v.emplace_back(toString(static_cast<RunStatus>(i)));
    return v;
  }();
  return names;
}

const char* toString(EventKind k) {
  switch (k) {
    case EventKind::gain: return "gain";
    case EventKind::plant: return "plant";
    case EventKind::safety: return "safety";
  }
  return "gain";
}

namespace {
long long stepsFor(const Experiment& e) {
  return static_cast<long long>(std::llround(e.duration / e.plant->controlPeriod()));
}
}  // namespace

Run::Run(Experiment experiment)
    : exp_(std::move(experiment)),
      recorder_(channelLayout(exp_), static_cast<std::size_t>(stepsFor(exp_) + 1)),
      n_(exp_.plant->dof()),
      Ts_(exp_.plant->controlPeriod()),
      totalSteps_(stepsFor(exp_)),
      ref_(n_),
      taskRef_(exp_.taskReference ? exp_.taskReference->dof() : 0),
      task_(exp_.taskReference != nullptr) {
  for (int i = 0; i < n_; ++i) tauColumn_.push_back(static_cast<std::size_t>(recorder_.channelIndex(sim::indexedName("tau", i + 1))));
  meas_.q = meas_.qd = meas_.qdd = sim::Vec::Zero(n_);
  tau_ = tauPrev_ = e_ = sim::Vec::Zero(n_);
  signals_.assign(exp_.controller->signals().size(), 0.0);
  events_.resize(4096);
  exp_.plant->reset(exp_.q0, exp_.qd0);
  exp_.sensor->reset(exp_.q0, exp_.qd0);
}

bool Run::postParamChange(int paramIndex, std::span<const double> values) {
  if (values.size() > static_cast<std::size_t>(kMaxDof)) return false;
  std::lock_guard<std::mutex> lock(pendingMutex_);
  if (pendingCount_ >= pending_.size()) return false;
  Pending& p = pending_[pendingCount_++];
  hasPending_.store(true, std::memory_order_release);
  p.index = paramIndex;
  p.count = static_cast<int>(values.size());
  std::copy(values.begin(), values.end(), p.values.begin());
  return true;
}

void Run::applyChange(int index, int count, const std::array<double, kMaxDof>& values, bool scheduled) noexcept {
  const std::size_t slot = eventsPublished_.load(std::memory_order_relaxed);
  ParamEvent* ev = slot < events_.size() ? &events_[slot] : nullptr;
  std::array<double, kMaxDof> old{};
  const auto nOld = exp_.controller->getParam(index, old);
  exp_.controller->setParam(index, std::span<const double>(values.data(), static_cast<std::size_t>(count)));
  if (ev) {
    ev->t = static_cast<double>(k_) * Ts_;
    ev->kind = EventKind::gain;
    ev->paramIndex = index;
    ev->count = static_cast<int>(std::max<std::size_t>(nOld, static_cast<std::size_t>(count)));
    ev->oldValues = old;
    ev->newValues = values;
    ev->scheduled = scheduled;
    eventsPublished_.store(slot + 1, std::memory_order_release);
  }
}

void Run::applyPendingChanges() noexcept {
  // try_lock: the loop never waits on a producer; a busy queue is seen next step.
  std::unique_lock<std::mutex> lock(pendingMutex_, std::try_to_lock);
  if (!lock.owns_lock() || pendingCount_ == 0) return;
  for (std::size_t i = 0; i < pendingCount_; ++i) applyChange(pending_[i].index, pending_[i].count, pending_[i].values, false);
  pendingCount_ = 0;
  hasPending_.store(false, std::memory_order_relaxed);
}

void Run::applyScheduledChanges() noexcept {
  const auto& s = exp_.schedule;
  for (; nextScheduled_ < s.size() && s[nextScheduled_].step <= k_; ++nextScheduled_)
    applyChange(s[nextScheduled_].index, s[nextScheduled_].count, s[nextScheduled_].values, true);
}

void Run::drainPlantEvents() noexcept {
  for (;;) {
    const std::size_t n = exp_.plant->pollEvents(plantEvents_);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t slot = eventsPublished_.load(std::memory_order_relaxed);
      if (slot >= events_.size()) return;  // full: the rest is dropped (4096 per run)
      ParamEvent& ev = events_[slot];
      ev.t = plantEvents_[i].t;
      ev.kind = plantEvents_[i].safety ? EventKind::safety : EventKind::plant;
      ev.paramIndex = -1;
      ev.count = 0;
      ev.scheduled = false;
      ev.plant = plantEvents_[i];
      eventsPublished_.store(slot + 1, std::memory_order_release);
    }
    if (n < plantEvents_.size()) return;
  }
}

void Run::finish(RunStatus s, const char* cause) noexcept {
  end_.status = s;
  end_.t = static_cast<double>(k_) * Ts_;
  end_.cause = cause;
  end_.steps = k_;
  status_.store(s, std::memory_order_release);
}

bool Run::step() noexcept {
  if (status() != RunStatus::running) return false;
  if (stopRequested_.load(std::memory_order_acquire)) {
    finish(RunStatus::stopped, "stopped on request");
    return false;
  }
  // An atomic flag first: the common step (nothing posted) takes no lock.
  if (hasPending_.load(std::memory_order_acquire)) applyPendingChanges();
  if (nextScheduled_ < exp_.schedule.size() && exp_.schedule[nextScheduled_].step <= k_) applyScheduledChanges();
  const double t = static_cast<double>(k_) * Ts_;
  auto& plant = *exp_.plant;
  if (plant.measuresItself()) exp_.sensor->measureReading(plant.q(), plant.qd(), meas_);
  else exp_.sensor->measure(plant.q(), plant.qd(), meas_);
  if (task_) exp_.taskReference->evaluate(t, taskRef_);
  else exp_.reference->evaluate(t, ref_);
  const sim::Vec& force = plant.contactForce();
  const ctrl::ControlInput in{t, meas_.q, meas_.qd, meas_.qdd, ref_.q, ref_.qd, ref_.qdd, ref_.qddd, tauPrev_,
                              force, task_ ? &taskRef_ : nullptr};
  if (!started_) {
    exp_.controller->reset(in);
    started_ = true;
  }
  const auto cs = exp_.controller->compute(in, tau_, signals_);

  // Record the sample of time t (torque filled after the plant applied it).
  std::span<double> row = recorder_.beginRow();
  if (row.empty()) {
    // Only when memory for the next samples could not be had (reserveAhead, between steps).
    finish(RunStatus::failed, "no memory reserved to record the samples (out of memory)");
    return false;
  }
  std::size_t c = 0;
  row[c++] = t;
  for (int i = 0; i < n_; ++i) {
    row[c++] = meas_.q[i];
    if (!task_) {
      row[c++] = ref_.q[i];
      row[c++] = meas_.q[i] - ref_.q[i];
    }
    row[c++] = 0.0;  // tau, below
  }
  if (task_) {
    // The tool position from the measured q (what the controller sees), x_d, e_x and the contact force.
    Eigen::Vector3d x;
    exp_.kinematics->toolPosition(meas_.q, x);
    for (int a = 0; a < taskRef_.q.size(); ++a) {
      row[c++] = x[a];
      row[c++] = taskRef_.q[a];
      row[c++] = x[a] - taskRef_.q[a];
      row[c++] = a < force.size() ? force[a] : 0.0;
    }
  }
  for (double v : signals_) row[c++] = v;
  for (int i = 0; i < n_; ++i) {
    row[c++] = plant.q()[i];
    row[c++] = meas_.qd[i];
    row[c++] = plant.qd()[i];
    if (!task_) row[c++] = ref_.qd[i];
  }
  auto fillTorque = [&](const sim::Vec& tau) {
    for (int i = 0; i < n_; ++i) row[tauColumn_[static_cast<std::size_t>(i)]] = tau[i];
  };

  if (cs != ctrl::ControlStatus::ok || !tau_.allFinite()) {
    fillTorque(tau_);
    recorder_.commitRow();
    finish(cs == ctrl::ControlStatus::fault ? RunStatus::failed : RunStatus::diverged,
           cs == ctrl::ControlStatus::fault ? "controller fault" : "non-finite command from the controller");
    return false;
  }
  if (k_ >= totalSteps_) {
    // Last sample at t = duration: recorded, not applied.
    for (int i = 0; i < n_; ++i) {
      const double lim = plant.torqueLimit()[i];
      tauPrev_[i] = std::clamp(tau_[i], -lim, lim);
    }
    fillTorque(tauPrev_);
    recorder_.commitRow();
    time_.store(t, std::memory_order_release);
    finish(RunStatus::completed, "duration reached");
    return false;
  }
  const auto ps = plant.step(tau_);
  drainPlantEvents();
  tauPrev_ = plant.appliedTorque();
  fillTorque(tauPrev_);
  recorder_.commitRow();
  time_.store(t, std::memory_order_release);
  if (ps.status != sim::PlantStatus::ok) {
    ++k_;  // the bad state is the one at t + Ts
    finish(ps.status == sim::PlantStatus::diverged ? RunStatus::diverged : RunStatus::failed, ps.cause);
    return false;
  }
  if (plant.q().cwiseAbs().maxCoeff() > exp_.stateBound || plant.qd().cwiseAbs().maxCoeff() > exp_.stateBound) {
    ++k_;
    finish(RunStatus::diverged, "state beyond the scenario bound");
    return false;
  }
  ++k_;
  return true;
}

const RunEnd& Run::runToEnd() noexcept {
  recorder_.reserveAhead();
  while (step())
    if ((k_ & 1023) == 0) recorder_.reserveAhead();
  return end_;
}

namespace {
// A channel of the run read in place; no rows for a channel the run does not have.
RecordedColumn channel(const Recorder& rec, const std::string& name, std::size_t rows) {
  const int c = rec.channelIndex(name);
  return c < 0 ? RecordedColumn{&rec, 0, 0} : RecordedColumn{&rec, static_cast<std::size_t>(c), rows};
}
}  // namespace

std::vector<JointMetrics> runMetrics(const Run& run) {
  const auto& rec = run.recorder();
  const auto& e = run.experiment();
  std::vector<JointMetrics> out;
  const std::size_t rows = rec.published();
  const RecordedColumn t{&rec, 0, rows};
  const MetricsConfig cfg = e.scenario ? e.scenario->metrics : MetricsConfig{};
  for (int i = 0; i < e.plant->dof(); ++i) {
    RecordedMetricInput in;
    in.t = t;
    in.u = channel(rec, sim::indexedName("tau", i + 1), rows);
    if (!e.reference) {
      // Task-space run: the joints have no reference; only the effort metrics are defined.
      const RecordedColumn zero{nullptr, 0, rows};
      MetricsConfig tracking = cfg;
      tracking.task = TaskKind::tracking;
      in.y = zero;
      in.ref = zero;
      JointMetrics m = computeMetrics(in, tracking);
      for (Metric* p : errorMetrics(m)) *p = Metric::none("task-space reference: the errors are per axis (x, y, z)");
      out.push_back(m);
      continue;
    }
    in.ref = channel(rec, sim::indexedName("qd", i + 1), rows);
    if (cfg.task == TaskKind::step) {
      in.y = channel(rec, sim::indexedName("q", i + 1), rows);
      const auto steps = e.reference->joints()[static_cast<std::size_t>(i)].stepTimes();
      in.stepTime = steps.empty() ? 0.0 : *std::max_element(steps.begin(), steps.end());
    } else {
      in.y = channel(rec, sim::indexedName("e", i + 1), rows);
    }
    out.push_back(computeMetrics(in, cfg));
  }
  return out;
}

std::vector<JointMetrics> taskMetrics(const Run& run) {
  const auto& rec = run.recorder();
  const auto& e = run.experiment();
  std::vector<JointMetrics> out;
  if (!e.taskReference) return out;
  const std::size_t rows = rec.published();
  MetricsConfig cfg = e.scenario ? e.scenario->metrics : MetricsConfig{};
  // Step tasks are defined on joint outputs against a final value; per axis the error e_x is what is measured.
  cfg.task = TaskKind::tracking;
  for (int a = 0; a < e.taskReference->dof(); ++a) {
    const auto ex = channel(rec, sim::indexedName("ex", a + 1), rows);
    RecordedMetricInput in;
    in.t = RecordedColumn{&rec, 0, rows};
    in.y = ex;
    in.ref = ex;  // unused by tracking tasks
    in.u = channel(rec, sim::indexedName("f", a + 1), rows);  // the axis's "effort" is the contact force
    out.push_back(computeMetrics(in, cfg));
  }
  return out;
}

json eventJson(const ParamEvent& ev, const std::vector<ctrl::ParamSpec>& specs) {
  if (ev.kind == EventKind::gain) {
    const auto idx = static_cast<std::size_t>(ev.paramIndex);
    json j = {{"t", ev.t},
            {"kind", "gain"},
            {"name", idx < specs.size() ? specs[idx].name : std::string("?")},
            {"old", std::vector<double>(ev.oldValues.begin(), ev.oldValues.begin() + ev.count)},
            {"new", std::vector<double>(ev.newValues.begin(), ev.newValues.begin() + ev.count)}};
    if (ev.scheduled) j["scheduled"] = true;
    return j;
  }
  const auto& p = ev.plant;
  json j = {{"t", ev.t}, {"kind", toString(ev.kind)}, {"type", p.type}, {"name", p.type}, {"joint", p.joint},
            {"value", p.value}, {"limit", p.limit}};
  if (p.duration > 0 || std::string_view(p.type) == "saturation" || std::string_view(p.type) == "overrun")
    j["duration"] = p.duration;
  if (*p.detail) j["detail"] = p.detail;
  return j;
}

json runJson(const Run& run, const std::vector<JointMetrics>& metrics) {
  const auto& e = run.experiment();
  json joints = json::array();
  const auto names = e.scenario ? e.scenario->jointNames : e.plant->jointNames();
  for (std::size_t i = 0; i < metrics.size(); ++i) {
    const std::string unit = names[i] == "y" ? "m" : "rad", effort = names[i] == "y" ? "N" : "N·m";
    joints.push_back({{"name", names[i]},
                      {"space", "joint"},
                      {"unit", unit},
                      {"effort_unit", effort},
                      {"metrics", toJson(metrics[i])},
                      {"reasons", reasonsJson(metrics[i])}});
  }
  json axes = json::array();
  if (e.taskReference) {
    const auto am = taskMetrics(run);
    for (std::size_t a = 0; a < am.size(); ++a)
      axes.push_back({{"name", e.scenario->axisNames[a]},
                      {"space", "task"},
                      {"unit", "m"},
                      {"effort_unit", "N"},
                      {"metrics", toJson(am[a])},
                      {"reasons", reasonsJson(am[a])}});
  }
  const json conds = conditionsJson(e.controller->conditions());
  json events = json::array();
  const auto& specs = e.controller->info().params;
  for (std::size_t i = 0; i < run.eventCount(); ++i) events.push_back(eventJson(run.event(i), specs));
  const auto& end = run.end();
  json j = {{"controller", e.controllerId},
            {"variant", e.variant},
            {"status", toString(run.status())},
            {"t_end", end.t},
            {"cause", std::string(end.cause)},
            {"seed", e.seed},
            {"duration", e.duration},
            {"notes", e.notes},
            {"params", e.controller->params()},
            {"conditions", conds},
            {"events", events},
            {"reference_space", e.taskReference ? "task" : "joint"},
            {"joints", joints}};
  if (e.taskReference) j["axes"] = axes;
  return j;
}

}  // namespace rl::lab
