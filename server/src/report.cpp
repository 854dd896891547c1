#include "robustlab/server/report.hpp"

#include "robustlab/lab/output.hpp"
#include "robustlab/server/frames.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace rl::server {

using nlohmann::json;

namespace {

constexpr const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};

std::string num(double v, int precision = 4) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream os;
  if (v != 0 && (std::abs(v) >= 1e4 || std::abs(v) < 1e-3)) os << std::scientific << std::setprecision(precision) << v;
  else os << std::fixed << std::setprecision(precision) << v;
  return os.str();
}

std::string valuesText(const json& v) {
  if (v.is_number()) return lab::formatNumber(v.get<double>());
  if (!v.is_array()) return htmlEscape(dumpJson(v));
  std::string out;
  for (const auto& x : v) out += (out.empty() ? "" : ", ") + (x.is_number() ? lab::formatNumber(x.get<double>()) : std::string("–"));
  return v.size() == 1 ? out : "[" + out + "]";
}

struct Line {
  std::string label;
  const lab::Recorder* rec;
  std::size_t channel;
  std::size_t rows;
};

// One plot: lines over time, min–max decimated to the plot width.
std::string svgPlot(const std::string& title, const std::string& unit, const std::vector<Line>& lines,
                    const std::vector<double>& eventTimes) {
  const double W = 760, H = 220, L = 64, R = 12, T = 24, B = 32;
  double t0 = 0, t1 = 0, y0 = INFINITY, y1 = -INFINITY;
  std::vector<std::vector<std::size_t>> keep;
  for (const auto& l : lines) {
    keep.push_back(l.rows ? minMaxRows(*l.rec, l.channel, 0, l.rows, 400) : std::vector<std::size_t>{});
    if (l.rows) t1 = std::max(t1, l.rec->at(l.rows - 1, 0));
    for (auto r : keep.back()) {
      const double v = l.rec->at(r, l.channel);
      if (std::isfinite(v)) {
        y0 = std::min(y0, v);
        y1 = std::max(y1, v);
      }
    }
  }
  if (!(y1 >= y0)) y0 = -1, y1 = 1;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  if (t1 <= t0) t1 = t0 + 1;
  auto X = [&](double t) { return L + (t - t0) / (t1 - t0) * (W - L - R); };
  auto Y = [&](double v) { return T + (y1 - v) / (y1 - y0) * (H - T - B); };
  std::ostringstream os;
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " "
     << H << "\" font-family=\"sans-serif\" font-size=\"11\">";
  os << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << W - L - R << "\" height=\"" << H - T - B
     << "\" fill=\"#fff\" stroke=\"#999\"/>";
  os << "<text x=\"" << L << "\" y=\"15\" font-size=\"13\" font-weight=\"bold\">" << htmlEscape(title) << " ["
     << htmlEscape(unit) << "]</text>";
  for (int i = 0; i <= 4; ++i) {
    const double v = y0 + (y1 - y0) * i / 4.0, t = t0 + (t1 - t0) * i / 4.0;
    os << "<line x1=\"" << L << "\" x2=\"" << W - R << "\" y1=\"" << Y(v) << "\" y2=\"" << Y(v) << "\" stroke=\"#eee\"/>";
    os << "<text x=\"" << L - 4 << "\" y=\"" << Y(v) + 4 << "\" text-anchor=\"end\">" << num(v, 3) << "</text>";
    os << "<text x=\"" << X(t) << "\" y=\"" << H - B + 14 << "\" text-anchor=\"middle\">" << num(t, 2) << "</text>";
  }
  os << "<text x=\"" << W - R << "\" y=\"" << H - 4 << "\" text-anchor=\"end\">t [s]</text>";
  for (double te : eventTimes)
    os << "<line x1=\"" << X(te) << "\" x2=\"" << X(te) << "\" y1=\"" << T << "\" y2=\"" << H - B
       << "\" stroke=\"#888\" stroke-dasharray=\"4 3\"/>";
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const auto& l = lines[k];
    os << "<polyline fill=\"none\" stroke-width=\"1.3\" stroke=\"" << kColors[k % 8] << "\" points=\"";
    for (auto r : keep[k]) {
      const double v = l.rec->at(r, l.channel);
      if (std::isfinite(v)) os << static_cast<float>(X(l.rec->at(r, 0))) << "," << static_cast<float>(Y(v)) << " ";
    }
    os << "\"/>";
    os << "<text x=\"" << L + 8 + 110 * static_cast<double>(k) << "\" y=\"" << T + 14 << "\" fill=\"" << kColors[k % 8] << "\">"
       << htmlEscape(l.label) << "</text>";
  }
  os << "</svg>";
  return os.str();
}

std::string head(const std::string& title) {
  return "<!doctype html><html><head><meta charset=\"utf-8\"><title>" + htmlEscape(title) +
         "</title><style>body{font-family:sans-serif;max-width:60em;margin:2em auto;color:#222}"
         "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}"
         "th{background:#f4f4f4}td.l,th.l{text-align:left}.ok{color:#2a7}.bad{color:#c22}</style></head><body>";
}

