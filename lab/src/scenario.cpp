#include "robustlab/lab/scenario.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/json_util.hpp"
#include "robustlab/lab/numbers.hpp"
#include "robustlab/sim/model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>

#ifndef ROBUSTLAB_SCENARIO_DIR
#define ROBUSTLAB_SCENARIO_DIR "scenarios"
#endif

namespace rl::lab {

using namespace json_util;

const ComparedController* Scenario::findController(const std::string& cid) const {
  for (const auto& c : controllers)
    if (c.id == cid) return &c;
  return nullptr;
}

const ComparedController* Scenario::findVariant(const std::string& variant) const {
  for (const auto& c : controllers)
    if (c.variant == variant) return &c;
  return nullptr;
}

namespace {

std::string num(double v) { return lab::numparse::format(v); }

// Ts, dt and the duration within RunBounds, dt dividing Ts.
void checkTiming(const Scenario& s, const std::string& where) {
  using B = RunBounds;
  if (!(s.controlPeriod >= B::minTs && s.controlPeriod <= B::maxTs))
    throw ScenarioError(where + ".Ts = " + num(s.controlPeriod) + " s is out of range; allowed: [" + num(B::minTs) +
                        ", " + num(B::maxTs) + "] s");
  const char* dtName = s.plantType == "servo" ? ".plant.substep" : ".plant.dt";
  const double dt = s.integrationStep;
  if (!(dt >= B::minDt && dt <= s.controlPeriod))
    throw ScenarioError(where + dtName + " = " + num(dt) + " s is out of range; allowed: [" + num(B::minDt) +
                        ", Ts = " + num(s.controlPeriod) + "] s");
  const double ratio = s.controlPeriod / dt;
  if (std::abs(ratio - std::round(ratio)) > 1e-6 * ratio)
    throw ScenarioError(where + dtName + " = " + num(dt) + " s does not divide Ts = " + num(s.controlPeriod) +
                        " s; allowed: Ts / n for a whole n, e.g. " + num(s.controlPeriod / std::max(1.0, std::round(ratio))) + " s");
  controlSteps(s, s.duration);
}

ctrl::ParamValues paramValues(const json& j, const std::string& where) {
  ctrl::ParamValues out;
  if (j.is_null()) return out;
  if (!j.is_object()) throw ScenarioError(where + ": expected an object of name: value");
  for (const auto& [name, v] : j.items()) out[name] = numbers(v, where + "." + name);
  return out;
}
}  // namespace

namespace {
Scenario parseFields(const json& j) {
  Scenario s;
  if (!j.is_object()) throw ScenarioError("scenario: expected a JSON object");
  s.raw = j;
  s.id = stringOr(j, "id", "", "scenario");
  if (s.id.empty()) throw ScenarioError("scenario: missing field 'id'");
  const std::string where = "scenario '" + s.id + "'";
  s.title = stringOr(j, "title", s.id, where);
  s.thesis = stringOr(j, "thesis", "", where);
  s.description = stringOr(j, "description", "", where);
  s.duration = number(require(j, "duration", where), where + ".duration");
  s.controlPeriod = number(require(j, "Ts", where), where + ".Ts");
  const json& plant = require(j, "plant", where);
  s.plantType = stringOr(plant, "type", "rigid_body", where + ".plant");
  s.dt = numberOr(plant, "dt", s.controlPeriod, where + ".plant");
  s.integrationStep = s.plantType == "servo" ? numberOr(plant, "substep", 2e-4, where + ".plant") : s.dt;
  checkTiming(s, where);

  // The plant's size and joint names come from its model.
  if (plant.contains("model")) {
    try {
      auto model = sim::makeModel(stringOr(plant, "model", "", where + ".plant"));
      s.dof = model->dof();
      s.jointNames = model->jointNames();
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(where + ".plant.model: " + e.what(), sim::modelKinds());
    }
  }
  if (plant.contains("dof")) s.dof = static_cast<int>(number(plant.at("dof"), where + ".plant.dof"));
  if (plant.contains("joints") && plant.at("joints").is_array()) {
    s.jointNames.clear();
    for (const auto& n : plant.at("joints")) s.jointNames.push_back(n.get<std::string>());
  }
  if (s.dof <= 0) throw ScenarioError(where + ".plant: cannot tell the number of joints (give 'model' or 'dof')");
  if (s.jointNames.size() != static_cast<std::size_t>(s.dof)) {
    s.jointNames.clear();
    for (int i = 0; i < s.dof; ++i) s.jointNames.push_back(sim::indexedName("q", i + 1));
  }

  // Reference space: joint (q_d per joint) or task (x_d per axis of the tool point).
  if (j.contains("reference") && j.at("reference").is_object()) {
    const json& r = j.at("reference");
    const std::string space = stringOr(r, "space", "joint", where + ".reference");
    if (space == "task") {
      s.referenceSpace = ctrl::ReferenceSpace::task;
      s.axisNames = {"x", "y", "z"};
      if (!r.contains("axes"))
        throw ScenarioError(where + ".reference: a task-space reference lists one term list per axis under 'axes' "
                            "(x, y, z of the tool point, m)" + (r.contains("joints") ? std::string("; 'joints' is for space 'joint'") : ""));
      if (r.contains("joints")) throw ScenarioError(where + ".reference: space 'task' takes 'axes', not 'joints'");
    } else if (space == "joint") {
      if (r.contains("axes")) throw ScenarioError(where + ".reference: 'axes' needs \"space\": \"task\"");
    } else {
      throw ScenarioError(where + ".reference.space: '" + space + "'; allowed: joint, task", {"joint", "task"});
    }
  }

  // Compared controllers.
  const json& cs = require(j, "controllers", where);
  if (!cs.is_array() || cs.empty()) throw ScenarioError(where + ".controllers: expected a non-empty array");
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const std::string w = where + ".controllers[" + std::to_string(i) + "]";
    ComparedController c;
    c.id = stringOr(cs[i], "id", "", w);
    const auto* entry = ctrl::findController(c.id);
    if (!entry) throw ScenarioError(w + ": unknown controller '" + c.id + "'", ctrl::controllerIds());
    c.label = stringOr(cs[i], "label", entry->info.name, w);
    c.variant = stringOr(cs[i], "variant", c.id, w);
    if (s.findVariant(c.variant))
      throw ScenarioError(w + ": variant '" + c.variant + "' is listed twice; give each entry of a controller listed "
                          "more than once its own \"variant\" key");
    c.params = paramValues(cs[i].value("params", json()), w + ".params");
    if (auto err = ctrl::validate(entry->info.params, s.dof, c.params))
      throw ScenarioError(w + ": " + err->message, err->allowed);
    s.controllers.push_back(std::move(c));
  }
  if (j.contains("claims"))
    for (const auto& c : j.at("claims")) s.claims.push_back(c.get<std::string>());

