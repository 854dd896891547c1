// Running tasks and their solutions (robustlab/exercises/solve.hpp).
#include "robustlab/exercises/solve.hpp"

#include "json_read.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/studies/design.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace rl::exercises {

using nlohmann::json;
using namespace detail;

lab::Scenario taskScenario(const Task& task, const lab::Scenario& preset) {
  if (task.plant.empty()) return preset;
  try {
    return studies::applyPlant(preset, task.plant, task.plantValues);
  } catch (const lab::ScenarioError& e) {
    throw ExerciseError("task '" + task.id + "': " + e.what(), e.allowed());
  }
}

namespace {

std::vector<std::string> editableNames(const Exercise& ex, const std::string& controller) {
  std::vector<std::string> out;
  if (auto it = ex.editable.find(controller); it != ex.editable.end())
    for (const auto& [name, r] : it->second) out.push_back(name);
  return out;
}

std::string rangeText(const ParamRange& r) { return "[" + num(r.min) + ", " + num(r.max) + "]"; }

}  // namespace

lab::RunOptions taskRunOptions(const Exercise& ex, const Task& task, const std::string& controller,
                               const ctrl::ParamValues& params) {
  if (std::find(task.controllers.begin(), task.controllers.end(), controller) == task.controllers.end())
    throw ExerciseError("controller '" + controller + "' is not allowed in task '" + task.id + "'; allowed: " +
                            join(task.controllers),
                        task.controllers);
  const auto* entry = ctrl::findController(controller);
  const auto names = editableNames(ex, controller);
  const auto editable = ex.editable.find(controller);
  for (const auto& [name, values] : params) {
    if (!ctrl::findSpec(entry->info.params, name)) {
      std::vector<std::string> all;
      for (const auto& p : entry->info.params) all.push_back(p.name);
      throw ExerciseError("'" + name + "' is not a parameter of " + controller + "; allowed: " + join(all), all);
    }
    if (editable == ex.editable.end() || !editable->second.count(name))
      throw ExerciseError("parameter '" + name + "' is locked in this exercise; you may set: " +
                              (names.empty() ? std::string("none") : join(names)),
                          names);
    const ParamRange& r = editable->second.at(name);
    for (double v : values)
      if (!std::isfinite(v) || v < r.min || v > r.max)
        throw ExerciseError(name + " = " + num(v) + " is outside the exercise's range; allowed: " + rangeText(r));
  }
  lab::RunOptions opt;
  opt.controller = controller;
  opt.duration = task.duration;
  if (auto it = ex.locked.find(controller); it != ex.locked.end()) opt.params = it->second;
  for (const auto& [name, values] : params) opt.params[name] = values;
  return opt;
}

std::vector<std::string> runProblems(const Exercise& ex, const Task& task, const lab::Scenario& preset,
                                     const RunOutcome& run) {
  std::vector<std::string> out;
  if (run.scenario != ex.scenario) out.push_back("it ran preset '" + run.scenario + "', the exercise uses '" + ex.scenario + "'");
  if (std::find(task.controllers.begin(), task.controllers.end(), run.controller) == task.controllers.end()) {
    out.push_back("it ran controller '" + run.controller + "'; the task allows " + join(task.controllers));
    return out;
  }
  if (std::abs(run.duration - task.duration) > 1e-9 * std::max(1.0, task.duration))
    out.push_back("it ran for " + num(run.duration) + " s; the task runs " + num(task.duration) + " s");
  if (run.gainChanges > 0)
    out.push_back("its gains changed during the run (" + std::to_string(run.gainChanges) +
                  " change" + (run.gainChanges > 1 ? "s" : "") + "); submit a run that keeps its gains from start to end");
  if (task.backend == "simulation" && run.backend != "sim") out.push_back("it ran on the " + run.backend + "; the task is a simulation");
  if (task.backend == "hardware" && run.backend != "hardware" && !task.simulationAllowed)
    out.push_back("it ran on the simulation; the task needs the arm");
  // Locked gains at their values; the others in range.
  lab::RunOptions opt = taskRunOptions(ex, task, run.controller, {});
  lab::Experiment e = lab::buildExperiment(preset, opt);
  const json expected = e.controller->params();
  const auto editable = ex.editable.find(run.controller);
  const auto& specs = ctrl::findController(run.controller)->info.params;
  // Both sides per joint (a per-joint gain stored as one value is that value on
  // every joint), then compared value by value.
  const auto perJoint = [&](const ctrl::ParamSpec* spec, const json& v) {
    std::vector<double> xs;
    for (const auto& x : v) xs.push_back(x.is_number() ? x.get<double>() : NAN);
    return spec ? ctrl::expand(*spec, preset.dof, xs) : xs;
  };
  for (const auto& [name, want] : expected.items()) {
    const json got = run.params.contains(name) ? run.params.at(name) : json();
    const bool free = editable != ex.editable.end() && editable->second.count(name);
    if (!got.is_array()) {
      out.push_back("its gain " + name + " is missing");
      continue;
    }
    const auto* spec = ctrl::findSpec(specs, name);
    const auto w = perJoint(spec, want);
    const auto g = perJoint(spec, got);
    if (g.size() != w.size()) {
      out.push_back("its gain " + name + " has " + std::to_string(got.size()) + " value" + (got.size() == 1 ? "" : "s") +
                    "; " + run.controller + " on this preset expects " + std::to_string(w.size()) + " value" +
                    (w.size() == 1 ? "" : "s"));
      continue;
    }
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (free) {
        const ParamRange& r = editable->second.at(name);
        if (!(g[i] >= r.min && g[i] <= r.max)) {
          out.push_back(name + " = " + num(g[i]) + " is outside the exercise's range " + rangeText(r));
          break;
        }
      } else if (!(std::abs(g[i] - w[i]) <= 1e-9 * std::max(1.0, std::abs(w[i])))) {
        out.push_back(name + " is locked at " + num(w[i]) + " in this exercise; the run used " + num(g[i]));
        break;
      }
    }
  }
  return out;
}

