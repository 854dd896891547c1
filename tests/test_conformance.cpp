// One conformance suite over every registered controller. Each controller is
// exercised on the first preset that lists it, on the nominal plant:
//  - its defaults validate;
//  - a 10 s closed loop completes with finite samples;
//  - reset() restores the initial state (the same inputs give the same outputs);
//  - the actuator's torque limit is honoured;
//  - its schema, signals and conditions are well formed.
#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/run.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace rl;

namespace {

const lab::ScenarioLibrary& library() {
  static const lab::ScenarioLibrary lib;
  return lib;
}

const lab::Scenario* presetFor(const std::string& id) {
  for (const auto& s : library().all())
    if (s.findController(id)) return &s;
  return nullptr;
}

class Conformance : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    scenario = presetFor(GetParam());
    ASSERT_NE(scenario, nullptr) << "controller '" << GetParam() << "' is listed by no preset";
  }
  lab::RunOptions options(double duration) const {
    lab::RunOptions o;
    o.controller = GetParam();
    o.idealPlant = true;
    o.duration = duration;
    return o;
  }
  const lab::Scenario* scenario = nullptr;
};

TEST_P(Conformance, DefaultsValidate) {
  const auto* entry = ctrl::findController(GetParam());
  ASSERT_NE(entry, nullptr);
  ctrl::ParamValues defaults;
  for (const auto& p : entry->info.params) defaults[p.name] = {p.defaultValue};
  EXPECT_FALSE(ctrl::validate(entry->info.params, scenario->dof, defaults));
  // And the preset's own gains.
  EXPECT_FALSE(ctrl::validate(entry->info.params, scenario->dof, scenario->findController(GetParam())->params));
}

TEST_P(Conformance, TenSecondClosedLoopOnTheNominalPlantHasNoNaN) {
  lab::Run run(lab::buildExperiment(*scenario, options(10.0)));
  run.runToEnd();
  EXPECT_EQ(run.status(), lab::RunStatus::completed) << run.end().cause << " at t = " << run.end().t;
  const auto& rec = run.recorder();
  ASSERT_GT(rec.published(), 100u);
  for (std::size_t r = 0; r < rec.published(); ++r)
    for (double v : rec.row(r)) ASSERT_TRUE(std::isfinite(v)) << "row " << r;
}

TEST_P(Conformance, ResetRestoresTheInitialState) {
  auto exp = lab::buildExperiment(*scenario, options(1.0));
  auto& c = *exp.controller;
  const int n = scenario->dof;
  sim::Vec q = exp.q0, qd = exp.qd0, qdd = sim::Vec::Zero(n), tauPrev = sim::Vec::Zero(n), f;
  sim::ReferenceSample ref(n), task(exp.taskReference ? exp.taskReference->dof() : 0);
  std::vector<double> signals(c.signals().size());
  sim::Vec tau = sim::Vec::Zero(n);
  auto pass = [&]() {
    std::vector<double> out;
    for (int k = 0; k < 200; ++k) {
      const double t = k * scenario->controlPeriod;
      if (exp.reference) exp.reference->evaluate(t, ref);
      else exp.taskReference->evaluate(t, task);
      // A fixed, state-independent input sequence.
      for (int i = 0; i < n; ++i) {
        q[i] = exp.q0[i] + 0.05 * std::sin(3 * t + i);
        qd[i] = 0.15 * std::cos(3 * t + i);
        qdd[i] = -0.45 * std::sin(3 * t + i);
      }
      const ctrl::ControlInput in{t, q, qd, qdd, ref.q, ref.qd, ref.qdd, ref.qddd, tauPrev, f,
                                  exp.taskReference ? &task : nullptr};
      if (k == 0) c.reset(in);
      EXPECT_EQ(c.compute(in, tau, signals), ctrl::ControlStatus::ok);
      tauPrev = tau;
      out.insert(out.end(), tau.data(), tau.data() + n);
      out.insert(out.end(), signals.begin(), signals.end());
    }
    return out;
  };
  const auto first = pass();
  tauPrev.setZero();
  const auto second = pass();
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t i = 0; i < first.size(); ++i) ASSERT_EQ(first[i], second[i]) << "output " << i << " differs after reset";
}

TEST_P(Conformance, TorqueLimitIsHonoured) {
  // The preset with a tight actuator limit imposed.
  nlohmann::json raw = scenario->raw;
  std::vector<double> limit(static_cast<std::size_t>(scenario->dof), 1.0);
  if (raw["plant"].contains("torque_limit") && raw["plant"]["torque_limit"].is_array())
    for (std::size_t i = 0; i < limit.size(); ++i)
      limit[i] = std::min(1.0, raw["plant"]["torque_limit"][i].get<double>());
  raw["plant"]["torque_limit"] = limit;
  raw["bounds"] = {{"state", 1e9}};
  const auto tight = lab::parseScenario(raw);
  lab::Run run(lab::buildExperiment(tight, options(1.0)));
  run.runToEnd();
  const auto& rec = run.recorder();
  for (int i = 0; i < scenario->dof; ++i) {
    const int ch = rec.channelIndex(sim::indexedName("tau", i + 1));
    ASSERT_GE(ch, 0);
    for (std::size_t r = 0; r < rec.published(); ++r)
      ASSERT_LE(std::abs(rec.at(r, static_cast<std::size_t>(ch))), limit[static_cast<std::size_t>(i)] + 1e-12);
  }
}

TEST_P(Conformance, SchemaSignalsAndConditionsAreWellFormed) {
  auto exp = lab::buildExperiment(*scenario, options(1.0));
  const auto& info = exp.controller->info();
  EXPECT_EQ(info.id, GetParam());
  EXPECT_FALSE(info.law.empty());
  EXPECT_FALSE(info.equations.empty());
  for (const auto& s : exp.controller->signals()) {
    EXPECT_FALSE(s.name.empty());
    EXPECT_FALSE(s.description.empty()) << s.name;
    EXPECT_GE(s.joint, -1) << s.name;
    EXPECT_LT(s.joint, scenario->dof) << s.name;
  }
  const auto conds = exp.controller->conditions();
  EXPECT_FALSE(conds.empty()) << "every controller states at least one stability condition";
  for (const auto& c : conds) {
    EXPECT_FALSE(c.equation.empty()) << c.id;
    EXPECT_FALSE(c.statement.empty()) << c.id;
    EXPECT_EQ(c.holds, c.margin > 0 || (c.margin == 0 && c.holds)) << c.id;
    EXPECT_TRUE(std::isfinite(c.margin)) << c.id;
  }
  // Every parameter can be written and read back without allocation-size surprises.
  for (std::size_t i = 0; i < info.params.size(); ++i) {
    std::vector<double> buf(static_cast<std::size_t>(scenario->dof));
    const auto n = exp.controller->getParam(static_cast<int>(i), buf);
    EXPECT_EQ(n, info.params[i].shape == ctrl::Shape::scalar ? 1u : static_cast<std::size_t>(scenario->dof));
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, Conformance, ::testing::ValuesIn(ctrl::controllerIds()),
                         [](const auto& p) { return p.param; });

}  // namespace
