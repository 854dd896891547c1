#include "model.hpp"

#include "text.hpp"

#include <algorithm>
#include <cmath>

namespace rl::server::report {

using nlohmann::json;

bool isGainChange(const json& e) {
  const std::string kind = e.value("kind", std::string());
  return (kind.empty() || kind == "gain" || kind == "param" || kind == "params") && e.contains("name") &&
         e.contains("new");
}

MetricEntries metricEntries(const json& d) {
  MetricEntries out;
  for (const char* key : {"metrics", "axes"}) {
    const json m = d.value(key, json());
    if (!m.is_array()) continue;
    for (const auto& e : m) {
      if (!e.is_object()) continue;
      const bool task = e.value("space", std::string(key == std::string("axes") ? "task" : "joint")) == "task";
      (task ? out.axes : out.joints).push_back(e);
    }
  }
  return out;
}

namespace {

std::string whoOf(const json& e) {
  for (const char* k : {"by", "who", "user"})
    if (e.contains(k)) {
      const auto s = labelOf(e[k]);
      if (!s.empty()) return s;
    }
  return {};
}

std::string plainKind(std::string kind) {
  std::replace(kind.begin(), kind.end(), '_', ' ');
  return kind;
}

// The words of a record event that is not a gain change (safety, plant news…).
std::string eventText(const json& e) {
  std::string what;
  for (const char* k : {"message", "what", "description", "detail", "cause", "text"})
    if (e.contains(k) && e[k].is_string() && !e[k].get<std::string>().empty()) {
      what = e[k].get<std::string>();
      break;
    }
  const std::string type = e.value("type", std::string());
  if (!type.empty()) what = plainKind(type) + (what.empty() ? "" : ": " + what);
  if (e.contains("joint") && e["joint"].is_number_integer() && e["joint"].get<int>() >= 0)
    what += (what.empty() ? "" : ", ") + std::string("joint ") + std::to_string(e["joint"].get<int>() + 1);
  if (e.contains("value") && e["value"].is_number() && e.contains("limit") && e["limit"].is_number())
    what += " (" + num(e["value"].get<double>()) + " against the limit " + num(e["limit"].get<double>()) + ")";
  if (e.contains("duration") && e["duration"].is_number() && e["duration"].get<double>() > 0)
    what += ", for " + num(e["duration"].get<double>()) + " s";
  return what.empty() ? plainKind(e.value("kind", std::string("event"))) : what;
}

}  // namespace

std::vector<RunEvent> collectEvents(const json& d, const lab::Scenario* scenario, double tEnd) {
  std::vector<RunEvent> out;
  // Gain changes (several at one instant share a tag) and the run's other events.
  const json events = d.value("events", json::array());
  std::vector<RunEvent> gains, others;
  for (const auto& e : events) {
    if (!e.is_object()) continue;
    RunEvent ev;
    ev.t = e.value("t", 0.0);
    if (isGainChange(e)) {
      ev.kind = "gain";
      ev.what = e.value("name", std::string()) + ": " + values(e.value("old", json())) + " → " + values(e["new"]);
      ev.who = whoOf(e);
      gains.push_back(ev);
    } else {
      ev.kind = e.value("kind", std::string("event"));
      ev.what = eventText(e);
      ev.who = whoOf(e);
      ev.strong = e.value("safety", false) || ev.kind == "safety" || ev.kind == "estop" || ev.kind == "emergency_stop";
      others.push_back(ev);
    }
  }
  for (const char* key : {"safety_events", "plant_events"}) {
    for (const auto& e : d.value(key, json::array())) {
      if (!e.is_object()) continue;
      RunEvent ev;
      ev.t = e.value("t", 0.0);
      ev.kind = e.value("kind", std::string(key == std::string("safety_events") ? "safety" : "plant"));
      ev.what = eventText(e);
      ev.strong = key == std::string("safety_events") || e.value("safety", false);
      others.push_back(ev);
    }
  }
  // The preset's plant changes and disturbance windows.
  std::vector<RunEvent> plant;
  if (scenario) {
    const json& raw = scenario->raw;
    for (const auto& c : raw.value("plant", json::object()).value("changes", json::array())) {
      RunEvent ev;
      ev.t = c.value("t", 0.0);
      ev.kind = "plant";
      ev.what = c.value("description", std::string("the plant's parameters change"));
      if (!c.contains("description")) {
        for (const char* k : {"scale", "set"}) {
          const json changed = c.value(k, json::object());
          for (const auto& [name, v] : changed.items())
            ev.what += std::string(ev.what.empty() ? "" : ", ") + name + (std::string(k) == "scale" ? " ×" : " = ") + values(v);
        }
      }
      plant.push_back(ev);
    }
    for (const auto& w : raw.value("disturbances", json::array())) {
      if (!w.contains("from") && !w.contains("to")) continue;  // acting the whole run: in the set-up table
      RunEvent ev;
      ev.t = w.value("from", 0.0);
      ev.tEnd = w.value("to", tEnd);
      ev.kind = "disturbance";
      ev.what = w.value("description", std::string("a disturbance torque acts"));
      plant.push_back(ev);
    }
  }
  auto byTime = [](const RunEvent& a, const RunEvent& b) { return a.t < b.t; };
  std::stable_sort(gains.begin(), gains.end(), byTime);
  std::stable_sort(plant.begin(), plant.end(), byTime);
  std::stable_sort(others.begin(), others.end(), byTime);
  int g = 0;
  for (std::size_t i = 0; i < gains.size(); ++i) {
    if (i == 0 || std::abs(gains[i].t - gains[i - 1].t) > 1e-12) ++g;
    gains[i].tag = "G" + std::to_string(g);
  }
  for (std::size_t i = 0; i < plant.size(); ++i) plant[i].tag = "P" + std::to_string(i + 1);
  int s = 0, o = 0;
  for (auto& e : others) e.tag = e.strong ? "S" + std::to_string(++s) : "E" + std::to_string(++o);
  out.insert(out.end(), gains.begin(), gains.end());
  out.insert(out.end(), plant.begin(), plant.end());
  out.insert(out.end(), others.begin(), others.end());
  std::stable_sort(out.begin(), out.end(), byTime);
  return out;
}

RunView makeView(const ReportRun& run, const lab::Scenario* scenario) {
  RunView v;
  v.run = &run;
  v.d = &run.detail;
  v.id = run.detail.value("id", 0LL);
  v.scenario = scenario;
  v.controller = ctrl::findController(run.detail.value("controller", std::string()));
  for (const auto& j : run.detail.value("joints", json::array()))
    v.joints.push_back(j.is_string() ? j.get<std::string>() : labelOf(j));
  for (const auto& a : metricEntries(run.detail).axes) v.axes.push_back(a.value("name", std::string()));
  if (v.axes.empty() && scenario && scenario->referenceSpace == ctrl::ReferenceSpace::task) v.axes = scenario->axisNames;
  v.rows = run.series ? (run.rows ? std::min(run.rows, run.series->published()) : run.series->published()) : 0;
  if (v.rows) {
    v.t0 = run.series->at(0, 0);
    v.t1 = run.series->at(v.rows - 1, 0);
  }
  if (v.t1 <= v.t0) v.t1 = v.t0 + std::max(run.detail.value("duration", 1.0), 1e-3);
  v.events = collectEvents(run.detail, scenario, v.t1);
  return v;
}

std::string RunView::channelUnit(const std::string& name) const {
  if (run->series) {
    const int i = run->series->channelIndex(name);
    if (i >= 0) return run->series->channels()[static_cast<std::size_t>(i)].unit;
  }
  for (const auto& c : d->value("channels", json::array()))
    if (c.value("name", std::string()) == name) return c.value("unit", std::string());
  return {};
}

std::pair<std::string, std::string> RunView::metricUnits(const json& entry, std::size_t i) const {
  std::string pos = entry.value("unit", std::string()), effort = entry.value("effort_unit", std::string());
  const std::string idx = std::to_string(i + 1);
  if (pos.empty()) pos = channelUnit("q" + idx);
  if (effort.empty()) effort = channelUnit("tau" + idx);
  return {pos, effort};
}

std::string RunView::controllerName() const {
  return controller ? controller->info.name : d->value("controller", std::string("unknown controller"));
}

std::string RunView::title() const { return "Run " + std::to_string(id) + ": " + controllerName(); }

}  // namespace rl::server::report
