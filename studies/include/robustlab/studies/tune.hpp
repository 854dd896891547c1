// Automatic tuning with NLopt: minimise the study's weighted objective over
// ranges of gains, subject to the controller's stability conditions, on the
// preset's plant or robustly over sampled plants (worst case or mean).
//
//   "tune": {"gains": {"k": {"min": 1, "max": 60, "log": true}, ...},
//            "start": "preset" | {"k": 8, ...},
//            "global": {"algorithm": "GN_DIRECT_L", "evaluations": 150} | null,
//            "local":  {"algorithm": "LN_COBYLA", "evaluations": 150, "tolerance": 1e-6} | null,
//            "robust": {"aggregate": "worst" | "mean", "plants": {...as design.plants}},
//            "seed": 1}
//
// Gains are searched in [0, 1] per axis (log-scaled when "log"). The
// conditions are NLopt inequality constraints (margin ≥ 0) for algorithms
// that take them (LN_COBYLA, GN_ISRES, GN_ORIG_DIRECT[_L]); for the others,
// and for divergence and metric bounds always, an infeasible point costs
// 1000 plus its violation (1e6 when its objective is undefined). The result
// is the best feasible point evaluated, compared with the preset's gains
// (the thesis's printed gains) on the same objective.
#pragma once

#include "robustlab/db/studies.hpp"
#include "robustlab/studies/study.hpp"

#include <atomic>
#include <functional>
#include <optional>

namespace rl::studies {

struct TuneStage {
  std::string algorithm;  // NLopt name without the NLOPT_ prefix
  int evaluations = 0;
  double tolerance = 1e-6;  // relative x tolerance (local)
};

struct TuneSpec {
  std::vector<GainAxis> gains;
  std::optional<std::vector<double>> start;  // per axis; empty: the preset's gains
  std::optional<TuneStage> global, local;
  enum class Aggregate { nominal, worst, mean } aggregate = Aggregate::nominal;
  PlantDesign plants;  // robust: the sampled plants
  std::uint64_t seed = 1;
};

// Validates study.tune. Throws StudyError.
TuneSpec parseTune(const Study& study, const lab::ScenarioLibrary& lib);

// One evaluated gain set (over every plant of a robust tuning).
struct TunePoint {
  ctrl::ParamValues gains;
  nlohmann::json gainJson;          // the tuned axes
  std::optional<double> objective;  // aggregated over plants; undefined when any plant's is
  std::vector<std::optional<double>> objectives;  // aggregated per objective
  bool feasible = false;            // every plant's run feasible (conditions, divergence, bounds)
  double cost = 0;                  // what NLopt minimised (objective + penalties)
  nlohmann::json conditions;        // of these gains
  nlohmann::json violations = nlohmann::json::array();
  nlohmann::json metrics;           // the nominal (first) plant's run
};

struct TuneProgress {
  int evaluations = 0, budget = 0;
  std::string stage;
  std::optional<double> best;
};

struct TuneOptions {
  int jobs = 1;  // plants of a robust evaluation in parallel
  const std::atomic<bool>* stop = nullptr;
  std::function<void(const TuneProgress&)> onProgress;
};

struct TuneResult {
  long long studyId = 0;
  std::optional<TunePoint> best;  // none when no feasible point was found
  TunePoint baseline;             // the preset's gains
  int evaluations = 0;
  double seconds = 0;
  std::string message;            // how the stages ended
  nlohmann::json json() const;
};

// Runs the tuning and stores it (kind "tune": every evaluation as a study
// run, the result in the study row), replacing a stored tuning of the same
// id. Throws StudyError / db::DbError.
TuneResult tune(const Study& study, const lab::ScenarioLibrary& lib, db::Database& db, const TuneOptions& options);

// NLopt algorithm names allowed for each stage.
const std::vector<std::string>& globalAlgorithms();
const std::vector<std::string>& localAlgorithms();

}  // namespace rl::studies
