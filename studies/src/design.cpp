#include "robustlab/studies/design.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/plants.hpp"
#include "robustlab/studies/sampling.hpp"

namespace rl::studies {

using nlohmann::json;

ctrl::ParamValues expandedBase(const Study& study, const lab::Scenario& s, const std::vector<GainAxis>& axes) {
  ctrl::ParamValues base = study.fixed;
  const auto& specs = ctrl::findController(study.controller)->info.params;
  for (const auto& a : axes) {
    if (a.joint < 0 || (base.count(a.param) && base[a.param].size() == static_cast<std::size_t>(s.dof))) continue;
    const auto* spec = ctrl::findSpec(specs, a.param);
    std::vector<double> v;
    if (auto it = study.fixed.find(a.param); it != study.fixed.end()) v = it->second;
    else if (const auto* cc = s.findController(study.controller); cc && cc->params.count(a.param)) v = cc->params.at(a.param);
    else v = {spec->defaultValue};
    base[a.param] = ctrl::expand(*spec, s.dof, v);
  }
  return base;
}

ctrl::ParamValues applyGains(const ctrl::ParamValues& base, const std::vector<GainAxis>& axes,
                             const std::vector<double>& values) {
  ctrl::ParamValues out = base;
  for (std::size_t k = 0; k < axes.size(); ++k) {
    const auto& a = axes[k];
    if (a.joint < 0) out[a.param] = {values[k]};
    else out[a.param][static_cast<std::size_t>(a.joint)] = values[k];
  }
  return out;
}

lab::Scenario applyPlant(const lab::Scenario& s, const std::vector<PlantAxis>& axes, const std::vector<double>& values) {
  if (axes.empty()) return s;
  json raw = s.raw;
  json& plant = raw["plant"];
  sim::ModelPtr model;
  for (std::size_t k = 0; k < axes.size(); ++k) {
    const auto& a = axes[k];
    const double v = values[k];
    switch (a.target) {
      case PlantAxis::Target::model_param: {
        if (!model) model = lab::buildModel(s.raw.at("plant"), "scenario '" + s.id + "'.plant");
        const double value = a.scale ? model->parameter(a.param) * v : v;
        if (a.param == "payload" && plant.contains("payload")) plant["payload"] = value;
        else plant["params"][a.param] = value;
        break;
      }
      case PlantAxis::Target::viscous:
      case PlantAxis::Target::coulomb: {
        const char* which = a.target == PlantAxis::Target::viscous ? "viscous" : "coulomb";
        std::vector<double> f(static_cast<std::size_t>(s.dof), 0.0);
        if (plant.contains("friction") && plant["friction"].is_object() && plant["friction"].contains(which)) {
          const json& old = plant["friction"][which];
          if (old.is_number()) std::fill(f.begin(), f.end(), old.get<double>());
          else
            for (std::size_t i = 0; i < f.size() && i < old.size(); ++i) f[i] = old[i].get<double>();
        }
        for (std::size_t i = 0; i < f.size(); ++i)
          if (a.joint < 0 || static_cast<int>(i) == a.joint) f[i] = a.scale ? f[i] * v : v;
        plant["friction"][which] = f;
        break;
      }
      case PlantAxis::Target::noise: {
        json& sens = raw["sensing"];
        const double base = sens.is_object() ? sens.value("noise", 0.0) : 0.0;
        sens["noise"] = a.scale ? base * v : v;
        break;
      }
    }
  }
  try {
    return lab::parseScenario(raw);
  } catch (const lab::ScenarioError& e) {
    throw StudyError(std::string("plant sample: ") + e.what(), e.allowed());
  }
}

Design::Design(const Study& study, const lab::Scenario& scenario) : study_(study), scenario_(scenario) {
  std::vector<const Dimension*> gdims;
  for (const auto& a : study.gains) gdims.push_back(&a.dim);
  if (gdims.empty()) gainRows_.assign(1, {});
  else gainRows_ = samplePoints(gdims, study.sampling, study.samples, study.seed);
  std::vector<const Dimension*> pdims;
  for (const auto& a : study.plants.vary) pdims.push_back(&a.dim);
  if (pdims.empty()) plantRows_.assign(1, {});
  else plantRows_ = samplePoints(pdims, study.plants.sampling, study.plants.count, study.plants.seed);
  seeds_ = study.seeds;
  if (seeds_.empty()) seeds_.push_back(static_cast<std::uint64_t>(scenario.raw.value("seed", 1.0)));
  base_ = expandedBase(study, scenario, study.gains);
}

RunKey Design::key(long long index) const {
  RunKey k;
  k.index = index;
  const long long s = seedCount(), p = plants();
  k.seed = seeds_[static_cast<std::size_t>(index % s)];
  k.plant = (index / s) % p;
  k.point = index / (s * p);
  return k;
}

ctrl::ParamValues Design::gains(long long point) const { return applyGains(base_, study_.gains, gainRow(point)); }

json Design::gainJson(long long point) const {
  json j = json::object();
  const auto& row = gainRow(point);
  for (std::size_t k = 0; k < study_.gains.size(); ++k) j[study_.gains[k].name] = row[k];
  return j;
}

json Design::plantJson(long long plant) const {
  json j = json::object();
  const auto& row = plantRow(plant);
  for (std::size_t k = 0; k < study_.plants.vary.size(); ++k) j[study_.plants.vary[k].name] = row[k];
  return j;
}

lab::Scenario Design::plantScenario(long long plant) const {
  return applyPlant(scenario_, study_.plants.vary, plantRow(plant));
}

}  // namespace rl::studies
