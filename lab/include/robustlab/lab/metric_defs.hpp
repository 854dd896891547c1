// What each metric is, declared once: its label, symbol, unit and a one-line
// definition. Reports, the dashboard (GET /api/metrics) and docs/metrics.md
// (the block between the metric markers, checked by a test) read this table;
// a metric named in metricNames() without a row here fails that test.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <span>
#include <string>
#include <string_view>

namespace rl::lab {

// What a metric is measured in: seconds, the joint's (or axis's) position
// unit (rad, m), or its effort unit (N·m, N).
enum class MetricUnit { time, position, effort };

struct MetricDef {
  std::string_view name;        // JSON key: "rise_time"
  std::string_view label;       // "rise time"
  std::string_view symbol;      // "t_r"
  MetricUnit unit;
  std::string_view definition;  // one line, plain words
  // Whether a smaller value is better (every metric here: errors, times, effort).
  bool lowerIsBetter = true;
};

std::span<const MetricDef> metricDefs();
const MetricDef* findMetricDef(std::string_view name);

// The unit of `def` for a joint measured in `position` (e.g. "rad") driven in `effort` (e.g. "N·m").
std::string metricUnit(const MetricDef& def, std::string_view position, std::string_view effort);
std::string_view metricUnitName(MetricUnit u);  // "time", "position", "effort"

// [{name, label, symbol, unit, definition, lower_is_better}] (unit as metricUnitName()).
nlohmann::json metricDefsJson();
// The table as Markdown (docs/metrics.md, between the metric markers).
std::string metricDefsMarkdown();

}  // namespace rl::lab
