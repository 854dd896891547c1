#include "robustlab/lab/plants.hpp"

#include "robustlab/lab/contact_plants.hpp"
#include "robustlab/lab/json_util.hpp"
#include "robustlab/sim/servo_plant.hpp"

#include <cmath>
#include <numbers>

namespace rl::lab {

using namespace json_util;

sim::ModelPtr buildModel(const json& j, const std::string& where) {
  const std::string kind = stringOr(j, "model", "", where);
  sim::ParameterMap params;
  if (j.contains("params"))
    for (const auto& [k, v] : j.at("params").items()) params[k] = number(v, where + ".params." + k);
  if (j.contains("payload")) params["payload"] = number(j.at("payload"), where + ".payload");
  try {
    return sim::makeModel(kind, params);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(where + ": " + e.what(), sim::modelKinds());
  }
}

namespace {

sim::Vec toVec(const std::vector<double>& v) { return Eigen::Map<const sim::Vec>(v.data(), static_cast<Eigen::Index>(v.size())); }

PlantBuild buildRigidBody(const Scenario& s, bool ideal) {
  const json& p = s.raw.at("plant");
  const std::string where = "scenario '" + s.id + "'.plant";
  sim::SimulatedPlantConfig cfg;
  const sim::ModelPtr nominal =
      s.raw.contains("nominal") ? buildModel(s.raw.at("nominal"), "scenario '" + s.id + "'.nominal") : nullptr;
  auto model = ideal && nominal ? nominal : buildModel(p, where);
  cfg.model = model;
  cfg.controlPeriod = s.controlPeriod;
  cfg.dt = s.dt;
  const std::string integ = stringOr(p, "integrator", "rk4", where);
  if (integ == "rk4") cfg.integrator = sim::Integrator::rk4;
  else if (integ == "semi_implicit_euler") cfg.integrator = sim::Integrator::semi_implicit_euler;
  else throw ScenarioError(where + ".integrator: '" + integ + "'; allowed: rk4, semi_implicit_euler", {"rk4", "semi_implicit_euler"});
  readJointLimits(p, s.dof, ideal, where, cfg.friction, cfg.torqueLimit);
  if (!ideal && p.contains("changes")) {
    const json& changes = p.at("changes");
    for (std::size_t i = 0; i < changes.size(); ++i) {
      const std::string w = where + ".changes[" + std::to_string(i) + "]";
      const json& c = changes[i];
      sim::ParameterMap values;
      if (c.contains("scale"))
        for (const auto& [k, v] : c.at("scale").items()) {
          double base = 0;
          try {
            base = model->parameter(k);
          } catch (const std::invalid_argument& e) {
            throw ScenarioError(w + ".scale: " + e.what());
          }
          values[k] = base * number(v, w + ".scale." + k);
        }
      if (c.contains("set"))
        for (const auto& [k, v] : c.at("set").items()) values[k] = number(v, w + ".set." + k);
      sim::ParameterChange change;
      change.t = number(require(c, "t", w), w + ".t");
      try {
        change.model = model->withParameters(values);
      } catch (const std::invalid_argument& e) {
        throw ScenarioError(w + ": " + e.what());
      }
      change.description = stringOr(c, "description", "", w);
      cfg.changes.push_back(std::move(change));
    }
    std::sort(cfg.changes.begin(), cfg.changes.end(), [](const auto& a, const auto& b) { return a.t < b.t; });
  }
  if (!ideal && s.raw.contains("disturbances")) {
    const json& ds = s.raw.at("disturbances");
    for (std::size_t i = 0; i < ds.size(); ++i) {
      const std::string w = "scenario '" + s.id + "'.disturbances[" + std::to_string(i) + "]";
      sim::Disturbance d;
      for (double jn : numbers(require(ds[i], "joints", w), w + ".joints")) {
        if (jn < 1 || jn > s.dof || jn != std::floor(jn))
          throw ScenarioError(w + ".joints: joint numbers run from 1 to " + std::to_string(s.dof));
        d.joints.push_back(static_cast<int>(jn) - 1);
      }
      d.amplitude = numberOr(ds[i], "amplitude", 0, w);
      d.omega = numberOr(ds[i], "omega", 0, w);
      d.phase = numberOr(ds[i], "phase", 0, w);
      d.offset = numberOr(ds[i], "offset", 0, w);
      d.from = numberOr(ds[i], "from", 0, w);
      d.to = numberOr(ds[i], "to", 1e300, w);
      cfg.disturbances.push_back(std::move(d));
    }
  }
  if (s.raw.contains("bounds")) cfg.stateBound = numberOr(s.raw.at("bounds"), "state", 1e6, "scenario.bounds");

  PlantBuild out;
  try {
    out.plant = std::make_unique<sim::SimulatedPlant>(std::move(cfg));
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(where + ": " + e.what());
  }
  out.nominal = nominal ? nominal : model;
  if (out.nominal->dof() != s.dof) throw ScenarioError("scenario '" + s.id + "'.nominal: model of another size");
  return out;
}

// A nominal model with the servos' reflected rotor + gearbox inertia added to
// the diagonal of M(q) (the "armature" of the joints): M_a(q) = M(q) + diag(J).
// A constant diagonal term adds nothing to C, G or their time derivatives, so
// every other evaluation is the base model's.
class ReflectedInertiaModel final : public sim::RigidBodyModel {
 public:
  ReflectedInertiaModel(sim::ModelPtr base, sim::Vec inertia) : base_(std::move(base)), inertia_(std::move(inertia)) {}
  std::string_view kind() const override { return base_->kind(); }
  int dof() const override { return base_->dof(); }
  std::vector<std::string> jointNames() const override { return base_->jointNames(); }
  void computeMassMatrix(sim::CVecRef q, sim::ModelData& d) const override {
    base_->computeMassMatrix(q, d);
    d.M.diagonal() += inertia_;
  }
  void computeCoriolisMatrix(sim::CVecRef q, sim::CVecRef qd, sim::ModelData& d) const override {
    base_->computeCoriolisMatrix(q, qd, d);
  }
  void computeGravity(sim::CVecRef q, sim::ModelData& d) const override { base_->computeGravity(q, d); }
  void computeBias(sim::CVecRef q, sim::CVecRef qd, sim::ModelData& d) const override { base_->computeBias(q, qd, d); }
  void computeTimeDerivatives(sim::CVecRef q, sim::CVecRef qd, sim::CVecRef qdd, sim::ModelData& d) const override {
    base_->computeTimeDerivatives(q, qd, qdd, d);
    d.M.diagonal() += inertia_;
  }
  double potentialEnergy(sim::CVecRef q) const override { return base_->potentialEnergy(q); }
  std::vector<sim::ModelParameter> parameters() const override { return base_->parameters(); }
  std::unique_ptr<sim::RigidBodyModel> withParameters(const sim::ParameterMap& values) const override {
    return std::make_unique<ReflectedInertiaModel>(sim::ModelPtr(base_->withParameters(values)), inertia_);
  }