SolutionRun runSolution(const Exercise& ex, const Task& task, const Solution& solution, const lab::ScenarioLibrary& lib) {
  const auto t0 = std::chrono::steady_clock::now();
  const lab::Scenario& preset = lib.get(ex.scenario);
  auto scenario = std::make_shared<lab::Scenario>(taskScenario(task, preset));
  auto opt = taskRunOptions(ex, task, solution.controller, solution.params);
  SolutionRun out;
  auto run = std::make_shared<lab::Run>(lab::buildExperiment(*scenario, opt));
  run->runToEnd();
  out.outcome = outcomeOf(*run);
  out.outcome.scenario = ex.scenario;  // the preset, with the task's change
  out.outcome.backend = "sim";
  // The series stays with the run (and the run with its scenario).
  auto holder = std::shared_ptr<lab::Run>(run.get(), [run, scenario](lab::Run*) {});
  out.outcome.series = std::shared_ptr<const lab::Recorder>(holder, &holder->recorder());
  out.run = std::move(run);
  out.scenario = std::move(scenario);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::optional<RunOutcome> ReferenceCache::get(const Exercise& ex, const std::string& taskId) {
  const std::string key = ex.id + "/" + ex.hash + "/" + taskId;
  const auto answer = [&](const Entry& e) {
    if (!e.error.empty())
      throw ExerciseError("the reference solution of task '" + taskId + "' could not be run: " + e.error);
    return e.outcome;
  };
  {
    std::lock_guard lock(mutex_);
    if (auto it = cache_.find(key); it != cache_.end()) return answer(it->second);
  }
  Entry value;
  const Task* t = ex.findTask(taskId);
  if (t && t->reference && t->needsRun()) {
    try {
      auto r = runSolution(ex, *t, *t->reference, lib_);
      value.outcome = std::move(r.outcome);
      value.outcome->series.reset();  // only metrics are compared with the reference
    } catch (const std::exception& e) {
      value.error = e.what();
      if (value.error.empty()) value.error = "unknown error";
    }
  }
  std::lock_guard lock(mutex_);
  const Entry& stored = cache_.emplace(key, std::move(value)).first->second;
  return answer(stored);
}

Grade gradeSolution(const Exercise& ex, const Task& task, const Solution& solution, const lab::ScenarioLibrary& lib,
                    ReferenceCache& cache, double* seconds) {
  if (!task.needsRun()) {
    if (seconds) *seconds = 0;
    return grade(ex, task, nullptr, solution.answers, cache.provider(ex));
  }
  auto r = runSolution(ex, task, solution, lib);
  if (seconds) *seconds = r.seconds;
  return grade(ex, task, &r.outcome, solution.answers, cache.provider(ex));
}

std::vector<TaskCheck> checkExercise(const Exercise& ex, const lab::ScenarioLibrary& lib, ReferenceCache& cache) {
  std::vector<TaskCheck> out;
  for (const auto& t : ex.tasks) {
    TaskCheck c;
    c.task = t.id;
    if (!t.reference) c.problems.push_back("task '" + t.id + "' has no reference solution");
    else {
      c.reference = gradeSolution(ex, t, *t.reference, lib, cache, &c.referenceSeconds);
      // Free-text answers wait for the instructor; everything graded must pass.
      if (!c.reference->passed) c.problems.push_back("the reference solution of task '" + t.id + "' does not pass");
    }
    if (!t.wrong) c.problems.push_back("task '" + t.id + "' has no typical wrong answer");
    else {
      c.wrong = gradeSolution(ex, t, *t.wrong, lib, cache, &c.wrongSeconds);
      if (c.wrong->passed) c.problems.push_back("the wrong answer of task '" + t.id + "' passes");
    }
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace rl::exercises