  // Metrics configuration.
  if (j.contains("metrics")) {
    const json& m = j.at("metrics");
    const std::string task = stringOr(m, "task", "step", where + ".metrics");
    if (task == "step") s.metrics.task = TaskKind::step;
    else if (task == "tracking") s.metrics.task = TaskKind::tracking;
    else throw ScenarioError(where + ".metrics.task: '" + task + "'; allowed: step, tracking", {"step", "tracking"});
    s.metrics.bandFraction = numberOr(m, "band", 0.02, where + ".metrics");
    if (m.contains("band_abs")) s.metrics.bandAbsolute = number(m.at("band_abs"), where + ".metrics.band_abs");
    s.metrics.steadyFraction = numberOr(m, "steady_fraction", 0.2, where + ".metrics");
    if (m.contains("steady_from")) s.metrics.steadyFrom = number(m.at("steady_from"), where + ".metrics.steady_from");
  }
  return s;
}
}  // namespace

Scenario parseScenario(const json& j) {
  try {
    return parseFields(j);
  } catch (const json::exception& e) {
    throw ScenarioError("scenario: " + std::string(e.what()));
  }
}

long long controlSteps(const Scenario& s, double duration, double* rounded) {
  using B = RunBounds;
  const std::string where = "scenario '" + s.id + "'";
  const double Ts = s.controlPeriod;
  if (!std::isfinite(duration) || !(duration > 0) || duration > B::maxDuration)
    throw ScenarioError("duration " + num(duration) + " s is out of range; allowed: [Ts = " + num(Ts) + ", " +
                        num(B::maxDuration) + "] s");
  // Whole control periods; a duration within 1e-9 of a whole number of periods is that number.
  const double periods = duration / Ts;
  const long long steps = std::llround(periods);
  if (periods < 1 - 1e-9 || steps < 1)
    throw ScenarioError("duration " + num(duration) + " s is shorter than one control period of " + where +
                        " (Ts = " + num(Ts) + " s); allowed: [" + num(Ts) + ", " + num(B::maxDuration) + "] s");
  if (steps > B::maxControlSteps)
    throw ScenarioError("duration " + num(duration) + " s is " + std::to_string(steps) + " control periods of " + num(Ts) +
                        " s; allowed: at most " + std::to_string(B::maxControlSteps) + " periods (duration ≤ " +
                        num(static_cast<double>(B::maxControlSteps) * Ts) + " s at this Ts)");
  const double dt = s.integrationStep > 0 ? s.integrationStep : Ts;
  const double plantSteps = static_cast<double>(steps) * (Ts / dt);
  if (plantSteps > static_cast<double>(B::maxPlantSteps))
    throw ScenarioError("duration " + num(duration) + " s needs " + num(std::round(plantSteps)) +
                        " integration steps of dt = " + num(dt) + " s; allowed: at most " +
                        std::to_string(B::maxPlantSteps) + " (duration ≤ " +
                        num(static_cast<double>(B::maxPlantSteps) * dt) + " s at this dt)");
  if (rounded) *rounded = static_cast<double>(steps) * Ts;
  return steps;
}

