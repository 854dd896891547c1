#include "robustlab/studies/study.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/plants.hpp"
#include "robustlab/lab/run.hpp"
#include "robustlab/studies/sampling.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <set>

namespace rl::studies {

using nlohmann::json;

namespace {

constexpr long long kMaxRuns = 10'000'000;

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// Every key of an object must be one of `allowed`.
void onlyKeys(const json& j, const std::string& where, const std::vector<std::string>& allowed) {
  if (!j.is_object()) throw StudyError(where + ": expected an object");
  for (const auto& [k, v] : j.items())
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
      throw StudyError(where + ": unknown field '" + k + "'; allowed: " + join(allowed), allowed);
}

double number(const json& v, const std::string& where) {
  if (!v.is_number()) throw StudyError(where + ": expected a number, got " + std::string(v.type_name()));
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw StudyError(where + ": expected a finite number");
  return x;
}

long long integer(const json& v, const std::string& where, long long lo, long long hi) {
  if (!v.is_number_integer() && !(v.is_number() && v.get<double>() == std::floor(v.get<double>())))
    throw StudyError(where + ": expected a whole number, got " + v.dump());
  const double x = v.get<double>();
  if (x < static_cast<double>(lo) || x > static_cast<double>(hi))
    throw StudyError(where + ": " + v.dump() + " is out of range; allowed: " + std::to_string(lo) + " to " +
                     std::to_string(hi));
  return static_cast<long long>(x);
}

std::string text(const json& j, const char* key, const std::string& where, const std::string& fallback = "") {
  if (!j.contains(key)) return fallback;
  if (!j.at(key).is_string()) throw StudyError(where + "." + key + ": expected a string");
  return j.at(key).get<std::string>();
}

Sampling parseSampling(const json& j, const std::string& where, std::vector<std::string> allowed) {
  if (!j.is_string()) throw StudyError(where + ": expected one of " + join(allowed), allowed);
  const std::string s = j.get<std::string>();
  if (std::find(allowed.begin(), allowed.end(), s) == allowed.end())
    throw StudyError(where + ": '" + s + "'; allowed: " + join(allowed), allowed);
  if (s == "grid") return Sampling::grid;
  if (s == "random") return Sampling::random;
  return Sampling::lhs;
}

// "name" or "name[j]" (j from 1): the name and the 0-based joint (−1 when absent).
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

MetricRef metricRefOf(const json& j, int dof, const std::string& where) {
  MetricRef r;
  if (!j.contains("metric")) throw StudyError(where + ": missing field 'metric'", lab::metricNames());
  r.metric = text(j, "metric", where);
  const auto& names = lab::metricNames();
  if (std::find(names.begin(), names.end(), r.metric) == names.end())
    throw StudyError(where + ".metric: unknown metric '" + r.metric + "'; allowed: " + join(names), names);
  if (!j.contains("joint")) return r;
  const json& jn = j.at("joint");
  const std::vector<std::string> reduces = {"max", "min", "mean", "sum", "rms"};
  if (jn.is_string()) {
    const std::string s = jn.get<std::string>();
    if (s == "max") r.reduce = MetricRef::Reduce::max;
    else if (s == "min") r.reduce = MetricRef::Reduce::min;
    else if (s == "mean") r.reduce = MetricRef::Reduce::mean;
    else if (s == "sum") r.reduce = MetricRef::Reduce::sum;
    else if (s == "rms") r.reduce = MetricRef::Reduce::rms;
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

std::string hex64(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::uint64_t fnv1a(const std::string& s, std::uint64_t h = 1469598103934665603ULL) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace

MetricRef parseMetricRef(const json& j, int dof, const std::string& where) { return metricRefOf(j, dof, where); }

const char* toString(Sampling s) {
  switch (s) {
    case Sampling::grid: return "grid";
    case Sampling::random: return "random";
    case Sampling::lhs: return "lhs";
  }
  return "?";
}

std::string MetricRef::label() const {
  switch (reduce) {
    case Reduce::joint: return metric + "." + std::to_string(joint + 1);
    case Reduce::max: return metric + ".max";
    case Reduce::min: return metric + ".min";
    case Reduce::mean: return metric + ".mean";
    case Reduce::sum: return metric + ".sum";
    case Reduce::rms: return metric + ".rms";
  }
  return metric;
}

// ------------------------------------------------------------------ Dimension

std::vector<double> Dimension::levels() const {
  if (kind == Kind::constant || kind == Kind::values) return values;
  if (kind != Kind::range || steps <= 0) return {};
  std::vector<double> out(static_cast<std::size_t>(steps));
  for (int i = 0; i < steps; ++i) {
    const double a = steps == 1 ? 0.0 : static_cast<double>(i) / (steps - 1);
    out[static_cast<std::size_t>(i)] =
        log ? std::exp(std::log(min) + a * (std::log(max) - std::log(min))) : min + a * (max - min);
  }
  out.front() = min;
  out.back() = steps == 1 ? min : max;
  return out;
}

double Dimension::at(double u) const {
  u = std::clamp(u, 0.0, std::nextafter(1.0, 0.0));
  if (discrete()) {
    const auto lv = levels();
    const auto i = std::min(lv.size() - 1, static_cast<std::size_t>(u * static_cast<double>(lv.size())));
    return lv[i];
  }
  if (kind == Kind::range)
    return log ? std::exp(std::log(min) + u * (std::log(max) - std::log(min))) : min + u * (max - min);
  // Truncated normal by its inverse CDF.
  const double a = std::isfinite(min) ? normalCdf((min - mean) / sd) : 0.0;
  const double b = std::isfinite(max) ? normalCdf((max - mean) / sd) : 1.0;
  const double p = std::clamp(a + u * (b - a), 1e-300, 1.0 - 1e-16);
  return std::clamp(mean + sd * normalQuantile(p), min, max);
}

double Dimension::lowest() const {
  if (kind == Kind::constant || kind == Kind::values) return *std::min_element(values.begin(), values.end());
  return min;
}

double Dimension::highest() const {
  if (kind == Kind::constant || kind == Kind::values) return *std::max_element(values.begin(), values.end());
  return max;
}

Dimension parseDimension(const json& j, const std::string& where) {
  Dimension d;
  const std::string forms =
      "a number, a list of values, {\"values\": [...]}, {\"min\": a, \"max\": b[, \"steps\": n][, \"log\": true]}, "
      "{\"uniform\": [a, b]} or {\"normal\": [mean, sd][, \"min\": a][, \"max\": b]}";
  if (j.is_number()) {
    d.kind = Dimension::Kind::constant;
    d.values = {number(j, where)};
    return d;
  }
  auto list = [&](const json& a, const std::string& w) {
    if (!a.is_array() || a.empty()) throw StudyError(w + ": expected a non-empty list of numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < a.size(); ++i) out.push_back(number(a[i], w + "[" + std::to_string(i) + "]"));
    return out;
  };
  if (j.is_array()) {
    d.kind = Dimension::Kind::values;
    d.values = list(j, where);
    return d;
  }
  if (!j.is_object()) throw StudyError(where + ": expected " + forms);
  onlyKeys(j, where, {"values", "min", "max", "steps", "log", "uniform", "normal"});
  if (j.contains("values")) {
    if (j.size() != 1) throw StudyError(where + ": 'values' stands alone; expected " + forms);
    d.kind = Dimension::Kind::values;
    d.values = list(j.at("values"), where + ".values");
    return d;
  }
  if (j.contains("normal")) {
    const auto mv = list(j.at("normal"), where + ".normal");
    if (mv.size() != 2 || !(mv[1] > 0)) throw StudyError(where + ".normal: expected [mean, sd] with sd > 0");
    if (j.contains("steps") || j.contains("log") || j.contains("uniform"))
      throw StudyError(where + ": a normal distribution takes only 'min' and 'max' (truncation)");
    d.kind = Dimension::Kind::normal;
    d.mean = mv[0];
    d.sd = mv[1];
    d.min = j.contains("min") ? number(j.at("min"), where + ".min") : -std::numeric_limits<double>::infinity();
    d.max = j.contains("max") ? number(j.at("max"), where + ".max") : std::numeric_limits<double>::infinity();
    if (!(d.min < d.max)) throw StudyError(where + ": min must be below max");
    return d;
  }
  d.kind = Dimension::Kind::range;
  if (j.contains("uniform")) {
    if (j.contains("min") || j.contains("max"))
      throw StudyError(where + ": give either 'uniform': [a, b] or 'min' and 'max'");
    const auto ab = list(j.at("uniform"), where + ".uniform");
    if (ab.size() != 2) throw StudyError(where + ".uniform: expected [min, max]");
    d.min = ab[0];
    d.max = ab[1];
  } else {
    if (!j.contains("min") || !j.contains("max")) throw StudyError(where + ": a range needs 'min' and 'max'; expected " + forms);
    d.min = number(j.at("min"), where + ".min");
    d.max = number(j.at("max"), where + ".max");
  }
  if (!(d.min < d.max)) throw StudyError(where + ": min (" + std::to_string(d.min) + ") must be below max (" + std::to_string(d.max) + ")");
  if (j.contains("steps")) d.steps = static_cast<int>(integer(j.at("steps"), where + ".steps", 2, 100000));
  if (j.contains("log")) {
    if (!j.at("log").is_boolean()) throw StudyError(where + ".log: expected true or false");
    d.log = j.at("log").get<bool>();
    if (d.log && !(d.min > 0)) throw StudyError(where + ": a log range needs min > 0");
  }
  return d;
}

// ------------------------------------------------------------------ gains and plants

std::vector<GainAxis> parseGains(const json& j, const lab::Scenario& s, const std::string& controller,
                                 const std::string& where) {
  std::vector<GainAxis> out;
  if (j.is_null()) return out;
  if (!j.is_object()) throw StudyError(where + ": expected an object {gain: range}");
  const auto* entry = ctrl::findController(controller);
  const auto& specs = entry->info.params;
  std::vector<std::string> names;
  for (const auto& p : specs) names.push_back(p.name);
  std::set<std::string> whole, perJoint;
  for (const auto& [key, v] : j.items()) {
    const std::string w = where + "." + key;
    GainAxis a;
    a.name = key;
    std::tie(a.param, a.joint) = splitJoint(key, s.dof, w);
    const auto* spec = ctrl::findSpec(specs, a.param);
    if (!spec)
      throw StudyError(w + ": '" + a.param + "' is not a parameter of " + controller + "; allowed: " + join(names), names);
    if (a.joint >= 0 && spec->shape != ctrl::Shape::per_joint)
      throw StudyError(w + ": '" + a.param + "' is one value for every joint; write '" + a.param + "' without [j]");
    if (a.joint < 0) whole.insert(a.param);
    else perJoint.insert(a.param);
    if (whole.count(a.param) && perJoint.count(a.param))
      throw StudyError(w + ": '" + a.param + "' is varied both as a whole and per joint; choose one");
    a.dim = parseDimension(v, w);
    for (double x : {a.dim.lowest(), a.dim.highest()})
      if (auto err = ctrl::checkRange(*spec, x))
        throw StudyError(w + ": " + *err + (a.dim.kind == Dimension::Kind::normal ? " (give the normal 'min' and 'max')" : ""));
    out.push_back(std::move(a));
  }
  return out;
}

namespace {
sim::ModelPtr plantModel(const lab::Scenario& s) {
  const json& p = s.raw.at("plant");
  if (!p.contains("model")) return nullptr;
  return lab::buildModel(p, "scenario '" + s.id + "'.plant");
}

std::vector<double> frictionOf(const lab::Scenario& s, const char* which) {
  const json& p = s.raw.at("plant");
  std::vector<double> out(static_cast<std::size_t>(s.dof), 0.0);
  if (p.contains("friction") && p.at("friction").is_object() && p.at("friction").contains(which)) {
    const json& f = p.at("friction").at(which);
    if (f.is_number()) std::fill(out.begin(), out.end(), f.get<double>());
    else if (f.is_array() && f.size() == out.size())
      for (std::size_t i = 0; i < out.size(); ++i) out[i] = f[i].get<double>();
  }
  return out;
}
}  // namespace

double presetPlantValue(const lab::Scenario& s, const PlantAxis& a) {
  switch (a.target) {
    case PlantAxis::Target::model_param: return plantModel(s)->parameter(a.param);
    case PlantAxis::Target::viscous:
    case PlantAxis::Target::coulomb: {
      const auto f = frictionOf(s, a.target == PlantAxis::Target::viscous ? "viscous" : "coulomb");
      return a.joint >= 0 ? f[static_cast<std::size_t>(a.joint)] : *std::max_element(f.begin(), f.end());
    }
    case PlantAxis::Target::noise: {
      const json& sens = s.raw.value("sensing", json::object());
      return sens.value("noise", 0.0);
    }
  }
  return 0;
}

PlantDesign parsePlants(const json& j, const lab::Scenario& s, const std::string& where) {
  PlantDesign pd;
  if (j.is_null()) return pd;
  onlyKeys(j, where, {"count", "sampling", "seed", "vary"});
  if (j.contains("sampling")) pd.sampling = parseSampling(j.at("sampling"), where + ".sampling", {"random", "lhs", "grid"});
  if (j.contains("seed")) pd.seed = static_cast<std::uint64_t>(integer(j.at("seed"), where + ".seed", 0, (1LL << 53)));
  const auto model = plantModel(s);
  std::vector<std::string> allowed;
  if (model)
    for (const auto& p : model->parameters()) allowed.push_back(p.name);
  for (const char* extra : {"friction.viscous", "friction.coulomb", "noise"}) allowed.push_back(extra);
  if (j.contains("vary")) {
    const json& v = j.at("vary");
    if (!v.is_object() || v.empty()) throw StudyError(where + ".vary: expected an object {quantity: distribution}", allowed);
    for (const auto& [key, spec] : v.items()) {
      const std::string w = where + ".vary." + key;
      PlantAxis a;
      a.name = key;
      auto [base, joint] = splitJoint(key, s.dof, w);
      a.joint = joint;
      if (base == "friction.viscous") a.target = PlantAxis::Target::viscous;
      else if (base == "friction.coulomb") a.target = PlantAxis::Target::coulomb;
      else if (base == "noise") a.target = PlantAxis::Target::noise;
      else {
        a.target = PlantAxis::Target::model_param;
        a.param = base;
        if (!model || std::find(allowed.begin(), allowed.end(), base) == allowed.end())
          throw StudyError(w + ": '" + base + "' is not a quantity of the plant of '" + s.id + "'; allowed: " + join(allowed),
                           allowed);
      }
      if (joint >= 0 && a.target != PlantAxis::Target::viscous && a.target != PlantAxis::Target::coulomb)
        throw StudyError(w + ": only friction is given per joint ([j])");
      if (spec.is_object() && (spec.contains("scale") || spec.contains("value"))) {
        onlyKeys(spec, w, {"scale", "value"});
        if (spec.size() != 1) throw StudyError(w + ": give either 'scale' or 'value'");
        a.scale = spec.contains("scale");
        a.dim = parseDimension(a.scale ? spec.at("scale") : spec.at("value"), w + (a.scale ? ".scale" : ".value"));
      } else {
        a.dim = parseDimension(spec, w);
      }
      const double preset = presetPlantValue(s, a);
      if (a.scale && preset == 0)
        throw StudyError(w + ": the preset's value is 0, so a scale changes nothing; give 'value' instead");
      for (double x : {a.dim.lowest(), a.dim.highest()}) {
        const double value = a.scale ? x * preset : x;
        if (!std::isfinite(value) || value < 0)
          throw StudyError(w + ": " + (a.scale ? "scaled " : "") + "values must be finite and ≥ 0 (got " +
                           std::to_string(value) + "; a normal distribution needs 'min')");
        if (a.target == PlantAxis::Target::model_param) {
          try {
            (void)model->withParameters({{a.param, value}});
          } catch (const std::invalid_argument& e) {
            throw StudyError(w + ": " + e.what());
          }
        }
      }
      pd.vary.push_back(std::move(a));
    }
  }
  if (pd.sampling == Sampling::grid) {
    long long n = 1;
    for (const auto& a : pd.vary) {
      if (!a.dim.discrete())
        throw StudyError(where + ".vary." + a.name + ": a plant grid needs 'values' or a range with 'steps'");
      n *= static_cast<long long>(a.dim.levels().size());
      if (n > kMaxRuns) throw StudyError(where + ": the plant grid has more than " + std::to_string(kMaxRuns) + " plants");
    }
    if (j.contains("count") && integer(j.at("count"), where + ".count", 1, kMaxRuns) != n)
      throw StudyError(where + ".count: a plant grid has " + std::to_string(n) + " plants (the product of its levels); "
                       "leave 'count' out");
    pd.count = static_cast<int>(n);
  } else {
    if (j.contains("count")) pd.count = static_cast<int>(integer(j.at("count"), where + ".count", 1, kMaxRuns));
    else if (!pd.vary.empty()) throw StudyError(where + ": missing field 'count' (how many plants to sample)");
    if (pd.count > 1 && pd.vary.empty())
      throw StudyError(where + ": " + std::to_string(pd.count) + " plants but nothing varies; add 'vary'");
  }
  return pd;
}

// ------------------------------------------------------------------ the study

Study parseStudy(const json& j, const lab::ScenarioLibrary& lib) {
  Study st;
  if (!j.is_object()) throw StudyError("study: expected a JSON object");
  onlyKeys(j, "study",
           {"id", "title", "description", "scenario", "controller", "duration", "params", "design", "objectives",
            "constraints", "series", "tune"});
  st.raw = j;
  st.id = text(j, "id", "study");
  if (st.id.empty()) throw StudyError("study: missing field 'id' (a name for the study)");
  for (char c : st.id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'))
      throw StudyError("study.id: '" + st.id + "': use letters, digits, '-', '_' and '.' only");
  const std::string where = "study '" + st.id + "'";
  st.title = text(j, "title", where, st.id);
  st.description = text(j, "description", where);
  if (!j.contains("scenario")) throw StudyError(where + ": missing field 'scenario'", lib.ids());
  st.scenario = text(j, "scenario", where);
  const lab::Scenario* s = lib.find(st.scenario);
  if (!s) throw StudyError(where + ".scenario: unknown scenario '" + st.scenario + "'; allowed: " + join(lib.ids()), lib.ids());
  std::vector<std::string> compared;
  for (const auto& c : s->controllers) compared.push_back(c.id);
  st.controller = text(j, "controller", where, s->controllers.front().id);
  const auto* entry = ctrl::findController(st.controller);
  if (!entry)
    throw StudyError(where + ".controller: unknown controller '" + st.controller + "'; allowed: " + join(ctrl::controllerIds()),
                     ctrl::controllerIds());
  if (j.contains("duration")) {
    st.duration = number(j.at("duration"), where + ".duration");
    if (!(*st.duration > 0) || *st.duration > 3600)
      throw StudyError(where + ".duration: " + j.at("duration").dump() + " s is out of range; allowed: (0, 3600] s");
  }
  if (j.contains("params")) {
    const json& p = j.at("params");
    if (!p.is_object()) throw StudyError(where + ".params: expected an object {gain: value or [per joint]}");
    for (const auto& [k, v] : p.items()) {
      std::vector<double> vals;
      if (v.is_number()) vals.push_back(number(v, where + ".params." + k));
      else if (v.is_array())
        for (std::size_t i = 0; i < v.size(); ++i) vals.push_back(number(v[i], where + ".params." + k + "[" + std::to_string(i) + "]"));
      else throw StudyError(where + ".params." + k + ": expected a number or a list with one value per joint");
      st.fixed[k] = vals;
    }
    if (auto err = ctrl::validate(entry->info.params, s->dof, st.fixed))
      throw StudyError(where + ".params: " + err->message, err->allowed);
  }

  // The controller can be built with these gains on this preset (and tells its condition ids).
  std::vector<std::string> conditionIds;
  {
    lab::RunOptions opt;
    opt.controller = st.controller;
    opt.params = st.fixed;
    opt.duration = std::min(s->duration, s->controlPeriod * 4);
    try {
      const auto e = lab::buildExperiment(*s, opt);
      for (const auto& c : e.controller->conditions()) conditionIds.push_back(c.id);
    } catch (const lab::ScenarioError& e) {
      throw StudyError(where + ": " + e.what(), e.allowed());
    }
  }

  long long total = 1;
  if (j.contains("design")) {
    st.hasDesign = true;
    const json& d = j.at("design");
    const std::string w = where + ".design";
    onlyKeys(d, w, {"sampling", "samples", "seed", "gains", "plants", "seeds"});
    if (d.contains("sampling")) st.sampling = parseSampling(d.at("sampling"), w + ".sampling", {"grid", "random", "lhs"});
    if (d.contains("seed")) st.seed = static_cast<std::uint64_t>(integer(d.at("seed"), w + ".seed", 0, (1LL << 53)));
    st.gains = parseGains(d.value("gains", json()), *s, st.controller, w + ".gains");
    long long points = 1;
    if (st.sampling == Sampling::grid) {
      if (d.contains("samples")) throw StudyError(w + ".samples: a grid has one run per combination of levels; leave 'samples' out");
      for (const auto& a : st.gains) {
        if (!a.dim.discrete())
          throw StudyError(w + ".gains." + a.name + ": a grid needs 'values' or a range with 'steps'");
        points *= static_cast<long long>(a.dim.levels().size());
        if (points > kMaxRuns) throw StudyError(w + ": the grid has more than " + std::to_string(kMaxRuns) + " points");
      }
    } else {
      if (!d.contains("samples")) throw StudyError(w + ": missing field 'samples' (how many gain sets to draw)");
      st.samples = static_cast<int>(integer(d.at("samples"), w + ".samples", 1, kMaxRuns));
      points = st.samples;
      if (st.gains.empty()) throw StudyError(w + ".gains: random and lhs sampling need at least one gain to vary");
    }
    st.plants = parsePlants(d.value("plants", json()), *s, w + ".plants");
    if (d.contains("seeds")) {
      const json& sd = d.at("seeds");
      if (sd.is_array()) {
        if (sd.empty()) throw StudyError(w + ".seeds: expected a non-empty list of seeds or a count");
        for (std::size_t i = 0; i < sd.size(); ++i)
          st.seeds.push_back(static_cast<std::uint64_t>(integer(sd[i], w + ".seeds[" + std::to_string(i) + "]", 0, (1LL << 53))));
      } else {
        const auto n = integer(sd, w + ".seeds", 1, 100000);
        for (long long i = 1; i <= n; ++i) st.seeds.push_back(static_cast<std::uint64_t>(i));
      }
    }
    total = points * st.plants.count * static_cast<long long>(std::max<std::size_t>(1, st.seeds.size()));
    if (total > kMaxRuns)
      throw StudyError(w + ": " + std::to_string(total) + " runs; allowed: at most " + std::to_string(kMaxRuns) +
                       " (split the study)");
  }

  if (j.contains("objectives")) {
    const json& o = j.at("objectives");
    if (!o.is_array()) throw StudyError(where + ".objectives: expected a list of {metric, joint, weight}");
    for (std::size_t i = 0; i < o.size(); ++i) {
      const std::string w = where + ".objectives[" + std::to_string(i) + "]";
      onlyKeys(o[i], w, {"metric", "joint", "weight", "undefined"});
      Objective ob;
      ob.ref = metricRefOf(o[i], s->dof, w);
      if (o[i].contains("weight")) ob.weight = number(o[i].at("weight"), w + ".weight");
      if (o[i].contains("undefined")) ob.undefinedValue = number(o[i].at("undefined"), w + ".undefined");
      st.objectives.push_back(ob);
    }
  }
  if (j.contains("constraints")) {
    const json& c = j.at("constraints");
    const std::string w = where + ".constraints";
    onlyKeys(c, w, {"conditions", "divergence", "metrics"});
    if (c.contains("conditions")) {
      const json& cv = c.at("conditions");
      if (cv.is_string() && cv.get<std::string>() == "all") st.constraints.conditions = Constraints::Conditions::all;
      else if (cv.is_string() && cv.get<std::string>() == "none") st.constraints.conditions = Constraints::Conditions::none;
      else if (cv.is_array()) {
        st.constraints.conditions = Constraints::Conditions::listed;
        for (const auto& id : cv) {
          if (!id.is_string() || std::find(conditionIds.begin(), conditionIds.end(), id.get<std::string>()) == conditionIds.end())
            throw StudyError(w + ".conditions: " + id.dump() + " is not a condition of " + st.controller + "; allowed: " +
                                 join(conditionIds),
                             conditionIds);
          st.constraints.conditionIds.push_back(id.get<std::string>());
        }
      } else {
        throw StudyError(w + ".conditions: expected \"all\", \"none\" or a list of condition ids (" + join(conditionIds) + ")",
                         conditionIds);
      }
    }
    if (c.contains("divergence")) {
      if (!c.at("divergence").is_boolean()) throw StudyError(w + ".divergence: expected true (allowed) or false");
      st.constraints.allowDivergence = c.at("divergence").get<bool>();
    }
    if (c.contains("metrics")) {
      const json& m = c.at("metrics");
      if (!m.is_array()) throw StudyError(w + ".metrics: expected a list of {metric, joint, min, max}");
      for (std::size_t i = 0; i < m.size(); ++i) {
        const std::string wm = w + ".metrics[" + std::to_string(i) + "]";
        onlyKeys(m[i], wm, {"metric", "joint", "min", "max"});
        MetricBound b;
        b.ref = metricRefOf(m[i], s->dof, wm);
        if (m[i].contains("min")) b.min = number(m[i].at("min"), wm + ".min");
        if (m[i].contains("max")) b.max = number(m[i].at("max"), wm + ".max");
        if (!b.min && !b.max) throw StudyError(wm + ": give 'min', 'max' or both");
        st.constraints.metrics.push_back(b);
      }
    }
  }
  if (j.contains("series")) {
    const json& sr = j.at("series");
    const std::string w = where + ".series";
    onlyKeys(sr, w, {"runs", "best"});
    if (sr.contains("runs")) {
      if (!sr.at("runs").is_array()) throw StudyError(w + ".runs: expected a list of run indices");
      for (const auto& r : sr.at("runs")) st.series.runs.push_back(integer(r, w + ".runs", 0, total - 1));
    }
    if (sr.contains("best")) {
      st.series.best = static_cast<int>(integer(sr.at("best"), w + ".best", 0, 1000));
      if (st.series.best > 0 && st.objectives.empty())
        throw StudyError(w + ".best: the best runs need 'objectives'");
    }
  }
  if (j.contains("tune")) st.tune = j.at("tune");

  // What determines the results: everything but the names shown to people and
  // the series selection, plus the preset itself.
  json key = j;
  key.erase("title");
  key.erase("description");
  key.erase("series");
  st.hash = hex64(fnv1a(s->raw.dump(), fnv1a(key.dump(), fnv1a("robustlab-study-1"))));
  return st;
}

Study loadStudy(const std::filesystem::path& file, const lab::ScenarioLibrary& lib) {
  std::ifstream in(file);
  if (!in) throw StudyError("cannot read study file '" + file.string() + "'");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw StudyError(file.string() + ": invalid JSON: " + e.what());
  }
  try {
    return parseStudy(j, lib);
  } catch (const StudyError& e) {
    throw StudyError(file.string() + ": " + e.what(), e.allowed());
  }
}

}  // namespace rl::studies
