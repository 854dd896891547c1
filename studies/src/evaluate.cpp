#include "robustlab/studies/evaluate.hpp"

#include "robustlab/lab/numbers.hpp"

#include <algorithm>
#include <cmath>

namespace rl::studies {

using nlohmann::json;

std::optional<double> defaultUndefined(const std::string& metric, double duration) {
  if (metric == "rise_time" || metric == "peak_time" || metric == "settling_time" || metric == "undershoot_time")
    return duration;
  if (metric == "overshoot" || metric == "undershoot") return 0.0;
  return std::nullopt;
}

std::vector<std::optional<double>> jointValues(const json& metrics, const std::string& metric) {
  std::vector<std::optional<double>> out;
  if (!metrics.is_object() || !metrics.contains(metric) || !metrics.at(metric).is_array()) return out;
  for (const auto& v : metrics.at(metric)) out.push_back(v.is_number() ? std::optional<double>(v.get<double>()) : std::nullopt);
  return out;
}

namespace {

std::optional<double> reduce(const MetricRef& ref, std::vector<std::optional<double>> v, std::optional<double> undefinedValue) {
  for (auto& x : v)
    if (!x) x = undefinedValue;
  if (ref.reduce == MetricRef::Reduce::joint) {
    if (ref.joint < 0 || ref.joint >= static_cast<int>(v.size())) return std::nullopt;
    return v[static_cast<std::size_t>(ref.joint)];
  }
  if (v.empty()) return std::nullopt;
  for (const auto& x : v)
    if (!x) return std::nullopt;
  double acc = ref.reduce == MetricRef::Reduce::max ? -INFINITY : ref.reduce == MetricRef::Reduce::min ? INFINITY : 0.0;
  for (const auto& x : v) {
    switch (ref.reduce) {
      case MetricRef::Reduce::max: acc = std::max(acc, *x); break;
      case MetricRef::Reduce::min: acc = std::min(acc, *x); break;
      case MetricRef::Reduce::rms: acc += *x * *x; break;
      default: acc += *x; break;
    }
  }
  const double n = static_cast<double>(v.size());
  if (ref.reduce == MetricRef::Reduce::mean) acc /= n;
  if (ref.reduce == MetricRef::Reduce::rms) acc = std::sqrt(acc / n);
  return acc;
}

// Every digit the value has (a bound of 100000.0001 is not shown as 100000).
std::string numberText(double v) { return lab::numparse::format(v); }

}  // namespace

std::optional<double> reduceValues(const MetricRef& ref, std::vector<std::optional<double>> values,
                                   std::optional<double> undefinedValue) {
  return reduce(ref, std::move(values), undefinedValue);
}

json metricsJson(const std::vector<lab::JointMetrics>& metrics) {
  json out = json::object();
  for (const auto& name : lab::metricNames()) out[name] = json::array();
  for (const auto& m : metrics) {
    const json j = lab::toJson(m);
    for (const auto& [name, v] : j.items()) out[name].push_back(v);
  }
  return out;
}

std::optional<double> reduceMetric(const MetricRef& ref, const std::vector<lab::JointMetrics>& metrics,
                                   std::optional<double> undefinedValue, double duration) {
  if (!undefinedValue) undefinedValue = defaultUndefined(ref.metric, duration);
  return reduce(ref, jointValues(metricsJson(metrics), ref.metric), undefinedValue);
}

const json& metricsOf(const db::StudyRunRecord& run, const MetricRef& ref) {
  return ref.axis ? run.axisMetrics : run.metrics;
}

db::StudyRunRecord evaluateRun(const Study& study, const RunRequest& rq, std::unique_ptr<lab::Run>* keep,
                               std::vector<ctrl::ConditionResult>* conditionsOut) {
  lab::RunOptions opt;
  opt.controller = study.controller;
  opt.params = rq.gains;
  opt.duration = study.duration;
  opt.seed = rq.seed;
  lab::Experiment exp;
  try {
    exp = lab::buildExperiment(*rq.scenario, opt);
  } catch (const lab::ScenarioError& e) {
    throw StudyError("run " + std::to_string(rq.index) + ": " + e.what(), e.allowed());
  }
  auto run = std::make_unique<lab::Run>(std::move(exp));
  const auto& end = run->runToEnd();
  const auto metrics = lab::runMetrics(*run);

  db::StudyRunRecord r;
  r.index = rq.index;
  r.point = rq.point;
  r.plant = rq.plant;
  r.seed = rq.seed;
  r.status = lab::toString(end.status);
  r.tEnd = end.t;
  r.steps = end.steps;
  r.cause = end.cause;
  r.params = rq.gainJson;
  r.plantValues = rq.plantJson;
  r.metrics = metricsJson(metrics);
  if (run->experiment().taskReference) r.axisMetrics = metricsJson(lab::taskMetrics(*run));
  const double duration = run->experiment().duration;

  json violations = json::array();
  const bool divergedOk = study.constraints.allowDivergence && end.status == lab::RunStatus::diverged;
  if (end.status != lab::RunStatus::completed && !divergedOk)
    violations.push_back(std::string(lab::toString(end.status)) + " at t = " + numberText(end.t) + " s: " + end.cause);

  // Stability conditions of the starting gains.
  r.conditionsHold = true;
  const auto conditions = run->experiment().controller->conditions();
  if (conditionsOut) *conditionsOut = conditions;
  if (study.constraints.conditions != Constraints::Conditions::none) {
    for (const auto& c : conditions) {
      if (study.constraints.conditions == Constraints::Conditions::listed &&
          std::find(study.constraints.conditionIds.begin(), study.constraints.conditionIds.end(), c.id) ==
              study.constraints.conditionIds.end())
        continue;
      if (!c.holds) {
        r.conditionsHold = false;
        violations.push_back("condition " + c.id + " " + c.equation + " fails (margin " + numberText(c.margin) + ")");
      }
    }
  }
  for (const auto& b : study.constraints.metrics) {
    const auto v = reduce(b.ref, jointValues(metricsOf(r, b.ref), b.ref.metric), defaultUndefined(b.ref.metric, duration));
    if (!v) violations.push_back(b.ref.label() + " is undefined");
    else if (b.max && *v > *b.max) violations.push_back(b.ref.label() + " = " + numberText(*v) + " > " + numberText(*b.max));
    else if (b.min && *v < *b.min) violations.push_back(b.ref.label() + " = " + numberText(*v) + " < " + numberText(*b.min));
  }

  // Objectives.
  r.objectives = json::array();
  if (!study.objectives.empty()) {
    double J = 0;
    bool defined = true;
    for (const auto& o : study.objectives) {
      const auto v = reduce(o.ref, jointValues(metricsOf(r, o.ref), o.ref.metric),
                            o.undefinedValue ? o.undefinedValue : defaultUndefined(o.ref.metric, duration));
      if (v && std::isfinite(*v)) {
        r.objectives.push_back(*v);
        J += o.weight * *v;
      } else {
        r.objectives.push_back(nullptr);
        defined = false;
      }
    }
    if (defined) r.objective = J;
    else violations.push_back("the objective is undefined");
  }
  r.violations = violations;
  r.feasible = violations.empty();
  if (keep) *keep = std::move(run);
  return r;
}

}  // namespace rl::studies
