// The figures of a report, generic over the run's channel groups: a group
// with a reference group (q with q_d, x with x_d) is drawn per joint against
// its reference; other groups (e, τ, e_x, force, …) with their joints
// overlaid; the controller's signals by kind (s1, s2 … in one figure).
// Diagnostic channels (true state, velocity estimates) are left to the exports.
#include "sections.hpp"
#include "svg_plot.hpp"
#include "text.hpp"

#include <algorithm>
#include <map>
#include <set>

namespace rl::server::report {

using nlohmann::json;

namespace {

struct FigureLine {
  std::string channel, label;
  bool reference = false;
};

struct FigurePlan {
  std::string key, caption, quantity, unit;
  std::vector<FigureLine> lines;
};

const std::set<std::string>& diagnosticGroups() {
  static const std::set<std::string> s = {"time", "q_true", "dq", "dq_true", "dq_d"};
  return s;
}

std::string groupCaption(const std::string& group) {
  static const std::map<std::string, std::string> m = {
      {"q", "Joint positions q"},
      {"e", "Tracking error e = q − q_d"},
      {"tau", "Applied torque τ (after the actuator limit)"},
      {"x", "Tool position x"},
      {"e_x", "Task-space error e_x = x − x_d"},
      {"force", "Contact force"},
  };
  auto it = m.find(group);
  return it == m.end() ? group : it->second;
}

// "sliding variable s = ė + Λe (2.35), joint 1" → "sliding variable s = ė + Λe (2.35)".
std::string baseDescription(const lab::Channel& c) {
  std::string d = c.description.empty() ? c.name : c.description;
  const auto p = d.rfind(", joint ");
  if (p != std::string::npos) d.erase(p);
  return d;
}

std::string jointSuffix(const std::vector<std::string>& joints, int j, const char* plain = "q") {
  if (j < 0 || static_cast<std::size_t>(j) >= joints.size()) return {};
  const auto& n = joints[static_cast<std::size_t>(j)];
  std::string plainName = plain;  // (appending: GCC 12's -Wrestrict misfires on "q" + std::string)
  plainName += std::to_string(j + 1);
  if (n == plainName) return {};
  return " (" + n + ")";
}

// The task-space groups: their index is an axis of the tool position, not a joint.
bool taskGroup(const std::string& g) { return g == "x" || g == "x_d" || g == "e_x" || g == "force"; }

// " (q1)" for joints, " (x)" for axes, as the run names them.
struct Names {
  const std::vector<std::string>& joints;
  const std::vector<std::string>& axes;
  std::string of(const lab::Channel& c) const {
    return taskGroup(c.group) ? jointSuffix(axes, c.joint, "x") : jointSuffix(joints, c.joint);
  }
};

std::string joinNames(const std::vector<FigureLine>& lines) {
  std::string out;
  for (const auto& l : lines) out += (out.empty() ? "" : ", ") + l.channel;
  return out;
}

// The figures of a recorder's layout. perJoint: one figure per joint for every group (comparisons).
std::vector<FigurePlan> planFigures(const lab::Recorder& rec, const Names& names, bool perJoint) {
  const auto& ch = rec.channels();
  std::vector<std::string> groups;
  for (const auto& c : ch)
    if (std::find(groups.begin(), groups.end(), c.group) == groups.end()) groups.push_back(c.group);
  auto hasGroup = [&](const std::string& g) { return std::find(groups.begin(), groups.end(), g) != groups.end(); };
  std::set<std::string> references;
  for (const auto& g : groups)
    if (hasGroup(g + "_d")) references.insert(g + "_d");
  std::vector<FigurePlan> out;
  for (const auto& g : groups) {
    if (diagnosticGroups().count(g) || references.count(g)) continue;
    std::vector<const lab::Channel*> members;
    for (const auto& c : ch)
      if (c.group == g) members.push_back(&c);
    if (g == "signal") {
      // By kind: the same description and unit across joints.
      std::vector<std::pair<std::string, FigurePlan>> kinds;
      for (const auto* c : members) {
        const std::string key = c->joint >= 0 ? baseDescription(*c) + "|" + c->unit : c->name;
        auto it = std::find_if(kinds.begin(), kinds.end(), [&](const auto& k) { return k.first == key; });
        if (it == kinds.end() || perJoint) {
          FigurePlan p;
          p.key = "signal:" + (perJoint ? c->name : key);
          p.caption = "Controller signal: " + baseDescription(*c) + (perJoint && c->joint >= 0 ? ", joint " + std::to_string(c->joint + 1) : "");
          p.unit = c->unit;
          kinds.emplace_back(key, p);
          it = kinds.end() - 1;
        }
        it->second.lines.push_back({c->name, c->name + names.of(*c)});
      }
      for (auto& [k, p] : kinds) {
        p.quantity = joinNames(p.lines);
        out.push_back(std::move(p));
      }
      continue;
    }
    const bool withRef = hasGroup(g + "_d");
    if (withRef || perJoint) {
      for (const auto* c : members) {
        FigurePlan p;
        p.key = g + ":" + std::to_string(c->joint);
        p.unit = c->unit;
        const std::string jn = c->joint < 0 ? c->name
                               : (taskGroup(g) ? "Axis " : "Joint ") + std::to_string(c->joint + 1) + names.of(*c);
        p.lines.push_back({c->name, c->name + (withRef ? " measured" : "")});
        if (withRef) {
          std::string ref;
          for (const auto& r : ch)
            if (r.group == g + "_d" && r.joint == c->joint) {
              p.lines.push_back({r.name, r.name + " reference", true});
              ref = r.name;
            }
          const std::string noun = g == "q" ? "position" : g == "x" ? "tool position" : groupCaption(g);
          p.caption = jn + ": " + noun + " " + c->name +
                      " and its reference " + ref;
        } else {
          p.caption = groupCaption(g) + ", " + (c->joint >= 0 ? jn : c->name);
        }
        p.quantity = joinNames(p.lines);
        out.push_back(std::move(p));
      }
      continue;
    }
    // Joints overlaid, split by unit (a cart's m beside a pendulum's rad).
    std::vector<std::string> units;
    for (const auto* c : members)
      if (std::find(units.begin(), units.end(), c->unit) == units.end()) units.push_back(c->unit);
    for (const auto& u : units) {
      FigurePlan p;
      p.key = g + ":" + u;
      p.unit = u;
      p.caption = groupCaption(g);
      for (const auto* c : members)
        if (c->unit == u) p.lines.push_back({c->name, c->name + names.of(*c)});
      p.quantity = joinNames(p.lines);
      out.push_back(std::move(p));
    }
  }
  return out;
}

std::vector<PlotMarker> markersOf(const std::vector<RunEvent>& events, bool plantOnly) {
  std::vector<PlotMarker> out;
  for (const auto& e : events) {
    if (plantOnly && e.tag.front() != 'P') continue;
    if (!out.empty() && out.back().tag == e.tag && out.back().t == e.t) continue;  // one line per gain-change instant
    out.push_back({e.t, e.tag, e.strong});
    if (e.tEnd >= 0) out.push_back({e.tEnd, e.tag + " end", false});
  }
  return out;
}

std::string figureHtml(int number, const FigurePlan& p, const PlotSpec& spec, const std::string& note) {
  return "<figure data-figure=\"" + esc(p.key) + "\">" + svgPlot(spec) + "<figcaption><b>Figure " + std::to_string(number) +
         ".</b> " + txt(p.caption) + " [" + esc(p.unit) + "]." + note + "</figcaption></figure>\n";
}

// Line styles of the runs of a comparison; style 5 (black, dashed) is the reference's.
int runStyle(std::size_t k) {
  constexpr int styles[] = {0, 1, 2, 3, 4, 6, 7, 8};
  return styles[k % 8];
}

std::string markerNote(const std::vector<PlotMarker>& m) {
  return m.empty() ? "" : " Vertical lines: the events of the table above.";
}

}  // namespace

std::string plotsSection(const RunView& v) {
  std::string out = "<h2>Plots</h2>";
  if (!v.run->series || v.rows < 2) return out + "<p>Too few samples to plot.</p>";
  const auto& rec = *v.run->series;
  const auto markers = markersOf(v.events, false);
  int n = 0;
  for (const auto& p : planFigures(rec, Names{v.joints, v.axes}, false)) {
    PlotSpec spec;
    spec.id = std::string("r") + std::to_string(v.id) + "-" + std::to_string(n);
    spec.quantity = p.quantity;
    spec.unit = p.unit;
    spec.t0 = v.t0;
    spec.t1 = v.t1;
    spec.markers = markers;
    int style = 0;
    for (const auto& l : p.lines) {
      const int c = rec.channelIndex(l.channel);
      if (c < 0) continue;
      spec.lines.push_back(decimatedLine(rec, static_cast<std::size_t>(c), v.rows, l.label, l.reference ? 5 : style++));
    }
    out += figureHtml(++n, p, spec, markerNote(markers));
  }
  out += "<p class=\"small muted\">Each line keeps the smallest and largest sample of every one of 500 intervals of the "
         "run, so no peak is lost; the samples themselves are in the CSV, JSON and MATLAB exports.</p>";
  return out;
}

std::string comparePlotsSection(const std::vector<RunView>& runs) {
  std::string out = "<h2>Plots</h2>";
  if (runs.empty() || !runs.front().run->series || runs.front().rows < 2) return out + "<p>Too few samples to plot.</p>";
  const auto& first = runs.front();
  double t0 = first.t0, t1 = first.t1;
  for (const auto& r : runs) t0 = std::min(t0, r.t0), t1 = std::max(t1, r.t1);
  const auto markers = markersOf(first.events, true);
  int n = 0;
  for (const auto& p : planFigures(*first.run->series, Names{first.joints, first.axes}, true)) {
    PlotSpec spec;
    spec.id = "c-" + std::to_string(n);
    spec.quantity = p.quantity;
    spec.unit = p.unit;
    spec.t0 = t0;
    spec.t1 = t1;
    spec.markers = markers;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const auto& r = runs[k];
      if (!r.run->series) continue;
      for (const auto& l : p.lines) {
        if (l.reference && k > 0) continue;  // one reference, the first run's
        const int c = r.run->series->channelIndex(l.channel);
        if (c < 0) continue;
        const std::string label = l.reference ? l.channel + " reference" : "run " + std::to_string(r.id) + " (" +
                                                                              r.d->value("controller", std::string()) + ")";
        spec.lines.push_back(decimatedLine(*r.run->series, static_cast<std::size_t>(c), r.rows, label,
                                           l.reference ? 5 : runStyle(k)));
      }
    }
    out += figureHtml(++n, p, spec, markers.empty() ? "" : " Vertical lines: the preset's plant changes (events P).");
  }
  return out;
}

}  // namespace rl::server::report
