// Scenario presets: declarative JSON files (scenarios/*.json) fixing a thesis
// experiment: true plant and its parameter changes, the controllers' nominal
// model, sensing, disturbances, saturation, reference, initial state,
// duration, control period, integration step, compared controllers and claims.
// The format is documented in docs/scenarios.md.
#pragma once

#include "robustlab/controllers/controller.hpp"
#include "robustlab/controllers/params.hpp"
#include "robustlab/lab/metrics.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rl::lab {

// A scenario file or a request that does not fit: the message names what was
// wrong and what is allowed.
class ScenarioError : public std::runtime_error {
 public:
  explicit ScenarioError(const std::string& what, std::vector<std::string> allowed = {})
      : std::runtime_error(what), allowed_(std::move(allowed)) {}
  const std::vector<std::string>& allowed() const { return allowed_; }

 private:
  std::vector<std::string> allowed_;
};

// Bounds a preset and a run request must respect, checked when a preset is
// loaded and when a run is built (a typo such as dt = 1e-12 would otherwise
// ask for 5e12 integration steps). Messages give the allowed range.
struct RunBounds {
  static constexpr double minTs = 1e-5, maxTs = 1.0;        // control period, s
  static constexpr double minDt = 1e-6;                      // integration step, s (and ≤ Ts)
  static constexpr double maxDuration = 3600;                // s
  static constexpr long long maxControlSteps = 2'000'000;   // recorded samples of one run
  static constexpr long long maxPlantSteps = 100'000'000;   // integration steps of one run
};

// The number of control periods of a run of `duration` s, checked against
// RunBounds (≥ 1 period, ≤ 3600 s, the step counts). Throws ScenarioError.
// `rounded` (optional) receives the duration actually run, steps · Ts.
long long controlSteps(const struct Scenario& s, double duration, double* rounded = nullptr);

struct ComparedController {
  std::string id;
  // Distinguishes entries of one controller with different gains (e.g.
  // "variable_c2" / "constant_c2" of ch3-impedance); defaults to the id and is
  // unique within a preset.
  std::string variant;
  ctrl::ParamValues params;  // the experiment's gains, over the controller defaults
  std::string label;         // e.g. "SMC (φ=50, k=200, W=100)"
};

struct Scenario {
  std::string id, title, thesis, description;
  nlohmann::json raw;  // the whole preset, for building plants and for reports
  std::vector<ComparedController> controllers;
  std::vector<std::string> claims;
  double duration = 0, controlPeriod = 0, dt = 0;
  int dof = 0;
  std::vector<std::string> jointNames;
  MetricsConfig metrics;
  std::string plantType;  // "rigid_body", later "bullet", "servo", ...
  double integrationStep = 0;  // dt, or the servo plant's substep
  // "reference": {"space": "joint", "joints": [...]} (the default) or
  // {"space": "task", "axes": [x terms, y terms, z terms]} (tool position x_d, m).
  ctrl::ReferenceSpace referenceSpace = ctrl::ReferenceSpace::joint;
  std::vector<std::string> axisNames;  // task references: "x", "y", "z"

  // The first entry of controller `id`, or the entry with that variant key.
  const ComparedController* findController(const std::string& id) const;
  const ComparedController* findVariant(const std::string& variant) const;
};

// Parses and validates one preset. Throws ScenarioError.
Scenario parseScenario(const nlohmann::json& j);

// Directory of shipped presets: $ROBUSTLAB_SCENARIOS, else the source tree's.
std::filesystem::path defaultScenarioDir();

class ScenarioLibrary {
 public:
  explicit ScenarioLibrary(const std::filesystem::path& dir = defaultScenarioDir());
  const std::vector<Scenario>& all() const { return scenarios_; }
  // Throws ScenarioError listing the valid ids.
  const Scenario& get(const std::string& id) const;
  const Scenario* find(const std::string& id) const;
  std::vector<std::string> ids() const;

 private:
  std::vector<Scenario> scenarios_;
};

nlohmann::json scenarioSummary(const Scenario& s);

}  // namespace rl::lab
