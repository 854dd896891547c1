// Plants of the COOL arm with contact walls (SPEC 2.4–2.5), built from a
// scenario's "plant" object:
//   {"type": "bullet" | "rigid_body_walls", "model": "cool3", "params": {"payload": 0.5},
//    "dt": 1e-4, "friction": {"viscous": [..], "coulomb": [..]}, "torque_limit": [..],
//    "walls": "impedance" | [{"normal": [0,0,1], "point": [0,0,0.33], "stiffness": 1e4}],
//    "tool_radius": 0.001, "wall_damping": 0}
// "bullet" is sim::BulletPlant, "rigid_body_walls" the URDF rigid-body model
// with analytic one-sided spring walls (sim::WallContactPlant).
#pragma once

#include "robustlab/lab/plants.hpp"
#include "robustlab/sim/contact.hpp"

#include <nlohmann/json.hpp>

namespace rl::lab {

// The walls a scenario's "plant" object declares ("impedance" or a list; none
// without "walls"), as the plant is built with them. Throws ScenarioError.
std::vector<sim::ContactWall> contactWalls(const nlohmann::json& plant, const std::string& where);

// The walls as the scenario summary shows them:
// [{name, normal: [x, y, z], point: [x, y, z] (m), stiffness (N/m)}].
nlohmann::json wallsJson(const std::vector<sim::ContactWall>& walls);

PlantBuild buildContactPlant(const Scenario& s, bool idealPlant, bool bullet);

}  // namespace rl::lab