std::string scenarioBlock(const lab::Scenario* s, const json& d) {
  std::string out = "<h2>Scenario</h2><p><b>" + htmlEscape(d.value("scenario", "")) + "</b>";
  if (s) out += " — " + htmlEscape(s->title) + " (" + htmlEscape(s->thesis) + ")</p><p>" + htmlEscape(s->description);
  out += "</p>";
  return out;
}

std::string paramsTable(const json& d) {
  std::string out = "<table><tr><th class=l>parameter</th><th class=l>value at start</th></tr>";
  const json params = d.value("params", json::object());
  for (const auto& [k, v] : params.items())
    out += "<tr><td class=l>" + htmlEscape(k) + "</td><td class=l>" + valuesText(v) + "</td></tr>";
  return out + "</table>";
}

std::string eventsTable(const json& d) {
  const json ev = d.value("events", json::array());
  if (ev.empty()) return "<p>No gain changes during the run.</p>";
  std::string out = "<table><tr><th>t [s]</th><th class=l>parameter</th><th class=l>old</th><th class=l>new</th></tr>";
  for (const auto& e : ev)
    out += "<tr><td>" + num(e.value("t", 0.0)) + "</td><td class=l>" + htmlEscape(e.value("name", "")) + "</td><td class=l>" +
           valuesText(e.value("old", json())) + "</td><td class=l>" + valuesText(e.value("new", json())) + "</td></tr>";
  return out + "</table>";
}

std::string conditionsTable(const json& d) {
  const json cs = d.value("conditions", json::array());
  if (cs.empty()) return "<p>The controller states no stability conditions.</p>";
  std::string out = "<table><tr><th class=l>condition</th><th class=l>equation</th><th>margin</th><th class=l>holds</th><th class=l>evaluated with</th></tr>";
  for (const auto& c : cs) {
    const bool holds = c.value("holds", false);
    out += "<tr><td class=l>" + htmlEscape(c.value("statement", "")) + "</td><td class=l>" + htmlEscape(c.value("equation", "")) +
           "</td><td>" + num(c.value("margin", 0.0)) + "</td><td class=l><span class=" + (holds ? "ok>yes" : "bad>no") +
           "</span></td><td class=l>" + htmlEscape(c.value("detail", "")) + "</td></tr>";
  }
  return out + "</table>";
}

std::string metricValue(const json& joint, const std::string& name) {
  const json m = joint.value("metrics", json::object());
  if (!m.contains(name) || !m[name].is_number()) return "–";
  return num(m[name].get<double>());
}

std::vector<double> eventTimesOf(const json& d) {
  std::vector<double> t;
  for (const auto& e : d.value("events", json::array())) t.push_back(e.value("t", 0.0));
  return t;
}

}  // namespace

std::string htmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::vector<std::size_t> minMaxRows(const lab::Recorder& rec, std::size_t channel, std::size_t first, std::size_t last,
                                    std::size_t buckets) {
  std::vector<std::size_t> out;
  const std::size_t n = last > first ? last - first : 0;
  if (n <= 2 * buckets) {
    for (std::size_t r = first; r < last; ++r) out.push_back(r);
    return out;
  }
  for (std::size_t i = 0; i < buckets; ++i) {
    const std::size_t lo = first + n * i / buckets, hi = first + n * (i + 1) / buckets;
    if (lo >= hi) continue;
    std::size_t iMin = lo, iMax = lo;
    for (std::size_t r = lo; r < hi; ++r) {
      if (rec.at(r, channel) < rec.at(iMin, channel)) iMin = r;
      if (rec.at(r, channel) > rec.at(iMax, channel)) iMax = r;
    }
    out.push_back(std::min(iMin, iMax));
    if (iMin != iMax) out.push_back(std::max(iMin, iMax));
  }
  return out;
}

