// Building plants, nominal models, sensing and references from a scenario's
// JSON. One function per plant type; buildPlant() dispatches on plant.type.
#pragma once

#include "robustlab/lab/scenario.hpp"
#include "robustlab/sim/plant.hpp"
#include "robustlab/sim/reference.hpp"
#include "robustlab/sim/sensing.hpp"

#include <memory>

namespace rl::lab {

struct PlantBuild {
  std::unique_ptr<sim::Plant> plant;
  sim::ModelPtr nominal;  // the controllers' model
};

// Throws ScenarioError naming the field at fault.
PlantBuild buildPlant(const Scenario& s, bool idealPlant = false,
                      sim::CommandKind command = sim::CommandKind::torque);
std::vector<std::string> plantTypes();

sim::ModelPtr buildModel(const nlohmann::json& j, const std::string& where);
sim::SensingConfig buildSensing(const Scenario& s, std::uint64_t seed);
sim::JointSpaceReference buildReference(const Scenario& s);

// A plant object's joint friction (left as is for an ideal plant) and torque
// limits (≥ 0), per joint; ScenarioError naming the field at fault.
void readJointLimits(const nlohmann::json& p, int dof, bool ideal, const std::string& where, sim::Friction& friction,
                     sim::Vec& torqueLimit);

}  // namespace rl::lab