 private:
  sim::ModelPtr base_;
  sim::Vec inertia_;
};

// An arm on position-commanded servos (SPEC 2.6): plant.servo names the servo
// model (rx28 | rx64), plant.servo_kp the simulated servos' P gain (N·m/rad),
// plant.converter_kp the k̂_p of the (5.4) converter (default: servo_kp),
// plant.substep the servo integration step. nominal.reflected_inertia = true
// adds the servos' reflected rotor + gearbox inertia J_m N² + J_g to the
// diagonal of the controllers' nominal M(q) (the plant always contains it).
PlantBuild buildServo(const Scenario& s, bool ideal, sim::CommandKind command) {
  const json& p = s.raw.at("plant");
  const std::string where = "scenario '" + s.id + "'.plant";
  const sim::ModelPtr nominal =
      s.raw.contains("nominal") ? buildModel(s.raw.at("nominal"), "scenario '" + s.id + "'.nominal") : nullptr;
  const sim::ModelPtr model = ideal && nominal ? nominal : buildModel(p, where);
  bool addReflected = false;
  if (nominal && s.raw.at("nominal").contains("reflected_inertia")) {
    const json& r = s.raw.at("nominal").at("reflected_inertia");
    if (!r.is_boolean())
      throw ScenarioError("scenario '" + s.id + "'.nominal.reflected_inertia: expected true or false");
    addReflected = r.get<bool>();
  }
  sim::ServoPlantConfig cfg;
  const std::string servo = stringOr(p, "servo", "rx28", where);
  try {
    cfg.joints.servos.assign(static_cast<std::size_t>(s.dof), sim::ServoParams::byName(servo));
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(where + ".servo: " + e.what(), {"rx28", "rx64"});
  }
  sim::Vec reflected(s.dof);
  for (int i = 0; i < s.dof; ++i) reflected[i] = cfg.joints.servos[static_cast<std::size_t>(i)].reflectedInertia();
  cfg.joints.model = model;
  cfg.joints.dt = numberOr(p, "substep", 2e-4, where);
  if (!ideal && p.contains("friction") && !p.at("friction").is_null()) {
    const json& f = p.at("friction");
    if (f.contains("viscous")) cfg.joints.viscous = toVec(perJoint(f.at("viscous"), s.dof, where + ".friction.viscous"));
    if (f.contains("coulomb")) cfg.joints.coulomb = toVec(perJoint(f.at("coulomb"), s.dof, where + ".friction.coulomb"));
  }
  cfg.servoKp = toVec(perJoint(p.contains("servo_kp") ? p.at("servo_kp") : json(23.0), s.dof, where + ".servo_kp"));
  if (p.contains("torque_limit") && !p.at("torque_limit").is_null())
    cfg.torqueLimit = toVec(perJoint(p.at("torque_limit"), s.dof, where + ".torque_limit"));
  if (p.contains("converter_kp")) cfg.converterKp = toVec(perJoint(p.at("converter_kp"), s.dof, where + ".converter_kp"));
  cfg.command = command;
  cfg.controlPeriod = s.controlPeriod;
  cfg.jointNames = s.jointNames;
  if (s.raw.contains("bounds")) cfg.stateBound = numberOr(s.raw.at("bounds"), "state", 1e6, "scenario.bounds");
  PlantBuild out;
  try {
    out.plant = std::make_unique<sim::ServoDrivenPlant>(std::move(cfg));
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(where + ": " + e.what());
  }
  out.nominal = nominal ? nominal : model;
  if (addReflected) out.nominal = std::make_shared<ReflectedInertiaModel>(out.nominal, std::move(reflected));
  return out;
}

}  // namespace

void readJointLimits(const json& p, int dof, bool ideal, const std::string& where, sim::Friction& friction,
                     sim::Vec& torqueLimit) {
  if (!ideal && p.contains("friction") && !p.at("friction").is_null()) {
    const json& f = p.at("friction");
    if (f.contains("viscous")) friction.viscous = toVec(perJoint(f.at("viscous"), dof, where + ".friction.viscous"));
    if (f.contains("coulomb")) friction.coulomb = toVec(perJoint(f.at("coulomb"), dof, where + ".friction.coulomb"));
  }
  if (p.contains("torque_limit") && !p.at("torque_limit").is_null()) {
    torqueLimit = toVec(perJoint(p.at("torque_limit"), dof, where + ".torque_limit"));
    for (Eigen::Index i = 0; i < torqueLimit.size(); ++i)
      if (!(torqueLimit[i] >= 0)) throw ScenarioError(where + ".torque_limit: values must be ≥ 0");
  }
}

std::vector<std::string> plantTypes() { return {"rigid_body", "bullet", "rigid_body_walls", "servo"}; }

PlantBuild buildPlant(const Scenario& s, bool idealPlant, sim::CommandKind command) {
  if (s.plantType == "servo") return buildServo(s, idealPlant, command);
  if (command != sim::CommandKind::torque)
    throw ScenarioError("scenario '" + s.id + "': this controller commands goal positions, which only a plant of type "
                        "'servo' accepts; plant.type is '" + s.plantType + "'");
  if (s.plantType == "rigid_body") return buildRigidBody(s, idealPlant);
  if (s.plantType == "bullet" || s.plantType == "rigid_body_walls")
    return buildContactPlant(s, idealPlant, s.plantType == "bullet");
  std::string list;
  for (const auto& t : plantTypes()) list += (list.empty() ? "" : ", ") + t;
  throw ScenarioError("scenario '" + s.id + "'.plant.type: '" + s.plantType + "'; allowed: " + list, plantTypes());
}

sim::SensingConfig buildSensing(const Scenario& s, std::uint64_t seed) {
  sim::SensingConfig c;
  c.seed = seed;
  if (!s.raw.contains("sensing")) return c;
  const json& j = s.raw.at("sensing");
  const std::string w = "scenario '" + s.id + "'.sensing";
  c.noise = numberOr(j, "noise", 0, w);
  c.quantum = numberOr(j, "quantum", 0, w);
  const std::string v = stringOr(j, "velocity", "exact", w);
  if (v == "exact") c.velocity = sim::VelocitySource::exact;
  else if (v == "pseudo_differentiator") c.velocity = sim::VelocitySource::pseudo_differentiator;
  else throw ScenarioError(w + ".velocity: '" + v + "'; allowed: exact, pseudo_differentiator", {"exact", "pseudo_differentiator"});
  c.filterT = numberOr(j, "T", 1e-3, w);
  if (c.noise < 0 || c.quantum < 0 || !(c.filterT > 0)) throw ScenarioError(w + ": noise, quantum ≥ 0 and T > 0 required");
  return c;
}

sim::JointSpaceReference buildReference(const Scenario& s) {
  const std::string w = "scenario '" + s.id + "'.reference";
  const json& r = require(s.raw, "reference", "scenario '" + s.id + "'");
  const bool task = s.referenceSpace == ctrl::ReferenceSpace::task;
  const char* key = task ? "axes" : "joints";
  const json& joints = r.is_object() ? require(r, key, w) : r;
  const std::size_t expected = task ? s.axisNames.size() : static_cast<std::size_t>(s.dof);
  if (!joints.is_array() || joints.size() != expected)
    throw ScenarioError(w + (task ? ": expected one term list per task axis (x, y, z: 3)"
                                  : ": expected one term list per joint (" + std::to_string(s.dof) + ")"));
  std::vector<sim::JointReference> out;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    sim::JointReference jr;
    const json& terms = joints[i].is_array() ? joints[i] : json::array({joints[i]});
    for (std::size_t k = 0; k < terms.size(); ++k) {
      const std::string wt = w + "." + key + "[" + std::to_string(i) + "][" + std::to_string(k) + "]";
      const json& t = terms[k];
      if (t.is_number()) {
        jr.terms.push_back({sim::ReferenceTerm::Kind::constant, t.get<double>(), 0, 0, 0});
        continue;
      }
      const std::string type = stringOr(t, "type", "", wt);
      sim::ReferenceTerm term;
      if (type == "constant") {
        term.kind = sim::ReferenceTerm::Kind::constant;
        term.amplitude = number(require(t, "value", wt), wt + ".value");
      } else if (type == "step") {
        term.kind = sim::ReferenceTerm::Kind::step;
        term.amplitude = number(require(t, "value", wt), wt + ".value");
        term.t0 = numberOr(t, "t", 0, wt);
      } else if (type == "ramp") {
        term.kind = sim::ReferenceTerm::Kind::ramp;
        term.amplitude = number(require(t, "rate", wt), wt + ".rate");
        term.t0 = numberOr(t, "t", 0, wt);
      } else if (type == "sine" || type == "cosine") {
        term.kind = sim::ReferenceTerm::Kind::sine;
        term.amplitude = number(require(t, "amplitude", wt), wt + ".amplitude");
        term.rate = number(require(t, "omega", wt), wt + ".omega");
        term.phase = numberOr(t, "phase", 0, wt) + (type == "cosine" ? std::numbers::pi / 2 : 0.0);
      } else if (type == "exp") {
        term.kind = sim::ReferenceTerm::Kind::exp;
        term.amplitude = number(require(t, "amplitude", wt), wt + ".amplitude");
        term.rate = number(require(t, "rate", wt), wt + ".rate");
      } else {
        throw ScenarioError(wt + ".type: '" + type + "'; allowed: constant, step, ramp, sine, cosine, exp",
                            {"constant", "step", "ramp", "sine", "cosine", "exp"});
      }
      jr.terms.push_back(term);
    }
    out.push_back(std::move(jr));
  }
  return sim::JointSpaceReference(std::move(out));
}

}  // namespace rl::lab
