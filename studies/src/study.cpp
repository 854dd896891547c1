// The study file's parser: the preset, controller, design (gains, plants,
// seeds), objectives, constraints and series (robustlab/studies/study.hpp).
#include "study_read.hpp"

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

using namespace detail;

namespace {

constexpr long long kMaxRuns = 10'000'000;

Sampling parseSampling(const json& j, const std::string& where, std::vector<std::string> allowed) {
  if (!j.is_string()) throw StudyError(where + ": expected one of " + join(allowed), allowed);
  const std::string s = j.get<std::string>();
  if (std::find(allowed.begin(), allowed.end(), s) == allowed.end())
    throw StudyError(where + ": '" + s + "'; allowed: " + join(allowed), allowed);
  if (s == "grid") return Sampling::grid;
  if (s == "random") return Sampling::random;
  return Sampling::lhs;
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

const char* toString(Sampling s) {
  switch (s) {
    case Sampling::grid: return "grid";
    case Sampling::random: return "random";
    case Sampling::lhs: return "lhs";
  }
  return "?";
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
      onlyKeys(o[i], w, {"metric", "joint", "axis", "weight", "undefined"});
      Objective ob;
      ob.ref = metricRefOf(o[i], s->dof, s, w);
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
        onlyKeys(m[i], wm, {"metric", "joint", "axis", "min", "max"});
        MetricBound b;
        b.ref = metricRefOf(m[i], s->dof, s, wm);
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
