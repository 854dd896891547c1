#include "robustlab/studies/export.hpp"

#include "robustlab/lab/metrics.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/studies/study.hpp"

namespace rl::studies {

using nlohmann::json;

namespace {

constexpr long long kPage = 5000;

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string num(const json& v) { return v.is_number() ? lab::formatNumber(v.get<double>()) : std::string(); }

// The objectives' labels as the study names them (MetricRef::label(): "rmse.z",
// "e_peak.axes.max", "settling_time.2"), parsed against the study's preset. A
// preset no longer in the library, or changed so that an objective no longer
// reads, leaves "objective.N" (the column's values are the stored ones).
std::vector<std::string> objectiveLabels(const json& spec, const lab::Scenario* scenario) {
  std::vector<std::string> out;
  if (!spec.contains("objectives") || !spec.at("objectives").is_array()) return out;
  const json& objectives = spec.at("objectives");
  for (std::size_t i = 0; i < objectives.size(); ++i) {
    const std::string where = "objectives[" + std::to_string(i) + "]";
    try {
      out.push_back(scenario ? parseMetricRef(objectives[i], *scenario, where).label()
                             : "objective." + std::to_string(i + 1));
    } catch (const StudyError&) {
      out.push_back("objective." + std::to_string(i + 1));
    }
  }
  return out;
}

}  // namespace

json studyJson(const db::StudyRecord& s) {
  return {{"id", s.id},           {"name", s.name},         {"kind", s.kind},       {"title", s.title},
          {"scenario", s.scenario}, {"controller", s.controller}, {"hash", s.hash}, {"total", s.total},
          {"done", s.done},       {"status", s.status},     {"created_at", s.createdAt}, {"updated_at", s.updatedAt},
          {"spec", s.spec},       {"result", s.result}};
}

json runJson(const db::StudyRunRecord& r) {
  return {{"index", r.index},
          {"point", r.point},
          {"plant", r.plant},
          {"seed", r.seed},
          {"params", r.params},
          {"plant_values", r.plantValues},
          {"status", r.status},
          {"t_end", r.tEnd},
          {"steps", r.steps},
          {"cause", r.cause},
          {"conditions_hold", r.conditionsHold},
          {"feasible", r.feasible},
          {"violations", r.violations},
          {"objective", r.objective ? json(*r.objective) : json()},
          {"objectives", r.objectives},
          {"metrics", r.metrics},
          {"axis_metrics", r.axisMetrics},
          {"run_id", r.runId ? json(*r.runId) : json()}};
}

void writeStudyCsv(db::StudyStore& store, const db::StudyRecord& study, const lab::ScenarioLibrary& lib,
                   std::ostream& out) {
  const lab::Scenario* scenario = lib.find(study.scenario);
  const auto first = store.runs(study.id, 0, 1);
  std::vector<std::string> gains, plants, metrics;
  std::size_t joints = 0, axes = 0;
  if (!first.empty()) {
    for (const auto& [k, v] : first[0].params.items()) gains.push_back(k);
    for (const auto& [k, v] : first[0].plantValues.items()) plants.push_back(k);
    for (const auto& [k, v] : first[0].metrics.items()) joints = std::max(joints, v.size());
    for (const auto& [k, v] : first[0].axisMetrics.items()) axes = std::max(axes, v.size());
  }
  // Task-space presets: the axes' names from the study's preset (x, y, z), else numbers.
  std::vector<std::string> axisNames;
  for (std::size_t a = 0; a < axes; ++a)
    axisNames.push_back(scenario && a < scenario->axisNames.size() ? scenario->axisNames[a] : std::to_string(a + 1));
  for (const auto& m : lab::metricNames()) metrics.push_back(m);
  const auto objectives = objectiveLabels(study.spec, scenario);
  out << "index,point,plant,seed";
  for (const auto& g : gains) out << "," << csvField(g);
  for (const auto& p : plants) out << "," << csvField(p);
  out << ",status,t_end,conditions_hold,feasible,objective";
  for (const auto& o : objectives) out << "," << csvField(o);
  for (const auto& m : metrics)
    for (std::size_t j = 0; j < joints; ++j) out << "," << m << "." << (j + 1);
  for (const auto& m : metrics)
    for (std::size_t a = 0; a < axes; ++a) out << "," << m << "." << axisNames[a];
  out << ",violations\n";
  for (long long off = 0;; off += kPage) {
    const auto page = store.runs(study.id, off, kPage);
    for (const auto& r : page) {
      out << r.index << "," << r.point << "," << r.plant << "," << r.seed;
      for (const auto& g : gains) out << "," << num(r.params.value(g, json()));
      for (const auto& p : plants) out << "," << num(r.plantValues.value(p, json()));
      out << "," << r.status << "," << lab::formatNumber(r.tEnd) << "," << (r.conditionsHold ? 1 : 0) << ","
          << (r.feasible ? 1 : 0) << "," << (r.objective ? lab::formatNumber(*r.objective) : "");
      for (std::size_t i = 0; i < objectives.size(); ++i)
        out << "," << (i < r.objectives.size() ? num(r.objectives[i]) : "");
      for (const auto& m : metrics)
        for (std::size_t j = 0; j < joints; ++j) {
          const json& v = r.metrics.contains(m) && j < r.metrics.at(m).size() ? r.metrics.at(m)[j] : json();
          out << "," << num(v);
        }
      for (const auto& m : metrics)
        for (std::size_t a = 0; a < axes; ++a) {
          const json& v = r.axisMetrics.contains(m) && a < r.axisMetrics.at(m).size() ? r.axisMetrics.at(m)[a] : json();
          out << "," << num(v);
        }
      std::string why;
      for (const auto& v : r.violations) why += (why.empty() ? "" : "; ") + v.get<std::string>();
      out << "," << csvField(why) << "\n";
    }
    if (static_cast<long long>(page.size()) < kPage) break;
  }
}

void writeStudyJson(db::StudyStore& store, const db::StudyRecord& study, std::ostream& out) {
  json head = studyJson(study);
  std::string h = head.dump();
  h.pop_back();  // '}'
  out << h << ",\"runs\":[";
  bool firstRow = true;
  for (long long off = 0;; off += kPage) {
    const auto page = store.runs(study.id, off, kPage);
    for (const auto& r : page) {
      out << (firstRow ? "" : ",") << runJson(r).dump();
      firstRow = false;
    }
    if (static_cast<long long>(page.size()) < kPage) break;
  }
  out << "]}\n";
}

}  // namespace rl::studies
