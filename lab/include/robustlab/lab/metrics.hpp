// Performance metrics of SPEC 5, per joint, on signals sampled at Ts.
#pragma once

#include "robustlab/lab/recorder.hpp"

#include <nlohmann/json_fwd.hpp>

#include <optional>
#include <span>
#include <string>
#include <vector>

namespace rl::lab {

enum class TaskKind { step, tracking };

struct MetricsConfig {
  TaskKind task = TaskKind::step;
  double bandFraction = 0.02;            // settling band, fraction of the step or of |e(0)|
  std::optional<double> bandAbsolute;    // absolute band instead (rad)
  double steadyFraction = 0.2;           // steady state = last 20% of the run
  std::optional<double> steadyFrom;      // or from this time on (s)
};

// A metric that may be undefined: value or the reason it is not defined.
struct Metric {
  std::optional<double> value;
  std::string reason;  // set when !value
  static Metric of(double v) { return {v, {}}; }
  static Metric none(std::string why) { return {std::nullopt, std::move(why)}; }
};

// Per joint (or per task axis): the transient and error metrics of SPEC 5 on
// e (or q), e_peak = max |e| over the run (defined also when e(0) = 0, where
// the transient metrics are not), and the effort metrics on u.
struct JointMetrics {
  Metric rise_time, peak_time, overshoot, undershoot, undershoot_time, settling_time, e_ss, rmse, rmse_ss, masse,
      e_peak, u_norm, u_rms, u_max, tv;
};

// The metrics computed on the error (all but the effort metrics u_*, tv).
std::vector<Metric*> errorMetrics(JointMetrics& m);

// Names in the order of the JSON output.
const std::vector<std::string>& metricNames();

// Step task: y is the output (q), the target is the final reference value
// r_final (the step starts from y[0], or from stepFrom when given at stepTime).
// Tracking task: y is the error e = q − q_d.
// t, y, u share one length ≥ 2.
struct MetricInput {
  std::span<const double> t, y, u, ref;  // ref: q_d (step) — its last value is the target
  double stepTime = 0.0;                 // step tasks: when the (last) step happens
};

JointMetrics computeMetrics(const MetricInput& in, const MetricsConfig& config);

// The same on a run's recorded channels, read in place (no column is copied).
// A column without a recorder reads 0 (a zero reference); `rows` is its length
// (0 for a channel the run does not have).
struct RecordedColumn {
  const Recorder* rec = nullptr;
  std::size_t channel = 0;
  std::size_t rows = 0;
  std::size_t size() const noexcept { return rows; }
  double operator[](std::size_t i) const noexcept { return rec ? rec->at(i, channel) : 0.0; }
};
struct RecordedMetricInput {
  RecordedColumn t, y, u, ref;
  double stepTime = 0.0;
};
JointMetrics computeMetrics(const RecordedMetricInput& in, const MetricsConfig& config);

nlohmann::json toJson(const JointMetrics& m);
nlohmann::json reasonsJson(const JointMetrics& m);

}  // namespace rl::lab