std::filesystem::path defaultScenarioDir() {
  if (const char* env = std::getenv("ROBUSTLAB_SCENARIOS"); env && *env) return env;
  return ROBUSTLAB_SCENARIO_DIR;
}

ScenarioLibrary::ScenarioLibrary(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw ScenarioError("scenario directory '" + dir.string() + "' does not exist (set ROBUSTLAB_SCENARIOS)");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    std::ifstream in(f);
    json j;
    try {
      j = json::parse(in);
    } catch (const json::exception& e) {
      // Syntax errors and numbers that do not fit a double (1e999) alike.
      throw ScenarioError(f.string() + ": invalid JSON: " + e.what());
    }
    try {
      scenarios_.push_back(parseScenario(j));
    } catch (const ScenarioError& e) {
      throw ScenarioError(f.string() + ": " + e.what(), e.allowed());
    } catch (const json::exception& e) {
      // A field of the wrong JSON type that a helper did not check.
      throw ScenarioError(f.string() + ": " + e.what());
    }
  }
}

const Scenario* ScenarioLibrary::find(const std::string& id) const {
  for (const auto& s : scenarios_)
    if (s.id == id) return &s;
  return nullptr;
}

const Scenario& ScenarioLibrary::get(const std::string& id) const {
  if (const auto* s = find(id)) return *s;
  std::string list;
  for (const auto& s : scenarios_) list += (list.empty() ? "" : ", ") + s.id;
  throw ScenarioError("unknown scenario '" + id + "'; allowed: " + list, ids());
}

std::vector<std::string> ScenarioLibrary::ids() const {
  std::vector<std::string> out;
  for (const auto& s : scenarios_) out.push_back(s.id);
  return out;
}

json scenarioSummary(const Scenario& s) {
  json cs = json::array();
  for (const auto& c : s.controllers)
    cs.push_back({{"id", c.id}, {"variant", c.variant}, {"label", c.label}, {"params", c.params}});
  const json& plant = s.raw.at("plant");
  return {{"id", s.id},
          {"title", s.title},
          {"thesis", s.thesis},
          {"description", s.description},
          {"plant", plant},
          {"nominal", s.raw.value("nominal", json())},
          {"sensing", s.raw.value("sensing", json::object())},
          {"reference", s.raw.value("reference", json())},
          {"reference_text", s.raw.value("reference_text", std::string())},
          {"initial", s.raw.value("initial", json())},
          {"dof", s.dof},
          {"joints", s.jointNames},
          {"duration", s.duration},
          {"Ts", s.controlPeriod},
          {"dt", s.dt},
          {"task", s.metrics.task == TaskKind::step ? "step" : "tracking"},
          {"reference_space", s.referenceSpace == ctrl::ReferenceSpace::task ? "task" : "joint"},
          {"axes", s.axisNames},
          {"controllers", cs},
          {"claims", s.claims}};
}

}  // namespace rl::lab
