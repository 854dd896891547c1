// Who ran it, when, with what; the author's notes; the grade; the arm's health.
#include "robustlab/server/build_info.hpp"
#include "sections.hpp"
#include "text.hpp"

namespace rl::server::report {

using nlohmann::json;

namespace {

std::string row(const std::string& key, const std::string& valueHtml) {
  return "<tr><th scope=\"row\">" + esc(key) + "</th><td>" + valueHtml + "</td></tr>";
}

// The first present, non-empty label among `keys`.
std::string field(const json& d, std::initializer_list<const char*> keys) {
  for (const char* k : keys)
    if (d.contains(k)) {
      const auto s = labelOf(d[k]);
      if (!s.empty()) return s;
    }
  return {};
}

std::string backendText(const RunView& v) {
  const std::string b = v.d->value("backend", std::string("sim"));
  if (b == "hardware") return "hardware: the real arm";
  std::string plant;
  if (v.scenario) {
    const std::string type = v.scenario->plantType;
    plant = type == "rigid_body" ? "rigid-body dynamics of the preset's model"
            : type == "bullet"   ? "Bullet physics on the arm's URDF"
            : type == "servo"    ? "model of the position-commanded servos"
                                 : type;
  }
  return "simulation" + (plant.empty() ? std::string() : " (" + plant + ")");
}

// A flat key/value rendering of a JSON object (nested objects as "a.b").
void flatten(const json& j, const std::string& prefix, std::string& out) {
  for (const auto& [k, x] : j.items()) {
    const std::string key = prefix.empty() ? k : prefix + "." + k;
    if (x.is_object()) flatten(x, key, out);
    else if (x.is_array() && !x.empty() && x.front().is_object()) continue;  // lists of records: not a health figure
    else out += row(key, esc(x.is_string() ? x.get<std::string>() : values(x)));
  }
}

}  // namespace

std::string summarySection(const RunView& v, const ReportOptions& opt) {
  const json& d = *v.d;
  std::string t = "<table class=\"kv summary\"><tbody>";
  t += row("Run", std::to_string(v.id) + " — preset <b>" + esc(d.value("scenario", std::string())) + "</b>, controller <b>" +
                      esc(d.value("controller", std::string())) + "</b>");
  if (auto s = field(d, {"owner", "user", "run_by"}); !s.empty()) t += row("Run by", esc(s));
  if (auto s = field(d, {"course"}); !s.empty()) t += row("Course", esc(s));
  if (auto s = field(d, {"class"}); !s.empty()) t += row("Class", esc(s));
  if (auto s = field(d, {"exercise"}); !s.empty()) t += row("Exercise", esc(s));
  if (auto s = field(d, {"task"}); !s.empty()) t += row("Task", esc(s));
  if (d.contains("tags") && d["tags"].is_array() && !d["tags"].empty()) {
    std::string tags;
    for (const auto& x : d["tags"]) tags += (tags.empty() ? "" : ", ") + labelOf(x);
    t += row("Tags", esc(tags));
  }
  std::string when = "started " + esc(readableTime(d.value("created_at", std::string())));
  if (d.contains("ended_at") && d["ended_at"].is_string()) when += ", ended " + esc(readableTime(d["ended_at"].get<std::string>()));
  t += row("Date", when);
  const std::string status = d.value("status", std::string());
  std::string st = "<span class=\"" + std::string(statusIsBad(status) ? "status-bad" : "") + "\">" + esc(statusWords(status)) + "</span>";
  if (d.contains("end") && d["end"].is_object()) {
    const auto& e = d["end"];
    const std::string cause = e.value("cause", std::string());
    st += " at t = " + num(e.value("t", 0.0)) + " s" + (cause.empty() ? "" : ": " + esc(cause));
  }
  t += row("Status", st);
  t += row("Backend", esc(backendText(v)));
  std::string mode = esc(d.value("mode", std::string()));
  if (d.value("mode", std::string()) == "realtime" && d.contains("speed")) mode += " at " + num(d.value("speed", 1.0)) + "× speed";
  t += row("Run settings", mode + "; duration " + num(d.value("duration", 0.0)) + " s; control period Ts = " +
                                num(d.value("Ts", 0.0) * 1e3, 6) + " ms; noise seed " + std::to_string(d.value("seed", 0ULL)) +
                                "; " + std::to_string(d.value("samples", 0LL)) + " samples");
  std::string sw = "labd " + esc(std::string(labdVersion())) + ", revision " + esc(std::string(gitRevision())) +
                   " (made this report)";
  if (auto s = field(d, {"labd", "software", "labd_version"}); !s.empty()) sw = "run recorded by labd " + esc(s) + "; " + sw;
  t += row("Software", sw);
  t += row("Report date", esc(readableTime(opt.generatedAt.empty() ? isoNowUtc() : opt.generatedAt)));
  return "<h2>Summary</h2>" + t + "</tbody></table>";
}

std::string notesSection(const RunView& v) {
  const json& d = *v.d;
  std::string notes;
  for (const char* k : {"report_notes", "notes"})
    if (d.contains(k) && d[k].is_string()) {
      notes = d[k].get<std::string>();
      break;
    }
  if (notes.find_first_not_of(" \t\r\n") == std::string::npos) return {};
  return "<h2>Notes</h2><div class=\"notes\">" + esc(notes) + "</div>";
}

std::string gradeSection(const RunView& v) {
  const json& d = *v.d;
  if (!d.contains("grade") || d["grade"].is_null()) return {};
  const json& g = d["grade"];
  std::string out = "<h2>Grade</h2>";
  if (g.is_number() || g.is_string()) return out + "<p>" + esc(values(g)) + "</p>";
  if (!g.is_object()) return {};
  std::string head;
  const json score = g.contains("score") ? g["score"] : g.value("points", json());
  const json max = g.contains("max") ? g["max"] : g.value("out_of", g.value("max_points", json()));
  if (!score.is_null()) head += "<b>" + esc(values(score)) + "</b>" + (max.is_null() ? "" : " of " + esc(values(max)));
  if (g.contains("passed") && g["passed"].is_boolean()) head += std::string(head.empty() ? "" : " — ") + (g["passed"].get<bool>() ? "passed" : "not passed");
  if (auto s = g.value("verdict", std::string()); !s.empty()) head += (head.empty() ? "" : " — ") + esc(s);
  if (auto s = labelOf(g.value("exercise", json())); !s.empty()) head += " (exercise " + esc(s) + ")";
  if (!head.empty()) out += "<p>" + head + "</p>";
  for (const char* listKey : {"criteria", "items", "checks"}) {
    const json list = g.value(listKey, json::array());
    if (!list.is_array() || list.empty()) continue;
    out += "<table class=\"wide\"><thead><tr><th>criterion</th><th class=\"num\">points</th><th>result</th><th>detail</th></tr></thead><tbody>";
    for (const auto& c : list) {
      if (!c.is_object()) continue;
      std::string pts = c.contains("points") ? values(c["points"]) : c.contains("score") ? values(c["score"]) : "";
      if (c.contains("max")) pts += " / " + values(c["max"]);
      std::string res = c.contains("passed") && c["passed"].is_boolean() ? (c["passed"].get<bool>() ? "met" : "not met") : "";
      std::string detail = c.value("detail", c.value("message", std::string()));
      if (c.contains("measured") && c["measured"].is_number())
        detail = "measured " + num(c["measured"].get<double>()) + (detail.empty() ? "" : "; " + detail);
      out += "<tr><td>" + esc(labelOf(c).empty() ? c.value("metric", std::string()) : labelOf(c)) + "</td><td class=\"num\">" +
             esc(pts) + "</td><td>" + esc(res) + "</td><td>" + esc(detail) + "</td></tr>";
    }
    out += "</tbody></table>";
    break;
  }
  if (auto s = g.value("submitted_at", std::string()); !s.empty())
    out += "<p>Submitted " + esc(readableTime(s)) + (g.value("late", false) ? ", after the deadline" : "") + ".</p>";
  if (g.contains("override") && g["override"].is_object()) {
    const json& o = g["override"];
    out += "<p>The instructor" + (o.value("by", std::string()).empty() ? std::string() : " (" + esc(o.value("by", std::string())) + ")") +
           " set the points to " + esc(values(o.value("points", json()))) + " (the grader gave " + esc(values(o.value("graded", json()))) +
           "): " + esc(o.value("comment", std::string())) + "</p>";
  }
  for (const auto& n : g.value("notes", json::array()))
    if (n.is_string() && !n.get<std::string>().empty()) out += "<p>Note: " + esc(n.get<std::string>()) + ".</p>";
  if (auto s = g.value("feedback", std::string()); !s.empty()) out += "<p>" + esc(s) + "</p>";
  return out;
}

std::string hardwareSection(const RunView& v) {
  const json& d = *v.d;
  const bool hw = d.value("backend", std::string()) == "hardware";
  const json h = d.contains("hardware") && d["hardware"].is_object() ? d["hardware"] : json::object();
  if (!hw && h.empty()) return {};
  std::string out = "<h2>The arm</h2>";
  if (h.empty()) return out + "<p>The run drove the real arm. Its bus health was not recorded with the run.</p>";
  std::string rows;
  flatten(h, "", rows);
  out += "<p>Bus health and state of the arm as recorded with the run; safety events are in the events table.</p>";
  return out + "<table class=\"kv\"><tbody>" + rows + "</tbody></table>";
}

std::string footer(const ReportOptions& opt, const std::string& extra) {
  return "<footer>Made by RobustLab labd " + esc(std::string(labdVersion())) + " (revision " +
         esc(std::string(gitRevision())) + ") on " + esc(readableTime(opt.generatedAt.empty() ? isoNowUtc() : opt.generatedAt)) +
         ". " + extra + "</footer>";
}

}  // namespace rl::server::report
