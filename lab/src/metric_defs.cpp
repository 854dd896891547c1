#include "robustlab/lab/metric_defs.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <sstream>

namespace rl::lab {

namespace {

using U = MetricUnit;

// In the order of metricNames(). Definitions follow the metrics' computation (metrics.cpp).
constexpr std::array kDefs = {
    MetricDef{"rise_time", "rise time", "t_r", U::time,
              "step task: time from 10% to 90% of the step; tracking task: time for |e| to fall from 90% to 10% of |e(0)|"},
    MetricDef{"peak_time", "peak time", "t_p", U::time, "time of the largest overshoot, from the start of the step"},
    MetricDef{"overshoot", "overshoot", "M_p", U::position, "largest excursion beyond the target (step) or beyond e = 0 (tracking)"},
    MetricDef{"undershoot", "undershoot", "M_u", U::position,
              "after the target is first reached, the largest swing back to the other side of it"},
    MetricDef{"undershoot_time", "undershoot time", "t_u", U::time, "time of the largest undershoot, from the start of the step"},
    MetricDef{"settling_time", "settling time", "t_s", U::time,
              "last time the signal is outside the settling band (2% of the step or of |e(0)| unless the preset says otherwise)"},
    MetricDef{"e_ss", "steady-state error", "e_ss", U::position, "mean error e = q − q_d over the last 1% of the run"},
    MetricDef{"rmse", "RMS error", "RMSE", U::position, "root mean square of e over the whole run"},
    MetricDef{"rmse_ss", "steady-state RMS error", "RMSE_ss", U::position,
              "root mean square of e over the steady state (by default the last 20% of the run)"},
    MetricDef{"masse", "mean absolute steady-state error", "MASSE", U::position, "mean of |e| over the steady state"},
    MetricDef{"e_peak", "peak error", "max|e|", U::position, "largest |e| over the whole run"},
    MetricDef{"u_norm", "control effort", "‖u‖₂", U::effort,
              "√(Σ u_k²) over every control period (grows with the sample rate; compare RMS u across rates)"},
    MetricDef{"u_rms", "RMS control", "u_rms", U::effort, "root mean square of the command u over the run"},
    MetricDef{"u_max", "peak control", "max|u|", U::effort, "largest |u| over the run"},
    MetricDef{"tv", "total variation", "TV", U::effort, "Σ |u_(k+1) − u_k|, the chattering index of the thesis (2.32)"},
};

}  // namespace

std::span<const MetricDef> metricDefs() { return kDefs; }

const MetricDef* findMetricDef(std::string_view name) {
  for (const auto& d : kDefs)
    if (d.name == name) return &d;
  return nullptr;
}

std::string_view metricUnitName(MetricUnit u) {
  switch (u) {
    case U::time: return "time";
    case U::position: return "position";
    case U::effort: return "effort";
  }
  return "?";
}

std::string metricUnit(const MetricDef& def, std::string_view position, std::string_view effort) {
  switch (def.unit) {
    case U::time: return "s";
    case U::position: return std::string(position);
    case U::effort: return std::string(effort);
  }
  return {};
}

nlohmann::json metricDefsJson() {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& d : kDefs)
    out.push_back({{"name", d.name},
                   {"label", d.label},
                   {"symbol", d.symbol},
                   {"unit", metricUnitName(d.unit)},
                   {"definition", d.definition},
                   {"lower_is_better", d.lowerIsBetter}});
  return out;
}

namespace {
// A Markdown table cell: '|' escaped.
std::string cell(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}
}  // namespace

std::string metricDefsMarkdown() {
  std::ostringstream os;
  os << "| metric | symbol | unit | definition |\n|---|---|---|---|\n";
  for (const auto& d : kDefs) {
    const char* unit = d.unit == U::time ? "s" : d.unit == U::position ? "joint's position unit (rad, m)"
                                                                        : "joint's effort unit (N·m, N)";
    os << "| `" << d.name << "` (" << cell(d.label) << ") | " << cell(d.symbol) << " | " << unit << " | " << cell(d.definition)
       << " |\n";
  }
  return os.str();
}

}  // namespace rl::lab
