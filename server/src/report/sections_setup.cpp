// The preset, its set-up (plant, nominal model, sensing, timing), and the
// controller: its law as its header states it and its gains.
#include "sections.hpp"
#include "text.hpp"

#include <cmath>
#include <map>

namespace rl::server::report {

using nlohmann::json;

namespace {

std::string row(const std::string& key, const std::string& valueHtml) {
  return "<tr><th scope=\"row\">" + esc(key) + "</th><td>" + valueHtml + "</td></tr>";
}

// A preset value in words: numbers exactly, lists joined, objects as "k = v".
std::string valueText(const json& v) {
  if (v.is_object()) {
    std::string out;
    for (const auto& [k, x] : v.items()) out += (out.empty() ? "" : ", ") + k + " = " + valueText(x);
    return out;
  }
  if (v.is_array()) {
    std::string out;
    for (const auto& x : v) out += (out.empty() ? "" : ", ") + valueText(x);
    return "[" + out + "]";
  }
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  return values(v);
}

std::string seconds(double s) {
  if (s > 0 && s < 0.1) return num(s * 1e3, 6) + " ms";
  return exact(s) + " s";
}

const std::map<std::string, std::string>& plantKeyNames() {
  static const std::map<std::string, std::string> m = {
      {"integrator", "integrator"}, {"dt", "integration step"}, {"friction", "joint friction"},
      {"torque_limit", "actuator limit"}, {"servo", "servo type"}, {"servo_kp", "servo position gain"},
      {"converter_kp", "torque converter gain"}, {"substep", "servo model step"}, {"walls", "environment"},
      {"params", "parameters (true plant)"}};
  return m;
}

std::string plantTypeText(const std::string& type) {
  if (type == "rigid_body") return "rigid-body dynamics (analytic model)";
  if (type == "bullet") return "Bullet physics on the arm's URDF";
  if (type == "servo") return "position-commanded servos with their internal loop";
  return type;
}

}  // namespace

std::string presetSection(const lab::Scenario* s, const std::string& scenarioId) {
  if (!s) return "<h2>Experiment</h2><p>Preset <b>" + esc(scenarioId) + "</b> (not in this labd's presets; its set-up cannot be shown).</p>";
  std::string out = "<h2>Experiment</h2><p><b>" + txt(s->title) + "</b> (preset <code>" + esc(s->id) + "</code>)</p>";
  if (!s->thesis.empty()) out += "<p>Thesis reference: " + txt(s->thesis) + ".</p>";
  if (!s->description.empty()) out += "<p>" + txt(s->description) + "</p>";
  if (!s->claims.empty()) {
    out += "<p>What the thesis reports for this experiment:</p><ul>";
    for (const auto& c : s->claims) out += "<li>" + txt(c) + "</li>";
    out += "</ul>";
  }
  return out;
}

std::string setupSection(const lab::Scenario* s, const RunView* v) {
  if (!s) return {};
  const json& raw = s->raw;
  std::string t = "<table class=\"kv wide\"><tbody>";
  const json plant = raw.value("plant", json::object());
  std::string model = plantTypeText(plant.value("type", std::string()));
  if (plant.contains("model")) model += ", model <code>" + esc(plant.value("model", std::string())) + "</code>";
  if (v && v->d->value("backend", std::string()) == "hardware") model = "the real arm (the preset's simulation model: " + model + ")";
  t += row("Plant", model);
  for (const auto& [k, x] : plant.items()) {
    if (k == "type" || k == "model" || k == "changes") continue;
    auto it = plantKeyNames().find(k);
    std::string val = k == "dt" || k == "substep" ? seconds(x.is_number() ? x.get<double>() : 0.0) : valueText(x);
    if (k == "integrator") val = x.is_string() && x.get<std::string>() == "rk4" ? "Runge–Kutta 4" : valueText(x);
    t += row("plant: " + (it == plantKeyNames().end() ? k : it->second), esc(val));
  }
  for (const auto& c : plant.value("changes", json::array()))
    t += row("plant: parameter change", txt("at t = " + exact(c.value("t", 0.0)) + " s: " +
                                       c.value("description", valueText(c.value("scale", json::object())))));
  const json nominal = raw.value("nominal", json::object());
  std::string nom = "<code>" + esc(nominal.value("model", std::string())) + "</code>";
  for (const auto& [k, x] : nominal.items())
    if (k != "model") nom += "; " + esc((k == "params" ? std::string("parameters") : k) + ": " + valueText(x));
  t += row("Nominal model (the controller's)", nom);
  const json sensing = raw.value("sensing", json::object());
  std::string sens;
  const double noise = sensing.value("noise", 0.0);
  sens += noise > 0 ? "position noise σ = " + exact(noise) + " rad" : "no measurement noise";
  if (sensing.contains("quantum")) sens += "; encoder resolution " + exact(sensing.value("quantum", 0.0)) + " rad";
  const std::string vel = sensing.value("velocity", std::string("exact"));
  sens += "; velocity " + std::string(vel == "exact" ? "exact (full-state feedback)"
                                      : vel == "pseudo_differentiator" ? "from a pseudo-differentiator"
                                                                       : vel);
  if (sensing.contains("T")) sens += ", T = " + seconds(sensing.value("T", 0.0));
  t += row("Sensing", esc(sens));
  for (const auto& w : raw.value("disturbances", json::array())) {
    std::string text = w.value("description", std::string());
    if (text.empty()) {
      text = exact(w.value("amplitude", 0.0)) + " sin(" + exact(w.value("omega", 0.0)) + " t) on joints " +
             valueText(w.value("joints", json::array()));
      if (w.contains("from") || w.contains("to"))
        text += ", " + exact(w.value("from", 0.0)) + " ≤ t < " + (w.contains("to") ? exact(w.value("to", 0.0)) : "end") + " s";
    }
    t += row("Disturbance", txt(text));
  }
  if (raw.contains("reference_text")) t += row("Reference", txt(raw.value("reference_text", std::string())));
  if (raw.contains("initial")) t += row("Initial state", esc(valueText(raw["initial"])));
  const double Ts = v ? v->d->value("Ts", s->controlPeriod) : s->controlPeriod;
  const double duration = v ? v->d->value("duration", s->duration) : s->duration;
  std::string timing = "control period Ts = " + seconds(Ts) + "; duration " + exact(duration) + " s";
  if (s->dt > 0) timing += "; plant step " + seconds(s->dt);
  if (v && std::abs(duration - s->duration) > 1e-12) timing += " (the preset's: " + exact(s->duration) + " s)";
  t += row("Timing", esc(timing));
  const json m = raw.value("metrics", json::object());
  std::string mt = m.value("task", std::string("step")) == "tracking" ? "tracking task (metrics on e = q − q_d)"
                                                                      : "step task (metrics on q against its final reference)";
  if (m.contains("band_abs")) mt += "; settling band ±" + exact(m.value("band_abs", 0.0)) + " rad";
  else mt += "; settling band " + num(m.value("band", 0.02) * 100, 6) + "%";
  mt += "; steady state: last " + num(m.value("steady_fraction", 0.2) * 100, 6) + "% of the run";
  t += row("Metrics", esc(mt));
  return "<h2>Set-up</h2>" + t + "</tbody></table>";
}

std::string lawBlock(const ctrl::ControllerEntry* c) {
  if (!c) return "<p>This labd does not know the controller; its law cannot be shown.</p>";
  std::string out = "<p><b>" + txt(c->info.name) + "</b> (<code>" + esc(c->info.id) + "</code>), equations " +
                    txt(c->info.equations) + ".</p>";
  if (!c->info.lawText.empty()) out += "<pre class=\"law\">" + esc(c->info.lawText) + "</pre>";
  else out += "<p>" + txt(c->info.law) + "</p>";
  return out;
}

std::string paramHeading(const ctrl::ControllerEntry* c, const std::string& name) {
  if (!c) return name;
  const auto* spec = ctrl::findSpec(c->info.params, name);
  if (!spec) return name;
  return (spec->symbol.empty() ? name : spec->symbol) + (spec->unit.empty() ? "" : " [" + spec->unit + "]");
}

std::string controllerSection(const RunView& v) {
  const json& d = *v.d;
  std::string out = "<h2>Controller</h2>" + lawBlock(v.controller);
  const json params = d.value("params", json::object());
  // The value at the end: the start value with every change applied in order.
  json last = params;
  for (const auto& e : d.value("events", json::array()))
    if (isGainChange(e))
      last[e["name"].get<std::string>()] = e["new"];
  out += "<h3>Gains</h3><table class=\"wide\"><thead><tr><th>parameter</th><th>symbol [unit]</th><th>at the start</th>"
         "<th>at the end</th><th>meaning</th></tr></thead><tbody>";
  for (const auto& [name, value] : params.items()) {
    const ctrl::ParamSpec* spec = v.controller ? ctrl::findSpec(v.controller->info.params, name) : nullptr;
    const bool changed = last.contains(name) && last[name] != value;
    std::string meaning = spec ? spec->description : "";
    if (spec && !spec->equation.empty() && meaning.find(spec->equation) == std::string::npos) meaning += " " + spec->equation;
    out += "<tr><td><code>" + esc(name) + "</code></td><td>" + esc(paramHeading(v.controller, name)) + "</td><td class=\"num\">" +
           esc(values(value)) + "</td><td class=\"num\">" + (changed ? "<b>" + esc(values(last[name])) + "</b>" : "unchanged") +
           "</td><td class=\"small\">" + txt(meaning) + "</td></tr>";
  }
  return out + "</tbody></table>";
}

}  // namespace rl::server::report
