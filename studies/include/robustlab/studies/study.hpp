// A study: one preset, one controller, a design over its gains and over the
// plant's uncertainty, objectives and constraints. Declared once in a JSON
// file (docs/studies.md, examples in studies/*.json); parseStudy() validates
// it against the preset, the controller's declared parameters and the plant
// model, and every error names what was wrong and what is allowed.
//
//   {"id": "...", "scenario": "ch2-regulation", "controller": "smc",
//    "duration": 5, "params": {"lambda": 10},
//    "design": {"sampling": "grid" | "random" | "lhs", "samples": N, "seed": 1,
//               "gains": {"k": {"min": 2, "max": 20, "steps": 10}, "W[2]": [50, 100]},
//               "plants": {"count": N, "sampling": "random" | "lhs" | "grid", "seed": 7,
//                          "vary": {"m2": {"scale": {"uniform": [0.8, 1.2]}}, "noise": {"value": [0, 1e-4]}}},
//               "seeds": [1, 2] | N},
//    "objectives": [{"metric": "settling_time", "joint": "max", "weight": 1}],
//    "constraints": {"conditions": "all" | "none" | ["id", ...], "divergence": false,
//                    "metrics": [{"metric": "overshoot", "joint": "max", "max": 0.05}]},
//    "series": {"runs": [0, 5], "best": 3},
//    "tune": {...}}   (see tune.hpp)
#pragma once

#include "robustlab/controllers/params.hpp"
#include "robustlab/lab/metrics.hpp"
#include "robustlab/lab/scenario.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace rl::studies {

// A study file that does not fit. Derives from the preset error so that
// labctl and labd report it as bad input (exit 2 / HTTP 400).
class StudyError : public lab::ScenarioError {
 public:
  using lab::ScenarioError::ScenarioError;
};

// One axis of a design: a constant, a list of values, a range (uniform or
// log-uniform; with `steps` it is that many evenly spaced levels), or a
// normal distribution (optionally truncated to [min, max]).
struct Dimension {
  enum class Kind { constant, values, range, normal };
  Kind kind = Kind::constant;
  std::vector<double> values;        // constant (one) and values
  double min = 0, max = 0;           // range; normal's truncation (±inf when open)
  int steps = 0;                     // range: 0 = continuous
  bool log = false;                  // range: log-uniform / log-spaced
  double mean = 0, sd = 0;           // normal

  bool discrete() const { return kind == Kind::constant || kind == Kind::values || (kind == Kind::range && steps > 0); }
  // The levels of a discrete dimension, in order.
  std::vector<double> levels() const;
  // The value at quantile u ∈ [0, 1) (discrete dimensions: the level of that quantile).
  double at(double u) const;
  // Smallest and largest value it can take.
  double lowest() const;
  double highest() const;
};

// A varied gain: "k" (every joint of a per-joint gain) or "W[2]" (joint 2 only).
struct GainAxis {
  std::string name;   // as written
  std::string param;  // declared parameter name
  int joint = -1;     // 0-based, −1: the whole parameter
  Dimension dim;
};

// A varied plant quantity: a model parameter (m1, payload, ...), a friction
// coefficient (friction.viscous, friction.coulomb, optionally [j]) or the
// position noise amplitude (noise). `scale` multiplies the preset's value.
struct PlantAxis {
  enum class Target { model_param, viscous, coulomb, noise };
  std::string name;
  Target target = Target::model_param;
  std::string param;   // model parameter name
  int joint = -1;      // friction: 0-based joint, −1 all
  bool scale = false;
  Dimension dim;
};

enum class Sampling { grid, random, lhs };
const char* toString(Sampling s);

// A metric of a run reduced to one number: one joint's, or an aggregate over
// joints — or, with `axis` (presets with a task-space reference), one task
// axis's or an aggregate over the axes.
struct MetricRef {
  enum class Reduce { joint, max, min, mean, sum, rms };
  std::string metric;  // one of lab::metricNames()
  Reduce reduce = Reduce::max;
  int joint = -1;      // 0-based joint (or axis) when reduce == joint
  bool axis = false;   // over the task axes (x, y, z) instead of the joints
  std::string axisName;  // the axis when reduce == joint and axis
  // "settling_time.max", "tv.2"; per axis "rmse.z", "rmse.axes.max"
  std::string label() const;
};
const char* toString(MetricRef::Reduce r);

struct Objective {
  MetricRef ref;
  double weight = 1;
  // Value used when the metric is undefined on a joint (e.g. never settles).
  // Default: times (rise, peak, settling, undershoot time) count as the run's
  // duration, overshoot and undershoot as 0; other metrics have no default
  // (the objective is undefined and the run is not feasible).
  std::optional<double> undefinedValue;
};

struct MetricBound {
  MetricRef ref;
  std::optional<double> min, max;
};

struct Constraints {
  enum class Conditions { all, none, listed };
  Conditions conditions = Conditions::all;
  std::vector<std::string> conditionIds;  // listed
  bool allowDivergence = false;           // "divergence": true lets diverged runs be feasible
  std::vector<MetricBound> metrics;
};

struct SeriesRequest {
  std::vector<long long> runs;  // indices whose series are stored
  int best = 0;                 // plus the best feasible runs by objective (a full, unsharded run or gather)
};

struct PlantDesign {
  Sampling sampling = Sampling::random;
  int count = 1;
  std::uint64_t seed = 1;
  std::vector<PlantAxis> vary;
};

struct TuneSpec;  // tune.hpp

struct Study {
  std::string id, title, description;
  std::string scenario, controller;
  std::optional<double> duration;
  ctrl::ParamValues fixed;          // gains held fixed, over the preset's
  bool hasDesign = false;
  Sampling sampling = Sampling::grid;
  int samples = 0;                  // random / lhs
  std::uint64_t seed = 1;
  std::vector<GainAxis> gains;
  PlantDesign plants;
  std::vector<std::uint64_t> seeds;  // noise seeds; empty: the preset's
  std::vector<Objective> objectives;
  Constraints constraints;
  SeriesRequest series;
  nlohmann::json tune;              // raw "tune" object (parsed by parseTune)
  nlohmann::json raw;               // the whole file
  std::string hash;                 // of what determines the results (hex)
};

// Validates against the preset library. Throws StudyError.
Study parseStudy(const nlohmann::json& j, const lab::ScenarioLibrary& lib);
Study loadStudy(const std::filesystem::path& file, const lab::ScenarioLibrary& lib);

// Parsers shared with the tuner and the exercises' criteria.
// {"metric": NAME[, "joint": j (from 1) | "max" | "min" | "mean" | "sum" | "rms"]}.
MetricRef parseMetricRef(const nlohmann::json& j, int dof, const std::string& where);
// The same with "axis": NAME | a from 1 | a reduction, on presets with a task-space reference.
MetricRef parseMetricRef(const nlohmann::json& j, const lab::Scenario& s, const std::string& where);
Dimension parseDimension(const nlohmann::json& j, const std::string& where);
std::vector<GainAxis> parseGains(const nlohmann::json& j, const lab::Scenario& s, const std::string& controller,
                                 const std::string& where);
PlantDesign parsePlants(const nlohmann::json& j, const lab::Scenario& s, const std::string& where);

// The preset's value of a varied plant quantity (before scaling).
double presetPlantValue(const lab::Scenario& s, const PlantAxis& axis);

}  // namespace rl::studies
