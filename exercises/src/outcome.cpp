// What a run did, as the grader sees it: from a finished lab::Run or a stored run.
#include "robustlab/db/database.hpp"
#include "robustlab/exercises/grading.hpp"
#include "robustlab/lab/run.hpp"

namespace rl::exercises {

using nlohmann::json;

namespace {

// [{name, metrics: {metric: value}, reasons: {metric: why}}] per joint → {metric: [per joint]}.
void readJoints(RunOutcome& o, const json& joints) {
  o.metrics = json::object();
  o.reasons = json::object();
  if (!joints.is_array()) return;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const json& jm = joints[i];
    o.joints.push_back(jm.value("name", "joint " + std::to_string(i + 1)));
    const json m = jm.value("metrics", json::object());
    const json r = jm.value("reasons", json::object());
    for (const auto& [name, v] : m.items()) {
      o.metrics[name].push_back(v);
      o.reasons[name].push_back(r.contains(name) ? r.at(name) : json(""));
    }
  }
}

}  // namespace

RunOutcome outcomeOf(const lab::Run& run) {
  const json j = lab::runJson(run, lab::runMetrics(run));
  RunOutcome o;
  o.scenario = run.experiment().scenario ? run.experiment().scenario->id : "";
  o.controller = j.value("controller", "");
  o.status = j.value("status", "");
  o.cause = j.value("cause", "");
  o.tEnd = j.value("t_end", 0.0);
  o.duration = j.value("duration", 0.0);
  o.params = j.value("params", json::object());
  o.gainChanges = static_cast<int>(j.value("events", json::array()).size());
  o.conditions = j.value("conditions", json::array());
  readJoints(o, j.value("joints", json::array()));
  return o;
}

RunOutcome outcomeOf(const db::RunRecord& r, std::shared_ptr<const lab::Recorder> series) {
  RunOutcome o;
  o.runId = r.id;
  o.scenario = r.scenario;
  o.controller = r.controller;
  o.backend = r.backend;
  o.status = r.status;
  o.cause = r.cause;
  o.tEnd = r.tEnd;
  o.duration = r.duration;
  o.params = r.params.is_object() ? r.params : json::object();
  o.gainChanges = r.events.is_array() ? static_cast<int>(r.events.size()) : 0;
  o.conditions = r.conditions.is_array() ? r.conditions : json::array();
  readJoints(o, r.metrics);
  o.series = std::move(series);
  return o;
}

}  // namespace rl::exercises
