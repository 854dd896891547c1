#include "robustlab/lab/contact_plants.hpp"

#include "robustlab/lab/json_util.hpp"
#include "robustlab/lab/plants.hpp"
#include "robustlab/sim/bullet_plant.hpp"

namespace rl::lab {

using namespace json_util;

namespace {

Eigen::Vector3d vector3(const json& v, const std::string& where) {
  const auto x = numbers(v, where);
  if (x.size() != 3) throw ScenarioError(where + ": expected 3 numbers [x, y, z]");
  return {x[0], x[1], x[2]};
}

std::shared_ptr<const sim::UrdfModel> urdfModel(const json& j, const std::string& where) {
  auto m = std::dynamic_pointer_cast<const sim::UrdfModel>(buildModel(j, where));
  if (!m) throw ScenarioError(where + ".model: contact plants need a URDF model; allowed: cool3, cool7", {"cool3", "cool7"});
  return m;
}

}  // namespace

std::vector<sim::ContactWall> contactWalls(const json& p, const std::string& where) {
  if (!p.contains("walls")) return {};
  const json& w = p.at("walls");
  if (w.is_string()) {
    if (w.get<std::string>() == "impedance") return sim::impedanceWalls();
    throw ScenarioError(where + ".walls: '" + w.get<std::string>() + "'; allowed: \"impedance\" or a list of walls",
                        {"impedance"});
  }
  std::vector<sim::ContactWall> out;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const std::string wi = where + ".walls[" + std::to_string(i) + "]";
    sim::ContactWall c;
    c.normal = vector3(require(w[i], "normal", wi), wi + ".normal");
    if (!(c.normal.norm() > 0)) throw ScenarioError(wi + ".normal: must be non-zero");
    c.normal.normalize();
    c.point = vector3(require(w[i], "point", wi), wi + ".point");
    c.stiffness = number(require(w[i], "stiffness", wi), wi + ".stiffness");
    if (!(c.stiffness > 0)) throw ScenarioError(wi + ".stiffness: must be > 0 N/m");
    c.name = stringOr(w[i], "name", "wall " + std::to_string(i + 1), wi);
    out.push_back(c);
  }
  return out;
}

json wallsJson(const std::vector<sim::ContactWall>& walls) {
  json out = json::array();
  for (const auto& w : walls)
    out.push_back({{"name", w.name},
                   {"normal", {w.normal.x(), w.normal.y(), w.normal.z()}},
                   {"point", {w.point.x(), w.point.y(), w.point.z()}},
                   {"stiffness", w.stiffness}});
  return out;
}

PlantBuild buildContactPlant(const Scenario& s, bool ideal, bool bullet) {
  const json& p = s.raw.at("plant");
  const std::string where = "scenario '" + s.id + "'.plant";
  const std::string nomWhere = "scenario '" + s.id + "'.nominal";
  sim::ModelPtr nominal = s.raw.contains("nominal") ? buildModel(s.raw.at("nominal"), nomWhere) : nullptr;
  sim::ContactPlantConfig cfg;
  if (ideal && nominal) {
    cfg.model = std::dynamic_pointer_cast<const sim::UrdfModel>(nominal);
    if (!cfg.model) throw ScenarioError(nomWhere + ".model: contact plants need a URDF model; allowed: cool3, cool7");
  } else {
    cfg.model = urdfModel(p, where);
  }
  cfg.controlPeriod = s.controlPeriod;
  cfg.dt = s.dt;
  readJointLimits(p, s.dof, ideal, where, cfg.friction, cfg.torqueLimit);
  cfg.walls = contactWalls(p, where);
  cfg.toolRadius = numberOr(p, "tool_radius", cfg.toolRadius, where);
  cfg.wallDamping = numberOr(p, "wall_damping", cfg.wallDamping, where);
  if (s.raw.contains("bounds")) cfg.stateBound = numberOr(s.raw.at("bounds"), "state", 1e6, "scenario.bounds");

  PlantBuild out;
  try {
    if (bullet) out.plant = std::make_unique<sim::BulletPlant>(cfg);
    else out.plant = std::make_unique<sim::WallContactPlant>(cfg);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(where + ": " + e.what());
  }
  out.nominal = nominal ? nominal : cfg.model;
  if (out.nominal->dof() != s.dof) throw ScenarioError(nomWhere + ": model of another size");
  return out;
}

}  // namespace rl::lab
