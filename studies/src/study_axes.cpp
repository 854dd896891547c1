// Metric references of objectives, constraints and criteria ({metric, joint}
// or {metric, axis}) and joint-indexed names ("K[2]") (robustlab/studies/study.hpp).
#include "study_read.hpp"

#include "robustlab/lab/metric_defs.hpp"
#include "robustlab/lab/run.hpp"

#include <optional>

namespace rl::studies {

using nlohmann::json;

namespace detail {

std::pair<std::string, int> splitJoint(const std::string& key, int dof, const std::string& where) {
  const auto open = key.find('[');
  if (open == std::string::npos) return {key, -1};
  if (key.back() != ']' || open == 0)
    throw StudyError(where + ": '" + key + "': write NAME or NAME[j] with j from 1 to " + std::to_string(dof));
  const std::string idx = key.substr(open + 1, key.size() - open - 2);
  int j = 0;
  try {
    std::size_t used = 0;
    j = std::stoi(idx, &used);
    if (used != idx.size()) throw std::invalid_argument(idx);
  } catch (const std::exception&) {
    throw StudyError(where + ": '" + key + "': the joint must be a number from 1 to " + std::to_string(dof));
  }
  if (j < 1 || j > dof) throw StudyError(where + ": '" + key + "': joints run from 1 to " + std::to_string(dof));
  return {key.substr(0, open), j - 1};
}

namespace {

// The reduction named `s` ("max", …), or nullopt.
std::optional<MetricRef::Reduce> reduceNamed(const std::string& s) {
  if (s == "max") return MetricRef::Reduce::max;
  if (s == "min") return MetricRef::Reduce::min;
  if (s == "mean") return MetricRef::Reduce::mean;
  if (s == "sum") return MetricRef::Reduce::sum;
  if (s == "rms") return MetricRef::Reduce::rms;
  return std::nullopt;
}

}  // namespace

// {metric, joint} (joint space) or {metric, axis} (task space: presets with a
// task-space reference, axes by name "x" or number from 1).
// `sc` null: joint space only (the exercises' criteria).
MetricRef metricRefOf(const json& j, int dof, const lab::Scenario* sc, const std::string& where) {
  MetricRef r;
  if (!j.contains("metric")) throw StudyError(where + ": missing field 'metric'", lab::metricNames());
  r.metric = text(j, "metric", where);
  const auto& names = lab::metricNames();
  if (std::find(names.begin(), names.end(), r.metric) == names.end())
    throw StudyError(where + ".metric: unknown metric '" + r.metric + "'; allowed: " + join(names), names);
  const std::vector<std::string> reduces = {"max", "min", "mean", "sum", "rms"};
  if (j.contains("axis")) {
    if (j.contains("joint")) throw StudyError(where + ": give 'joint' (joint space) or 'axis' (task space), not both");
    if (!sc) throw StudyError(where + ": 'axis' is not allowed here; use 'joint'");
    const auto& axes = sc->axisNames;
    if (sc->referenceSpace != ctrl::ReferenceSpace::task || axes.empty())
      throw StudyError(where + ".axis: preset '" + sc->id +
                       "' has a joint-space reference, so its runs have no task-space metrics; use 'joint'");
    r.axis = true;
    std::vector<std::string> allowed = axes;
    allowed.insert(allowed.end(), reduces.begin(), reduces.end());
    const json& an = j.at("axis");
    if (an.is_string()) {
      const std::string s = an.get<std::string>();
      if (auto red = reduceNamed(s)) {
        r.reduce = *red;
        return r;
      }
      const auto it = std::find(axes.begin(), axes.end(), s);
      if (it == axes.end())
        throw StudyError(where + ".axis: '" + s + "'; allowed: an axis (" + join(axes) + " or 1 to " +
                             std::to_string(axes.size()) + ") or " + join(reduces),
                         allowed);
      r.reduce = MetricRef::Reduce::joint;
      r.joint = static_cast<int>(it - axes.begin());
    } else {
      r.reduce = MetricRef::Reduce::joint;
      r.joint = static_cast<int>(integer(an, where + ".axis", 1, static_cast<long long>(axes.size()))) - 1;
    }
    r.axisName = axes[static_cast<std::size_t>(r.joint)];
    return r;
  }
  // A task-space preset's reference is in the task: its joints' errors (and
  // times) measure nothing it asks for. Efforts stay per joint (torques).
  if (sc && sc->referenceSpace == ctrl::ReferenceSpace::task && !sc->axisNames.empty()) {
    const auto* def = lab::findMetricDef(r.metric);
    if (!def || def->unit != lab::MetricUnit::effort) {
      std::vector<std::string> allowed = sc->axisNames;
      allowed.insert(allowed.end(), reduces.begin(), reduces.end());
      throw StudyError(where + ": metric '" + r.metric + "' on preset '" + sc->id +
                           "' (a task-space reference) is measured per task axis; give \"axis\": " +
                           join(sc->axisNames) + " or " + join(reduces) +
                           (j.contains("joint") ? " instead of \"joint\"" : ""),
                       allowed);
    }
  }
  if (!j.contains("joint")) return r;
  const json& jn = j.at("joint");
  if (jn.is_string()) {
    const std::string s = jn.get<std::string>();
    if (auto red = reduceNamed(s)) r.reduce = *red;
    else
      throw StudyError(where + ".joint: '" + s + "'; allowed: a joint number from 1 to " + std::to_string(dof) +
                           " or " + join(reduces),
                       reduces);
  } else {
    r.reduce = MetricRef::Reduce::joint;
    r.joint = static_cast<int>(integer(jn, where + ".joint", 1, dof)) - 1;
  }
  return r;
}

}  // namespace detail

MetricRef parseMetricRef(const json& j, int dof, const std::string& where) { return detail::metricRefOf(j, dof, nullptr, where); }
MetricRef parseMetricRef(const json& j, const lab::Scenario& s, const std::string& where) {
  return detail::metricRefOf(j, s.dof, &s, where);
}

const char* toString(MetricRef::Reduce r) {
  switch (r) {
    case MetricRef::Reduce::joint: return "joint";
    case MetricRef::Reduce::max: return "max";
    case MetricRef::Reduce::min: return "min";
    case MetricRef::Reduce::mean: return "mean";
    case MetricRef::Reduce::sum: return "sum";
    case MetricRef::Reduce::rms: return "rms";
  }
  return "?";
}

std::string MetricRef::label() const {
  if (reduce == Reduce::joint) return metric + "." + (axis ? axisName : std::to_string(joint + 1));
  return metric + (axis ? ".axes." : ".") + toString(reduce);
}

}  // namespace rl::studies
