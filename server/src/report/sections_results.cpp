// Gain changes and the other events, stability conditions, metrics.
#include "robustlab/lab/metric_defs.hpp"
#include "robustlab/lab/metrics.hpp"
#include "sections.hpp"
#include "text.hpp"

#include <algorithm>
#include <map>

namespace rl::server::report {

using nlohmann::json;

namespace {

std::string kindWords(const std::string& kind) {
  if (kind == "gain") return "gain change";
  if (kind == "plant") return "plant change (preset)";
  if (kind == "disturbance") return "disturbance (preset)";
  std::string k = kind;
  std::replace(k.begin(), k.end(), '_', ' ');
  return k;
}

}  // namespace

std::string eventsSection(const RunView& v) {
  std::string out = "<h2>Gain changes and events</h2>";
  if (v.events.empty()) return out + "<p>No gain changes and no events during the run.</p>";
  const bool anyWho = std::any_of(v.events.begin(), v.events.end(), [](const RunEvent& e) { return !e.who.empty(); });
  out += "<p class=\"small\">The tags label the vertical lines in the plots: G gain changes, P the preset's plant "
         "changes and disturbances, S safety events, E other events.</p>";
  out += "<table class=\"wide\"><thead><tr><th>tag</th><th class=\"num\">t [s]</th><th>kind</th><th>what</th>" +
         std::string(anyWho ? "<th>by</th>" : "") + "</tr></thead><tbody>";
  for (const auto& e : v.events) {
    std::string t = num(e.t, 6);
    if (e.tEnd >= 0) t += " – " + num(e.tEnd, 6);
    out += "<tr><td>" + esc(e.tag) + "</td><td class=\"num\">" + t + "</td><td>" + esc(kindWords(e.kind)) + "</td><td>" +
           (e.strong ? "<b>" + txt(e.what) + "</b>" : txt(e.what)) + "</td>" + (anyWho ? "<td>" + esc(e.who) + "</td>" : "") +
           "</tr>";
  }
  return out + "</tbody></table>";
}

std::string conditionsTable(const json& cs) {
  if (!cs.is_array() || cs.empty()) return "<p>The controller states no stability conditions.</p>";
  std::string out = "<table class=\"wide\"><thead><tr><th>condition</th><th>equation</th><th>verdict</th>"
                    "<th class=\"num\">margin</th><th>evaluated with</th></tr></thead><tbody>";
  for (const auto& c : cs) {
    const bool holds = c.value("holds", false);
    out += "<tr><td>" + txt(c.value("statement", std::string())) + "</td><td>" + txt(c.value("equation", std::string())) +
           "</td><td class=\"" + (holds ? "verdict-ok\">✓ holds" : "verdict-bad\">✗ fails") + "</td><td class=\"num\">" +
           num(c.value("margin", 0.0)) + "</td><td class=\"small\">" + txt(c.value("detail", std::string())) + "</td></tr>";
  }
  return out + "</tbody></table>";
}

std::vector<std::string> metricKeys(const std::vector<const json*>& tables) {
  std::vector<std::string> seen;
  for (const auto* t : tables) {
    if (!t || !t->is_array()) continue;
    for (const auto& j : *t) {
      const json m = j.value("metrics", json::object());
      for (const auto& [k, x] : m.items())
        if (std::find(seen.begin(), seen.end(), k) == seen.end()) seen.push_back(k);
    }
  }
  std::vector<std::string> out;
  for (const auto& d : lab::metricDefs())
    if (std::find(seen.begin(), seen.end(), d.name) != seen.end()) out.emplace_back(d.name);
  for (const auto& k : seen)
    if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
  return out;
}

namespace {

// One table: rows = metrics, columns = the entries (joints or axes).
std::string metricsTable(const RunView& v, const json& entries, const std::string& what) {
  const auto keys = metricKeys({&entries});
  std::vector<std::pair<std::string, std::string>> units;
  for (std::size_t i = 0; i < entries.size(); ++i) units.push_back(v.metricUnits(entries[i], i));
  std::map<std::string, int> notes;
  std::vector<std::string> noteText;
  std::string out = "<table class=\"wide\"><thead><tr><th>metric</th>";
  for (const auto& e : entries) out += "<th class=\"num\">" + esc(what) + " " + esc(e.value("name", std::string())) + "</th>";
  out += "<th>definition</th></tr></thead><tbody>";
  for (const auto& k : keys) {
    const auto* def = lab::findMetricDef(k);
    // One unit for the row when every column shares it, else per cell.
    std::vector<std::string> cellUnits;
    for (const auto& [pos, effort] : units) cellUnits.push_back(def ? lab::metricUnit(*def, pos, effort) : "");
    const bool same = std::all_of(cellUnits.begin(), cellUnits.end(), [&](const auto& u) { return u == cellUnits.front(); });
    std::string head = def ? std::string(def->label) + " " + std::string(def->symbol) : k;
    if (same && !cellUnits.empty() && !cellUnits.front().empty()) head += " [" + cellUnits.front() + "]";
    out += "<tr data-metric=\"" + esc(k) + "\"><td>" + esc(head) + "</td>";
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const json m = entries[i].value("metrics", json::object());
      const json reasons = entries[i].value("reasons", json::object());
      if (m.contains(k) && m[k].is_number()) {
        out += "<td class=\"num\">" + num(m[k].get<double>()) + (same || cellUnits[i].empty() ? "" : " " + esc(cellUnits[i])) + "</td>";
      } else {
        const std::string why = reasons.value(k, std::string("not defined for this run"));
        auto [it, added] = notes.emplace(why, static_cast<int>(notes.size()) + 1);
        if (added) noteText.push_back(why);
        out += "<td class=\"num\">–<sup>" + std::to_string(it->second) + "</sup></td>";
      }
    }
    out += "<td class=\"small\">" + esc(def ? std::string(def->definition) : std::string()) + "</td></tr>";
  }
  out += "</tbody></table>";
  if (!noteText.empty()) {
    out += "<p class=\"small\">Not defined: ";
    for (std::size_t i = 0; i < noteText.size(); ++i)
      out += (i ? "; " : "") + std::string("<sup>") + std::to_string(i + 1) + "</sup> " + esc(noteText[i]);
    out += ".</p>";
  }
  return out;
}

}  // namespace

std::string metricsSection(const RunView& v) {
  const json& d = *v.d;
  std::string out = "<h2>Metrics</h2>";
  const auto m = metricEntries(d);
  if (m.joints.empty() && m.axes.empty()) return out + "<p>No metrics: the run has not ended.</p>";
  if (!m.axes.empty()) {
    // A task-space run: its errors are the tool's, per axis; the joints carry the control effort.
    out += "<h3 data-metrics=\"axes\">Task space, per axis</h3><p class=\"small\">Errors of the tool position x "
           "against x_d in m; the effort of an axis is its contact force in N.</p>" +
           metricsTable(v, m.axes, "axis");
    if (!m.joints.empty()) out += "<h3 data-metrics=\"joints\">Joints</h3>";
  }
  if (!m.joints.empty()) out += metricsTable(v, m.joints, "joint");
  return out;
}

}  // namespace rl::server::report
