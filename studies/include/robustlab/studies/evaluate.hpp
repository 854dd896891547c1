// One run of a study: build the experiment (preset with the plant sample,
// controller with the point's gains, the noise seed), run it to the end,
// compute its metrics, objectives and constraints.
#pragma once

#include "robustlab/db/studies.hpp"
#include "robustlab/lab/run.hpp"
#include "robustlab/studies/study.hpp"

#include <memory>
#include <optional>
#include <vector>

namespace rl::studies {

// What one run was asked to be.
struct RunRequest {
  long long index = 0, point = 0, plant = 0;
  std::uint64_t seed = 0;
  const lab::Scenario* scenario = nullptr;  // with the plant sample applied
  ctrl::ParamValues gains;                  // over the preset's
  nlohmann::json gainJson = nlohmann::json::object(), plantJson = nlohmann::json::object();
};

// A metric reduced over joints with the objective's rule for undefined values.
std::optional<double> reduceMetric(const MetricRef& ref, const std::vector<lab::JointMetrics>& metrics,
                                   std::optional<double> undefinedValue, double duration);
// The same over one metric's per-joint values (nullopt where undefined on a joint).
std::optional<double> reduceValues(const MetricRef& ref, std::vector<std::optional<double>> values,
                                   std::optional<double> undefinedValue);
// One metric's per-joint (or per-axis) values from stored metrics
// ({metric: [values, null where undefined]}, metricsJson()); empty when absent.
std::vector<std::optional<double>> jointValues(const nlohmann::json& metrics, const std::string& metric);
// The default stand-in for an undefined metric (see Objective::undefinedValue).
std::optional<double> defaultUndefined(const std::string& metric, double duration);

// Runs the request. When `keep` is given, the finished run is moved there
// (for storing its series). Throws StudyError when the run cannot be built.
// `conditions`, when given, receives the stability conditions of the run's gains.
db::StudyRunRecord evaluateRun(const Study& study, const RunRequest& request, std::unique_ptr<lab::Run>* keep = nullptr,
                               std::vector<ctrl::ConditionResult>* conditions = nullptr);

// The metrics as stored: {metric: [per joint (or axis), null where undefined]}.
nlohmann::json metricsJson(const std::vector<lab::JointMetrics>& metrics);
// The stored metrics a reference reads: the run's per-joint or per-axis ones.
const nlohmann::json& metricsOf(const db::StudyRunRecord& run, const MetricRef& ref);

}  // namespace rl::studies
