// The JSON forms of an exercise: the catalogue entry and the page's whole exercise.
#include "robustlab/exercises/exercise.hpp"

#include "parse_task.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/exercises/solve.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/lab/run.hpp"

namespace rl::exercises {

using nlohmann::json;

namespace {

json taskSummary(const Task& t) {
  return {{"id", t.id}, {"title", t.title}, {"backend", t.backend}, {"max_points", t.maxPoints()}};
}

json solutionJson(const Solution& s) {
  return {{"controller", s.controller}, {"params", s.params}, {"answers", s.answers}, {"why", s.why}};
}

json criterionJson(const Criterion& c) {
  json j = {{"name", c.name}, {"kind", toString(c.kind)}, {"points", c.points}};
  return j;
}

json questionJson(const Question& q) {
  json j = {{"id", q.id}, {"text", q.text}, {"kind", toString(q.kind)}, {"points", q.points}};
  if (!q.unit.empty()) j["unit"] = q.unit;
  if (q.kind == Question::Kind::choice) j["choices"] = q.choices;
  return j;
}

// Per controller: every parameter with the value a run starts with, and whether the student may set it.
json controllerForms(const Exercise& e, const lab::ScenarioLibrary& lib) {
  json out = json::object();
  const lab::Scenario& preset = lib.get(e.scenario);
  for (const auto& cid : e.controllers) {
    lab::RunOptions opt;
    opt.controller = cid;
    if (auto it = e.locked.find(cid); it != e.locked.end()) opt.params = it->second;
    const auto ex = lab::buildExperiment(preset, opt);
    const json start = ex.controller->params();
    const auto editable = e.editable.find(cid);
    json params = json::array();
    for (const auto& spec : ex.controller->info().params) {
      json p = lab::paramSpecJson(spec);
      p["value"] = start.contains(spec.name) ? start.at(spec.name) : json();
      const bool free = editable != e.editable.end() && editable->second.count(spec.name);
      p["editable"] = free;
      if (free) p["range"] = {editable->second.at(spec.name).min, editable->second.at(spec.name).max};
      params.push_back(p);
    }
    const auto* entry = ctrl::findController(cid);
    out[cid] = {{"id", cid}, {"name", entry->info.name}, {"equations", entry->info.equations}, {"params", params}};
  }
  return out;
}

}  // namespace

json exerciseSummary(const Exercise& e) {
  json tasks = json::array();
  for (const auto& t : e.tasks) tasks.push_back(taskSummary(t));
  return {{"id", e.id},
          {"title", e.title},
          {"course", e.course},
          {"order", e.order},
          {"summary", e.summary},
          {"goals", e.goals},
          {"scenario", e.scenario},
          {"controllers", e.controllers},
          {"deadline", e.deadline.empty() ? json() : json(e.deadline)},
          {"submissions", e.submissions},
          {"max_points", e.maxPoints()},
          {"hash", e.hash},
          {"tasks", tasks}};
}

json exerciseJson(const Exercise& e, const lab::ScenarioLibrary& lib, bool withSolutions) {
  json j = exerciseSummary(e);
  j["instructions"] = e.instructions;
  j["controllers_detail"] = controllerForms(e, lib);
  const lab::Scenario& preset = lib.get(e.scenario);
  j["preset"] = lab::scenarioSummary(preset);
  json tasks = json::array();
  for (const auto& t : e.tasks) {
    json tj = taskSummary(t);
    tj["instructions"] = t.instructions;
    tj["simulation_allowed"] = t.simulationAllowed;
    tj["plant"] = t.plantText;
    tj["duration"] = t.duration;
    tj["controllers"] = t.controllers;
    tj["needs_run"] = t.needsRun();
    json cs = json::array(), qs = json::array();
    for (const auto& c : t.criteria) cs.push_back(criterionJson(c));
    for (const auto& q : t.questions) qs.push_back(questionJson(q));
    tj["criteria"] = cs;
    tj["questions"] = qs;
    if (withSolutions) {
      if (t.reference) tj["reference"] = solutionJson(*t.reference);
      if (t.wrong) tj["wrong"] = solutionJson(*t.wrong);
    }
    tasks.push_back(tj);
  }
  j["tasks"] = tasks;
  return j;
}

}  // namespace rl::exercises
