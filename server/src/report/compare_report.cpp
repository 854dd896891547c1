// The comparison of 2–8 runs: the runs, their presets and controllers, gains
// and metrics side by side (the best marked, each relative to the first run),
// conditions, and the runs' lines overlaid in every figure.
#include "robustlab/lab/metric_defs.hpp"
#include "robustlab/server/report.hpp"
#include "sections.hpp"
#include "text.hpp"

#include <algorithm>
#include <cmath>
#include <set>

namespace rl::server {

using nlohmann::json;

std::string compareReportTitle(const std::vector<ReportRun>& runs) {
  std::string ids;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    ids += i == 0 ? "" : i + 1 == runs.size() ? " and " : ", ";
    ids += std::to_string(runs[i].detail.value("id", 0LL));
  }
  return "Comparison of runs " + ids;
}

namespace {

using namespace report;

std::string runHead(const RunView& v) { return "run " + std::to_string(v.id); }

std::string runsTable(const std::vector<RunView>& vs) {
  const bool anyOwner = std::any_of(vs.begin(), vs.end(), [](const RunView& v) {
    return !labelOf(v.d->value("owner", v.d->value("user", json()))).empty();
  });
  std::string out = "<table class=\"wide\"><thead><tr><th>run</th><th>preset</th><th>controller</th><th>status</th>"
                    "<th>backend</th>" + std::string(anyOwner ? "<th>run by</th>" : "") +
                    "<th>date</th><th class=\"num\">gain changes</th><th class=\"num\">samples</th></tr></thead><tbody>";
  for (const auto& v : vs) {
    const json& d = *v.d;
    const auto gains = std::count_if(v.events.begin(), v.events.end(), [](const RunEvent& e) { return e.kind == "gain"; });
    const std::string status = d.value("status", std::string());
    out += "<tr><td>" + std::to_string(v.id) + "</td><td><code>" + esc(d.value("scenario", std::string())) + "</code></td><td>" +
           esc(v.controllerName()) + "</td><td class=\"" + (statusIsBad(status) ? "status-bad" : "") + "\">" + esc(status) +
           "</td><td>" + esc(d.value("backend", std::string("sim")) == "hardware" ? "hardware" : "simulation") + "</td>" +
           (anyOwner ? "<td>" + esc(labelOf(d.value("owner", d.value("user", json())))) + "</td>" : "") + "<td>" +
           esc(readableTime(d.value("created_at", std::string()))) + "</td><td class=\"num\">" + std::to_string(gains) +
           "</td><td class=\"num\">" + std::to_string(d.value("samples", 0LL)) + "</td></tr>";
  }
  return out + "</tbody></table>";
}

std::string gainsTable(const std::vector<RunView>& vs) {
  std::vector<std::string> names;
  for (const auto& v : vs) {
    const json params = v.d->value("params", json::object());
    for (const auto& [k, x] : params.items())
      if (std::find(names.begin(), names.end(), k) == names.end()) names.push_back(k);
  }
  std::string out = "<table class=\"wide\"><thead><tr><th>parameter</th>";
  for (const auto& v : vs) out += "<th class=\"num\">" + esc(runHead(v)) + "</th>";
  out += "</tr></thead><tbody>";
  for (const auto& name : names) {
    std::vector<json> start;
    for (const auto& v : vs) start.push_back(v.d->value("params", json::object()).value(name, json()));
    const bool differ = std::any_of(start.begin(), start.end(), [&](const json& x) { return x != start.front(); });
    const ctrl::ControllerEntry* c = nullptr;
    for (const auto& v : vs)
      if (v.controller && ctrl::findSpec(v.controller->info.params, name)) c = v.controller;
    out += "<tr><td>" + std::string(differ ? "<b>" : "") + esc(paramHeading(c, name)) + (differ ? "</b>" : "") + "</td>";
    for (std::size_t k = 0; k < vs.size(); ++k) {
      std::string cell = start[k].is_null() ? "–" : esc(values(start[k]));
      // Changes during the run: the value at the end.
      json last = start[k];
      for (const auto& e : vs[k].d->value("events", json::array()))
        if (isGainChange(e) && e.value("name", std::string()) == name) last = e["new"];
      if (last != start[k]) cell += " → " + esc(values(last));
      out += "<td class=\"num\">" + cell + "</td>";
    }
    out += "</tr>";
  }
  out += "</tbody></table><p class=\"small\">Bold: the runs started with different values. “a → b”: changed during the run "
         "from a to b.</p>";
  return out;
}

std::string metricsTables(const std::vector<RunView>& vs) {
  // Per run, its joints' and (task-space runs) its axes' entries; a table per joint and per axis.
  std::vector<MetricEntries> entries;
  std::vector<std::pair<bool, std::string>> rowsOf;  // (axis?, name), in first-seen order, axes first
  for (const auto& v : vs) entries.push_back(metricEntries(*v.d));
  for (const bool axis : {true, false})
    for (const auto& e : entries)
      for (const auto& j : axis ? e.axes : e.joints) {
        const std::pair<bool, std::string> key{axis, j.value("name", std::string())};
        if (std::find(rowsOf.begin(), rowsOf.end(), key) == rowsOf.end()) rowsOf.push_back(key);
      }
  if (rowsOf.empty()) return "<p>No metrics: none of the runs has ended.</p>";
  std::vector<const json*> tables;
  for (const auto& e : entries) tables.push_back(&e.joints), tables.push_back(&e.axes);
  const auto keys = metricKeys(tables);
  std::string out = "<p class=\"small\">★ the best value of the row (the smallest magnitude); ×r the magnitude relative to " +
                    esc(runHead(vs.front())) + ".</p>";
  for (const auto& [axis, jn] : rowsOf) {
    out += "<h3 data-metrics=\"" + std::string(axis ? "axis" : "joint") + ":" + esc(jn) + "\">" + (axis ? "Axis " : "Joint ") +
           esc(jn) + (axis ? " (task space)" : "") + "</h3><table class=\"wide\"><thead><tr><th>metric</th>";
    for (const auto& v : vs) out += "<th class=\"num\">" + esc(runHead(v)) + "</th>";
    out += "</tr></thead><tbody>";
    for (const auto& k : keys) {
      std::vector<std::optional<double>> vals;
      std::string unit;
      for (std::size_t r = 0; r < vs.size(); ++r) {
        std::optional<double> x;
        const json& list = axis ? entries[r].axes : entries[r].joints;
        for (std::size_t i = 0; i < list.size(); ++i) {
          const auto& entry = list[i];
          if (entry.value("name", std::string()) != jn) continue;
          const json m = entry.value("metrics", json::object());
          if (m.contains(k) && m[k].is_number()) x = m[k].get<double>();
          if (unit.empty())
            if (const auto* def = lab::findMetricDef(k)) {
              const auto [pos, effort] = vs[r].metricUnits(entry, i);
              unit = lab::metricUnit(*def, pos, effort);
            }
        }
        vals.push_back(x);
      }
      const auto* def = lab::findMetricDef(k);
      double best = INFINITY;
      int defined = 0;
      for (const auto& x : vals)
        if (x && std::isfinite(*x)) best = std::min(best, std::abs(*x)), ++defined;
      out += "<tr data-metric=\"" + esc(k) + "\"><td title=\"" + esc(def ? std::string(def->definition) : std::string()) + "\">" +
             esc(def ? std::string(def->label) + " " + std::string(def->symbol) : k) + (unit.empty() ? "" : " [" + esc(unit) + "]") +
             "</td>";
      for (std::size_t r = 0; r < vals.size(); ++r) {
        if (!vals[r]) {
          out += "<td class=\"num\">–</td>";
          continue;
        }
        const bool isBest = defined >= 2 && (!def || def->lowerIsBetter) && std::abs(*vals[r]) <= best * (1 + 1e-12);
        std::string cell = (isBest ? "★ " : "") + num(*vals[r]);
        if (r > 0 && vals[0] && *vals[0] != 0) cell += " <span class=\"muted\">×" + num(std::abs(*vals[r] / *vals[0]), 3) + "</span>";
        out += "<td class=\"num" + std::string(isBest ? " best" : "") + "\">" + cell + "</td>";
      }
      out += "</tr>";
    }
    out += "</tbody></table>";
  }
  return out;
}

}  // namespace

