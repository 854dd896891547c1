// Building an experiment from a preset and a request (buildExperiment), and
// the channel layout of its runs.
#include "robustlab/lab/run.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/json_util.hpp"
#include "robustlab/lab/numbers.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/lab/plants.hpp"

#include <algorithm>
#include <cmath>

namespace rl::lab {

using namespace json_util;

namespace {

// The request's gain changes, validated like live ones (a tunable parameter, a
// value in its range) at a time inside the run, at their control steps.
std::vector<ScheduledChange> scheduleOf(const std::vector<GainChangeRequest>& changes, const ctrl::ControllerInfo& info,
                                        int dof, double Ts, double duration) {
  if (changes.size() > kMaxGainChanges)
    throw ScenarioError("at most " + std::to_string(kMaxGainChanges) + " gain changes can be scheduled; got " +
                        std::to_string(changes.size()));
  std::vector<std::string> tunable;
  for (const auto& spec : info.params)
    if (spec.tunable) tunable.push_back(spec.name);
  std::string list;
  for (const auto& n : tunable) list += (list.empty() ? "" : ", ") + n;
  std::vector<ScheduledChange> out;
  for (std::size_t i = 0; i < changes.size(); ++i) {
    const auto& g = changes[i];
    const std::string w = "gain change " + std::to_string(i + 1) + " ('" + g.name + "' at t = " + numparse::format(g.t) + " s)";
    const ctrl::ParamSpec* spec = ctrl::findSpec(info.params, g.name);
    if (!spec)
      throw ScenarioError(w + ": controller '" + info.id + "' has no parameter '" + g.name + "'; tunable: " + list, tunable);
    if (!spec->tunable)
      throw ScenarioError(w + ": '" + g.name + "' cannot change during a run (it sizes or initialises the controller); tunable: " +
                              list,
                          tunable);
    if (!std::isfinite(g.t) || g.t < 0 || g.t >= duration)
      throw ScenarioError(w + ": t = " + numparse::format(g.t) + " s is outside the run; allowed: [0, " + numparse::format(duration) + ") s");
    if (auto err = ctrl::validate(info.params, dof, {{g.name, g.value}})) throw ScenarioError(w + ": " + err->message, err->allowed);
    const auto full = ctrl::expand(*spec, dof, g.value);
    ScheduledChange c;
    // The step a live change at t was applied at: t is a whole number of periods (up to rounding), else the next one.
    const double k = g.t / Ts;
    c.step = std::llround(k);
    if (std::abs(k - static_cast<double>(c.step)) > 1e-6) c.step = static_cast<long long>(std::ceil(k));
    c.index = ctrl::indexOf(info.params, g.name);
    c.count = static_cast<int>(std::min<std::size_t>(full.size(), kMaxDof));
    std::copy_n(full.begin(), c.count, c.values.begin());
    out.push_back(c);
  }
  std::stable_sort(out.begin(), out.end(), [](const ScheduledChange& a, const ScheduledChange& b) { return a.step < b.step; });
  return out;
}

}  // namespace

Experiment buildExperiment(const Scenario& s, const RunOptions& opt) {
  Experiment e;
  e.scenario = &s;
  const ComparedController* preset = nullptr;
  if (!opt.variant.empty()) {
    preset = s.findVariant(opt.variant);
    if (!preset) {
      std::vector<std::string> keys;
      std::string list;
      for (const auto& c : s.controllers) {
        keys.push_back(c.variant);
        list += (list.empty() ? "" : ", ") + c.variant;
      }
      throw ScenarioError("scenario '" + s.id + "' has no variant '" + opt.variant + "'; allowed: " + list, keys);
    }
    if (!opt.controller.empty() && opt.controller != preset->id)
      throw ScenarioError("variant '" + opt.variant + "' of scenario '" + s.id + "' runs controller '" + preset->id +
                          "', not '" + opt.controller + "'");
  }
  e.controllerId = preset ? preset->id : opt.controller.empty() ? s.controllers.front().id : opt.controller;
  if (!preset) preset = s.findController(e.controllerId);
  if (preset) e.variant = preset->variant;
  const auto* entry = ctrl::findController(e.controllerId);
  if (!entry) {
    std::string list;
    for (const auto& id : ctrl::controllerIds()) list += (list.empty() ? "" : ", ") + id;
    throw ScenarioError("unknown controller '" + e.controllerId + "'; allowed: " + list, ctrl::controllerIds());
  }
  // A controller tracks either joint or task-space references: pair it only with presets of its space.
  if (entry->info.reference != s.referenceSpace) {
    const bool task = s.referenceSpace == ctrl::ReferenceSpace::task;
    std::vector<std::string> fit;
    std::string list;
    for (const auto& id : ctrl::controllerIds())
      if (ctrl::findController(id)->info.reference == s.referenceSpace) {
        fit.push_back(id);
        list += (list.empty() ? "" : ", ") + id;
      }
    throw ScenarioError("controller '" + e.controllerId + "' tracks " + (task ? "joint" : "task-space") +
                            " references, but scenario '" + s.id + "' gives a " + (task ? "task-space (x_d)" : "joint (q_d)") +
                            " reference; allowed: " + list,
                        fit);
  }
  // Whole control periods: a duration between two is rounded, and the run says so.
  const double asked = opt.duration.value_or(s.duration);
  controlSteps(s, asked, &e.duration);
  if (std::abs(e.duration - asked) > 1e-9 * asked)
    e.notes.push_back("duration " + lab::numparse::format(asked) + " s is not a whole number of control periods (Ts = " +
                      lab::numparse::format(s.controlPeriod) + " s): running " + lab::numparse::format(e.duration) + " s (" +
                      std::to_string(std::llround(e.duration / s.controlPeriod)) + " periods)");
  e.seed = opt.seed.value_or(static_cast<std::uint64_t>(numberOr(s.raw, "seed", 1, "scenario")));

  PlantBuild built;
  try {
    built = buildPlant(s, opt.idealPlant, entry->info.command);
  } catch (const std::invalid_argument& ex) {
    throw ScenarioError("scenario '" + s.id + "'.plant: " + ex.what());
  }
  e.plant = std::move(built.plant);
  auto sensing = buildSensing(s, e.seed);
  if (opt.idealPlant) sensing.noise = 0;
  e.sensor = std::make_unique<sim::Sensor>(s.dof, s.controlPeriod, sensing);
  if (s.referenceSpace == ctrl::ReferenceSpace::task) {
    e.taskReference = std::make_unique<sim::JointSpaceReference>(buildReference(s));
    e.kinematicsModel = buildModel(s.raw.at("plant"), "scenario '" + s.id + "'.plant");
    e.kinematics = dynamic_cast<const sim::TaskSpaceModel*>(e.kinematicsModel.get());
    if (!e.kinematics || e.kinematics->taskDim() != static_cast<int>(s.axisNames.size()))
      throw ScenarioError("scenario '" + s.id + "': a task-space reference needs a plant model with tool kinematics; "
                          "allowed models: cool3, cool7", {"cool3", "cool7"});
  } else {
    e.reference = std::make_unique<sim::JointSpaceReference>(buildReference(s));
  }
  if (s.raw.contains("bounds")) e.stateBound = numberOr(s.raw.at("bounds"), "state", 1e6, "scenario.bounds");

  // Parameters: controller defaults < the scenario's gains < the request's.
  ctrl::ParamValues params;
  if (preset) params = preset->params;
  if (auto err = ctrl::validate(entry->info.params, s.dof, opt.params)) throw ScenarioError(err->message, err->allowed);
  for (const auto& [k, v] : opt.params) params[k] = v;
  ctrl::ControllerContext ctx{s.dof, s.controlPeriod, built.nominal, e.plant->torqueLimit()};
  try {
    e.controller = ctrl::makeController(e.controllerId, ctx, params);
  } catch (const std::invalid_argument& ex) {
    throw ScenarioError(ex.what());
  }
  e.schedule = scheduleOf(opt.gainChanges, entry->info, s.dof, e.plant->controlPeriod(), e.duration);

  // Initial state, optionally relative to the reference at t = 0.
  e.q0 = sim::Vec::Zero(s.dof);
  e.qd0 = sim::Vec::Zero(s.dof);
  if (s.raw.contains("initial")) {
    const json& init = s.raw.at("initial");
    const std::string w = "scenario '" + s.id + "'.initial";
    if (init.contains("q")) e.q0 = Eigen::Map<const sim::Vec>(perJoint(init.at("q"), s.dof, w + ".q").data(), s.dof);
    if (init.contains("qd")) e.qd0 = Eigen::Map<const sim::Vec>(perJoint(init.at("qd"), s.dof, w + ".qd").data(), s.dof);
    if (init.value("relative_to_reference", false) && e.reference) {
      sim::ReferenceSample r(s.dof);
      e.reference->evaluate(0.0, r);
      e.q0 += r.q;
      e.qd0 += r.qd;
    }
  }
  return e;
}

std::vector<Channel> channelLayout(const Experiment& e) {
  const int n = e.plant->dof();
  const auto names = e.scenario ? e.scenario->jointNames : e.plant->jointNames();
  const bool task = e.taskReference != nullptr;
  std::vector<Channel> ch;
  // Channels the run computes from others are declared so (Derivation): t = k·Ts, and the
  // velocity estimate from the measured position when the pseudo-differentiator makes it.
  ch.push_back({"t", "s", "time", -1, "time", {Derivation::Kind::row_times, -1, e.plant->controlPeriod(), 0}});
  std::vector<int> qColumn;
  // Units: prismatic joints (the cart) in m and N, revolute in rad and N·m.
  auto posUnit = [&](int i) { return names[static_cast<std::size_t>(i)] == "y" ? std::string("m") : std::string("rad"); };
  auto forceUnit = [&](int i) { return names[static_cast<std::size_t>(i)] == "y" ? std::string("N") : std::string("N·m"); };
  for (int i = 0; i < n; ++i) {
    const auto& jn = names[static_cast<std::size_t>(i)];
    qColumn.push_back(static_cast<int>(ch.size()));
    ch.push_back({sim::indexedName("q", i + 1), posUnit(i), "q", i, "measured position " + jn});
    if (!task) {
      ch.push_back({sim::indexedName("qd", i + 1), posUnit(i), "q_d", i, "reference q_d " + jn});
      ch.push_back({sim::indexedName("e", i + 1), posUnit(i), "e", i, "error e = q − q_d " + jn});
    }
    ch.push_back({sim::indexedName("tau", i + 1), forceUnit(i), "tau", i, "applied torque " + jn});
  }
  if (task) {
    const auto& axes = e.scenario->axisNames;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      const int ai = static_cast<int>(a);
      ch.push_back({sim::indexedName("x", ai + 1), "m", "x", ai, "tool position " + axes[a]});
      ch.push_back({sim::indexedName("xd", ai + 1), "m", "x_d", ai, "task reference x_d " + axes[a]});
      ch.push_back({sim::indexedName("ex", ai + 1), "m", "e_x", ai, "task error e_x = x − x_d " + axes[a]});
      ch.push_back({sim::indexedName("f", ai + 1), "N", "force", ai, "contact force F_e " + axes[a]});
    }
  }
  for (const auto& sig : e.controller->signals()) ch.push_back({sig.name, sig.unit, "signal", sig.joint, sig.description});
  for (int i = 0; i < n; ++i) {
    const auto& jn = names[static_cast<std::size_t>(i)];
    ch.push_back({sim::indexedName("q_true", i + 1), posUnit(i), "q_true", i, "true position " + jn});
    Channel dq{sim::indexedName("dq", i + 1), posUnit(i) + "/s", "dq", i, "velocity estimate " + jn};
    if (e.sensor && e.sensor->config().velocity == sim::VelocitySource::pseudo_differentiator) {
      const auto f = e.sensor->velocityFilter();
      dq.derivation = {Derivation::Kind::filtered_difference, qColumn[static_cast<std::size_t>(i)], f.a, f.b};
    }
    ch.push_back(std::move(dq));
    ch.push_back({sim::indexedName("dq_true", i + 1), posUnit(i) + "/s", "dq_true", i, "true velocity " + jn});
    if (!task) ch.push_back({sim::indexedName("dqd", i + 1), posUnit(i) + "/s", "dq_d", i, "reference velocity " + jn});
  }
  // The measured position of a simulated sensor: the true one, the seeded noise, the quantisation.
  if (e.sensor && !e.plant->measuresItself()) {
    const auto& sc = e.sensor->config();
    if (sc.noise > 0 || sc.quantum > 0)
      for (int i = 0; i < n; ++i)
        for (std::size_t k = 0; k < ch.size(); ++k)
          if (ch[k].group == "q_true" && ch[k].joint == i) {
            auto& d = ch[static_cast<std::size_t>(qColumn[static_cast<std::size_t>(i)])].derivation;
            d = {Derivation::Kind::sensor, static_cast<int>(k), sc.noise, sc.quantum};
            d.seed = sc.seed;
            d.draws = n;
            d.lane = i;
          }
  }
  return ch;
}

}  // namespace rl::lab
