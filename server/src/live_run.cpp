// A live run (LiveRun), the plant it borrows, the JSON of stored runs and the
// memory budget: the data of runs, apart from the manager that starts and
// stores them (run_manager.cpp, run_writer.cpp).
#include "robustlab/server/run_manager.hpp"

namespace rl::server {

using nlohmann::json;

BorrowedPlant::BorrowedPlant(std::unique_ptr<sim::Plant> plant, bool deferReset)
    : plant_(std::move(plant)),
      deferReset_(deferReset),
      dof_(plant_->dof()),
      names_(plant_->jointNames()),
      Ts_(plant_->controlPeriod()),
      measures_(plant_->measuresItself()),
      q_(sim::Vec::Zero(dof_)),
      qd_(sim::Vec::Zero(dof_)),
      tau_(sim::Vec::Zero(dof_)),
      limit_(plant_->torqueLimit()) {}

void BorrowedPlant::release() {
  if (!plant_) return;
  t_ = plant_->time();
  q_ = plant_->q();
  qd_ = plant_->qd();
  tau_ = plant_->appliedTorque();
  force_ = plant_->contactForce();
  plant_.reset();
}

void BorrowedPlant::reset(sim::CVecRef q0, sim::CVecRef qd0) {
  if (plant_ && !deferReset_) plant_->reset(q0, qd0);
}

sim::PlantStepResult BorrowedPlant::step(sim::CVecRef tau) noexcept {
  if (!plant_) return {sim::PlantStatus::fault, "the plant was released"};
  return plant_->step(tau);
}

json summaryJson(const db::RunRecord& r) {
  json j = {{"id", r.id},
          {"backend", r.backend},
          {"ideal", r.ideal},
          {"variant", r.variant},
          {"scenario", r.scenario},
          {"controller", r.controller},
          {"status", r.status},
          {"mode", r.mode},
          {"speed", r.speed},
          {"seed", r.seed},
          {"duration", r.duration},
          {"Ts", r.Ts},
          {"created_at", r.createdAt},
          {"ended_at", r.endedAt.empty() ? json() : json(r.endedAt)},
          {"t", r.tEnd},
          {"steps", r.steps},
          {"samples", r.rows},
          {"owner", r.owner.empty() ? json() : json(r.owner)},
          {"class", r.className.empty() ? json() : json(r.className)},
          {"shared", r.shared}};
  // Running: what it does before its loop starts ("moving_to_start"), else "running".
  if (r.status == "running") j["phase"] = r.phase.empty() ? "running" : r.phase;
  return j;
}

json storedMetrics(const json& doc) {
  // One entry per joint, then (task-space runs) per axis; each names its space and units.
  json m = doc.at("joints");
  for (const auto& axis : doc.value("axes", json::array())) m.push_back(axis);
  return m;
}

json detailJson(const db::RunRecord& r) {
  json j = summaryJson(r);
  j["params"] = r.params;
  j["events"] = r.events;
  j["metrics"] = r.metrics;
  j["conditions"] = r.conditions;
  j["end"] = r.status == "running" ? json() : json{{"status", r.status}, {"t", r.tEnd}, {"cause", r.cause}};
  j["channels"] = r.channels;
  j["joints"] = r.joints;
  j["hardware"] = r.hardware;  // runs on the arm: saturation per joint, overruns (null otherwise)
  return j;
}

json LiveRun::eventJson(std::size_t i) const {
  if (!run) return meta.events.at(i);
  return lab::eventJson(run->event(i), run->experiment().controller->info().params);
}

std::string LiveRun::estoppedBy() const {
  std::lock_guard lock(estopMutex_);
  return estopBy_;
}

double LiveRun::eventTime(std::size_t i) const {
  return run ? run->event(i).t : meta.events.at(i).value("t", 0.0);
}

db::RunRecord LiveRun::final() const {
  db::RunRecord r = final_;
  if (storeFailed()) {
    std::lock_guard lock(storeMutex_);
    r.cause = "the run ended (" + final_.status + ": " + final_.cause + ") but storing it failed: " + storeError_ +
              "; its samples are kept in memory until labd stops: download them (export.csv) or store again "
              "(POST /api/runs/" + std::to_string(final_.id) + "/store)";
    r.status = "failed";
  }
  return r;
}

db::RunRecord LiveRun::snapshot(bool details) const {
  if (ended()) {
    db::RunRecord r = final();
    if (!details) r.events = json::array();
    return r;
  }
  db::RunRecord r = meta;
  r.status = "running";
  r.phase = phase();
  const auto rows = recorder().published();
  r.rows = static_cast<long long>(rows);
  r.steps = rows ? static_cast<long long>(rows - 1) : 0;
  r.tEnd = rows ? recorder().at(rows - 1, 0) : 0.0;
  if (details)
    for (std::size_t i = 0; i < eventCount(); ++i) r.events.push_back(eventJson(i));
  return r;
}

json LiveRun::currentParams() const {
  json p = meta.params;
  const std::size_t n = ended() ? final_.events.size() : eventCount();
  for (std::size_t i = 0; i < n; ++i) {
    const json e = ended() ? final_.events.at(i) : eventJson(i);
    if (e.value("kind", "gain") != "gain") continue;  // plant and safety events change no gain
    p[e.at("name").get<std::string>()] = e.at("new");
  }
  return p;
}

void LiveRun::stop() {
  if (run) run->requestStop();
  {
    std::lock_guard lock(wakeMutex_);
    wake_ = true;
  }
  wakeCv_.notify_all();
}

bool MemoryBudget::tryReserve(std::size_t bytes) {
  std::size_t used = used_.load();
  do {
    if (used + bytes > limit_) return false;
  } while (!used_.compare_exchange_weak(used, used + bytes));
  return true;
}

void LiveRun::join() {
  std::lock_guard lock(threadMutex_);
  if (thread_.joinable()) thread_.join();
}

}  // namespace rl::server