std::string runReportHtml(const ReportRun& run, const lab::Scenario* scenario) {
  const json& d = run.detail;
  const auto& rec = *run.series;
  const std::size_t rows = rec.published();
  const std::string title = "RobustLab run " + std::to_string(d.value("id", 0LL)) + " — " + d.value("controller", "");
  std::string out = head(title) + "<h1>" + htmlEscape(title) + "</h1>";
  out += "<p>Status <b>" + htmlEscape(d.value("status", "")) + "</b>";
  if (d.contains("end") && d["end"].is_object()) out += " at t = " + num(d["end"].value("t", 0.0)) + " s (" + htmlEscape(d["end"].value("cause", "")) + ")";
  out += "; mode " + htmlEscape(d.value("mode", "")) + ", seed " + std::to_string(d.value("seed", 0ULL)) + ", duration " +
         num(d.value("duration", 0.0)) + " s, Ts = " + lab::formatNumber(d.value("Ts", 0.0)) + " s; started " +
         htmlEscape(d.value("created_at", "")) + ".</p>";
  out += scenarioBlock(scenario, d);
  out += "<h2>Gains</h2>" + paramsTable(d) + "<h2>Gain changes</h2>" + eventsTable(d);
  out += "<h2>Metrics</h2>";
  const json metrics = d.value("metrics", json());
  if (metrics.is_array() && !metrics.empty()) {
    out += "<table><tr><th class=l>metric</th>";
    for (const auto& j : metrics) out += "<th>" + htmlEscape(j.value("name", "")) + "</th>";
    out += "</tr>";
    for (const auto& name : lab::metricNames()) {
      out += "<tr><td class=l>" + htmlEscape(name) + "</td>";
      for (const auto& j : metrics) out += "<td>" + metricValue(j, name) + "</td>";
      out += "</tr>";
    }
    out += "</table>";
  } else {
    out += "<p>No metrics yet (the run has not ended).</p>";
  }
  out += "<h2>Stability conditions (starting gains)</h2>" + conditionsTable(d);
  out += "<h2>Plots</h2>";
  const auto events = eventTimesOf(d);
  for (const char* group : {"q", "e", "tau"}) {
    for (std::size_t c = 0; c < rec.channelCount(); ++c) {
      const auto& ch = rec.channels()[c];
      if (ch.group != group) continue;
      std::vector<Line> lines = {{ch.name, &rec, c, rows}};
      if (ch.group == "q") {
        const int ref = rec.channelIndex(sim::indexedName("qd", ch.joint + 1));
        if (ref >= 0) lines.push_back({rec.channels()[static_cast<std::size_t>(ref)].name + " (reference)", &rec, static_cast<std::size_t>(ref), rows});
      }
      out += "<div>" + svgPlot(ch.description.empty() ? ch.name : ch.description, ch.unit, lines, events) + "</div>";
    }
  }
  out += "<p style=\"color:#888\">Dashed lines: gain changes. Plots are min–max decimated to 400 buckets.</p></body></html>";
  return out;
}

std::string compareReportHtml(const std::vector<ReportRun>& runs, const lab::Scenario* scenario) {
  std::string ids;
  for (const auto& r : runs) ids += (ids.empty() ? "" : ", ") + std::to_string(r.detail.value("id", 0LL));
  const std::string title = "RobustLab comparison of runs " + ids;
  std::string out = head(title) + "<h1>" + htmlEscape(title) + "</h1>";
  if (!runs.empty()) out += scenarioBlock(scenario, runs.front().detail);
  out += "<h2>Runs</h2><table><tr><th>id</th><th class=l>scenario</th><th class=l>controller</th><th class=l>status</th><th class=l>gains</th><th>gain changes</th></tr>";
  for (const auto& r : runs) {
    std::string gains;
    const json params = r.detail.value("params", json::object());
    for (const auto& [k, v] : params.items()) gains += htmlEscape(k) + "=" + valuesText(v) + " ";
    out += "<tr><td>" + std::to_string(r.detail.value("id", 0LL)) + "</td><td class=l>" + htmlEscape(r.detail.value("scenario", "")) +
           "</td><td class=l>" + htmlEscape(r.detail.value("controller", "")) + "</td><td class=l>" +
           htmlEscape(r.detail.value("status", "")) + "</td><td class=l>" + gains + "</td><td>" +
           std::to_string(r.detail.value("events", json::array()).size()) + "</td></tr>";
  }
  out += "</table><h2>Metrics</h2><table><tr><th class=l>metric</th>";
  std::size_t joints = 0;
  for (const auto& r : runs) {
    const json m = r.detail.value("metrics", json());
    if (!m.is_array()) continue;
    joints = std::max(joints, m.size());
    for (const auto& j : m)
      out += "<th>run " + std::to_string(r.detail.value("id", 0LL)) + " " + htmlEscape(j.value("name", "")) + "</th>";
  }
  out += "</tr>";
  for (const auto& name : lab::metricNames()) {
    out += "<tr><td class=l>" + htmlEscape(name) + "</td>";
    for (const auto& r : runs) {
      const json m = r.detail.value("metrics", json());
      if (!m.is_array()) continue;
      for (const auto& j : m) out += "<td>" + metricValue(j, name) + "</td>";
    }
    out += "</tr>";
  }
  out += "</table><h2>Stability conditions</h2>";
  for (const auto& r : runs)
    out += "<h3>Run " + std::to_string(r.detail.value("id", 0LL)) + "</h3>" + conditionsTable(r.detail);
  out += "<h2>Plots</h2>";
  if (!runs.empty()) {
    const auto& first = *runs.front().series;
    for (const char* group : {"q", "e", "tau"}) {
      for (std::size_t c = 0; c < first.channelCount(); ++c) {
        const auto& ch = first.channels()[c];
        if (ch.group != group) continue;
        std::vector<Line> lines;
        for (const auto& r : runs) {
          const int k = r.series->channelIndex(ch.name);
          if (k >= 0)
            lines.push_back({"run " + std::to_string(r.detail.value("id", 0LL)), r.series, static_cast<std::size_t>(k),
                             r.series->published()});
        }
        out += "<div>" + svgPlot(ch.description.empty() ? ch.name : ch.description, ch.unit, lines, {}) + "</div>";
      }
    }
  }
  return out + "</body></html>";
}

}  // namespace rl::server