std::string compareReportHtml(const std::vector<ReportRun>& runs, const ScenarioLookup& scenarios, const ReportOptions& opt) {
  std::vector<RunView> vs;
  for (const auto& r : runs) vs.push_back(makeView(r, scenarios ? scenarios(r.detail.value("scenario", std::string())) : nullptr));
  const std::string title = compareReportTitle(runs);
  std::string out = pageStart("RobustLab — " + title, opt.paper) + "<h1>" + esc(title) + "</h1>";
  std::set<std::string> seenScenario, seenController;
  std::string subtitle;
  for (const auto& v : vs)
    if (seenScenario.insert(v.d->value("scenario", std::string())).second)
      subtitle += (subtitle.empty() ? "" : "; ") + (v.scenario ? v.scenario->title : v.d->value("scenario", std::string()));
  out += "<p class=\"subtitle\">" + txt(subtitle) + "</p>";
  out += "<h2>Runs</h2>" + runsTable(vs);
  seenScenario.clear();
  for (const auto& v : vs)
    if (seenScenario.insert(v.d->value("scenario", std::string())).second)
      out += presetSection(v.scenario, v.d->value("scenario", std::string())) + setupSection(v.scenario, nullptr);
  out += "<h2>Controllers</h2>";
  for (const auto& v : vs)
    if (seenController.insert(v.d->value("controller", std::string())).second) out += lawBlock(v.controller);
  out += "<h2>Gains</h2>" + gainsTable(vs);
  out += "<h2>Metrics</h2>" + metricsTables(vs);
  out += "<h2>Stability conditions</h2><p>Evaluated for the gains each run started with.</p>";
  for (const auto& v : vs) out += "<h3>" + esc(v.title()) + "</h3>" + conditionsTable(v.d->value("conditions", json::array()));
  for (const auto& v : vs) {
    const std::string notes = notesSection(v);
    if (!notes.empty()) out += "<h3>Notes of run " + std::to_string(v.id) + "</h3>" + notes.substr(notes.find("</h2>") + 5);
  }
  out += comparePlotsSection(vs);
  out += footer(opt, "Every number in this report comes from the stored runs.");
  return out + pageEnd();
}

}  // namespace rl::server
