// The run loop: the ch2-regulation baseline, determinism, stop, live parameter
// changes, divergence, statuses.
#include "robustlab/lab/output.hpp"
#include "robustlab/lab/run.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <tuple>

using namespace rl;

namespace {

const lab::ScenarioLibrary& library() {
  static const lab::ScenarioLibrary lib;
  return lib;
}

std::string csvOf(const lab::Run& run) {
  std::ostringstream os;
  lab::writeCsv(run.recorder(), os);
  return os.str();
}

TEST(RunLoop, SmcRegulatesBothJointsOfTheArmToOneRadian) {
  lab::RunOptions opt;
  opt.controller = "smc";
  lab::Run run(lab::buildExperiment(library().get("ch2-regulation"), opt));
  run.runToEnd();
  ASSERT_EQ(run.status(), lab::RunStatus::completed);
  const auto m = lab::runMetrics(run);
  ASSERT_EQ(m.size(), 2u);
  const auto& rec = run.recorder();
  for (int j = 0; j < 2; ++j) {
    const auto last = rec.published() - 1;
    EXPECT_NEAR(rec.at(last, static_cast<std::size_t>(rec.channelIndex(sim::indexedName("q_true", j + 1)))), 1.0, 1e-3);
    ASSERT_TRUE(m[static_cast<std::size_t>(j)].e_ss.value);
    EXPECT_LT(std::abs(*m[static_cast<std::size_t>(j)].e_ss.value), 1e-3);
    ASSERT_TRUE(m[static_cast<std::size_t>(j)].settling_time.value);
    EXPECT_LT(*m[static_cast<std::size_t>(j)].settling_time.value, 1.5);
  }
  // The last sample is at t = duration and the row count is N + 1.
  EXPECT_EQ(rec.published(), 10001u);
  EXPECT_DOUBLE_EQ(rec.at(rec.published() - 1, 0), 5.0);
}

TEST(RunLoop, SameSeedGivesByteIdenticalCsvAndAnotherSeedDoesNot) {
  nlohmann::json raw = library().get("ch2-regulation").raw;
  raw["sensing"] = {{"noise", 1e-4}, {"velocity", "pseudo_differentiator"}, {"T", 0.001}};
  const auto noisy = lab::parseScenario(raw);
  auto runWith = [&](std::uint64_t seed) {
    lab::RunOptions opt;
    opt.seed = seed;
    opt.duration = 1.0;
    lab::Run run(lab::buildExperiment(noisy, opt));
    run.runToEnd();
    return csvOf(run);
  };
  const auto a = runWith(5), b = runWith(5), c = runWith(6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_EQ(a.substr(0, a.find('\n')),
            "t,q1,qd1,e1,tau1,q2,qd2,e2,tau2,s1,s2,q_true1,dq1,dq_true1,dqd1,q_true2,dq2,dq_true2,dqd2");
}

// The chunks of an ended run are kept for the next one (up to the pool's
// limit) and the next run's samples are its own: the same run twice records
// the same series, and a run after a longer one reads nothing of it.
TEST(RecorderPool, ChunksOfAnEndedRunServeTheNextWithinTheLimit) {
  const rl::lab::ScenarioLibrary lib;
  rl::lab::RunOptions opt;
  opt.duration = 5;
  auto runOnce = [&](double duration) {
    rl::lab::RunOptions o = opt;
    o.duration = duration;
    rl::lab::Run run(rl::lab::buildExperiment(*lib.find("ch2-regulation"), o));
    run.runToEnd();
    EXPECT_EQ(run.end().status, rl::lab::RunStatus::completed);
    std::ostringstream csv;
    rl::lab::writeCsv(run.recorder(), csv);
    return std::make_pair(csv.str(), run.recorder().allocatedBytes());
  };
  rl::lab::Recorder::setChunkPoolLimit(std::size_t{32} << 20);
  const std::size_t before = rl::lab::Recorder::chunkPoolBytes();
  const auto [first, bytes] = runOnce(5);
  const std::size_t kept = rl::lab::Recorder::chunkPoolBytes();
  EXPECT_EQ(kept, before + bytes) << "the ended run's chunks are kept";
  const auto [second, bytes2] = runOnce(5);
  EXPECT_EQ(second, first) << "a run on reused chunks records the same series";
  EXPECT_EQ(rl::lab::Recorder::chunkPoolBytes(), kept) << "the second run took the chunks and gave them back";
  const auto [shorter, bytes3] = runOnce(0.3);
  EXPECT_LT(bytes3, bytes);
  EXPECT_EQ(std::count(shorter.begin(), shorter.end(), '\n'), 1 + 601) << "header and 601 rows";
  // A limit below what is kept gives the rest back; 0 keeps nothing.
  rl::lab::Recorder::setChunkPoolLimit(bytes / 2);
  EXPECT_LE(rl::lab::Recorder::chunkPoolBytes(), bytes / 2);
  rl::lab::Recorder::setChunkPoolLimit(0);
  EXPECT_EQ(rl::lab::Recorder::chunkPoolBytes(), 0u);
  runOnce(5);
  EXPECT_EQ(rl::lab::Recorder::chunkPoolBytes(), 0u);
  rl::lab::Recorder::setChunkPoolLimit(std::size_t{32} << 20);
}

// A channel the run does not have (channelIndex −1 cast to an index) read a
// neighbouring channel's values, or past the chunk; now it is refused by name.
TEST(RecorderPool, ColumnOfAChannelTheRunDoesNotHaveIsRefused) {
  const rl::lab::ScenarioLibrary lib;
  rl::lab::RunOptions opt;
  opt.duration = 0.01;
  rl::lab::Run run(rl::lab::buildExperiment(*lib.find("ch2-regulation"), opt));
  run.runToEnd();
  const auto& rec = run.recorder();
  ASSERT_EQ(rec.channelIndex("Fe_z"), -1);
  try {
    (void)rec.column(static_cast<std::size_t>(rec.channelIndex("Fe_z")));
    ADD_FAILURE() << "no error";
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("the run has " + std::to_string(rec.channelCount())), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(rec.column(0).size(), rec.published());
}

TEST(RunLoop, StopRequestEndsTheRunWithStatusStopped) {
  lab::Run run(lab::buildExperiment(library().get("ch2-regulation"), {}));
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(run.step());
  run.requestStop();
  EXPECT_FALSE(run.step());
  EXPECT_EQ(run.status(), lab::RunStatus::stopped);
  EXPECT_NEAR(run.end().t, 100 * 5e-4, 1e-12);
  EXPECT_EQ(run.recorder().published(), 100u);
}

TEST(RunLoop, ParameterChangeIsAppliedAtTheNextStepAndRecordedAsAnEvent) {
  auto exp = lab::buildExperiment(library().get("ch2-regulation"), {});
  const int kIndex = ctrl::indexOf(exp.controller->info().params, "W");
  lab::Run run(std::move(exp));
  for (int k = 0; k < 400; ++k) run.step();
  const double values[2] = {5.0, 6.0};
  ASSERT_TRUE(run.postParamChange(kIndex, values));
  EXPECT_EQ(run.eventCount(), 0u);
  run.step();
  ASSERT_EQ(run.eventCount(), 1u);
  const auto& ev = run.event(0);
  EXPECT_NEAR(ev.t, 400 * 5e-4, 1e-12);
  EXPECT_EQ(ev.count, 2);
  EXPECT_EQ(ev.oldValues[0], 100.0);
  EXPECT_EQ(ev.newValues[1], 6.0);
  EXPECT_EQ(run.experiment().controller->params().at("W"), (std::vector<double>{5.0, 6.0}));
  run.runToEnd();
  const auto j = lab::runJson(run, lab::runMetrics(run));
  ASSERT_EQ(j.at("events").size(), 1u);
  EXPECT_EQ(j.at("events")[0].at("name"), "W");
}

// "Run again" repeats a run's gain changes as scheduled ones: a run with changes posted live before
// steps 400 and 1300 and a run that schedules them at those events' times are the same run, bit for bit.
TEST(RunLoop, ScheduledGainChangesRepeatLiveOnesBitForBit) {
  const auto& s = library().get("ch2-regulation");
  auto exp = lab::buildExperiment(s, {});
  const int w = ctrl::indexOf(exp.controller->info().params, "W");
  const int k = ctrl::indexOf(exp.controller->info().params, "k");
  lab::Run live(std::move(exp));
  for (int i = 0; i < 400; ++i) live.step();
  const double wv[2] = {5.0, 6.0};
  ASSERT_TRUE(live.postParamChange(w, wv));
  for (int i = 400; i < 1300; ++i) live.step();
  const double kv[2] = {2.5, 2.5};
  ASSERT_TRUE(live.postParamChange(k, kv));
  live.runToEnd();
  ASSERT_EQ(live.eventCount(), 2u);

  lab::RunOptions opt;
  const auto events = lab::runJson(live, lab::runMetrics(live)).at("events");
  // Given out of order, and k as one value for both joints: the schedule sorts and expands them.
  opt.gainChanges = {{events[1].at("t").get<double>(), "k", {2.5}},
                     {events[0].at("t").get<double>(), "W", events[0].at("new").get<std::vector<double>>()}};
  lab::Run again(lab::buildExperiment(s, opt));
  again.runToEnd();
  ASSERT_EQ(again.eventCount(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(again.event(i).t, live.event(i).t);
    EXPECT_EQ(again.event(i).paramIndex, live.event(i).paramIndex);
    EXPECT_EQ(again.event(i).newValues, live.event(i).newValues);
    EXPECT_EQ(again.event(i).oldValues, live.event(i).oldValues);
    EXPECT_TRUE(again.event(i).scheduled);
    EXPECT_FALSE(live.event(i).scheduled);
  }
  const auto& a = live.recorder();
  const auto& b = again.recorder();
  ASSERT_EQ(a.published(), b.published());
  for (std::size_t r = 0; r < a.published(); ++r)
    for (std::size_t c = 0; c < a.channels().size(); ++c) ASSERT_EQ(a.at(r, c), b.at(r, c)) << "row " << r << " channel " << c;
  EXPECT_EQ(lab::runJson(again, lab::runMetrics(again)).at("events")[0].at("scheduled"), true);

  // Without the changes the run differs (the comparison above can fail).
  lab::Run plain(lab::buildExperiment(s, {}));
  plain.runToEnd();
  bool differs = false;
  for (std::size_t r = 0; r < a.published() && !differs; ++r) differs = a.at(r, 4) != plain.recorder().at(r, 4);
  EXPECT_TRUE(differs);
}

TEST(RunLoop, ScheduledGainChangesAreCheckedLikeLiveOnes) {
  const auto& s = library().get("ch2-regulation");
  auto message = [&](std::vector<lab::GainChangeRequest> g) {
    lab::RunOptions opt;
    opt.gainChanges = std::move(g);
    try {
      lab::buildExperiment(s, opt);
    } catch (const lab::ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message({{1.0, "W", {20}}}), "accepted");
  EXPECT_NE(message({{1.0, "zzz", {1}}}).find("has no parameter 'zzz'; tunable: lambda, k, W, D"), std::string::npos);
  EXPECT_NE(message({{5.0, "W", {20}}}).find("outside the run; allowed: [0, 5) s"), std::string::npos) << message({{5.0, "W", {20}}});
  EXPECT_NE(message({{-0.1, "W", {20}}}).find("gain change 1 ('W' at t = -0.1 s)"), std::string::npos);
  EXPECT_NE(message({{1.0, "W", {20}}, {1.0, "k", {-5}}}).find("gain change 2 ('k' at t = 1 s): "), std::string::npos);
  EXPECT_NE(message({{1.0, "k", {1, 2, 3}}}).find("gain change 1"), std::string::npos);
  EXPECT_NE(message(std::vector<lab::GainChangeRequest>(lab::kMaxGainChanges + 1, {1.0, "W", {20}})).find("at most 1000"),
            std::string::npos);
}

TEST(RunLoop, StateBeyondTheScenarioBoundEndsAsDivergedAtThatStep) {
  nlohmann::json raw = library().get("ch2-regulation").raw;
  raw["bounds"] = {{"state", 0.5}};
  const auto s = lab::parseScenario(raw);
  lab::Run run(lab::buildExperiment(s, {}));
  run.runToEnd();
  EXPECT_EQ(run.status(), lab::RunStatus::diverged);
  EXPECT_STREQ(run.end().cause, "plant state beyond the scenario bound");
  EXPECT_GT(run.end().t, 0.0);
  EXPECT_LT(run.end().t, 0.1);
  // The recording stops where it happened.
  const auto& rec = run.recorder();
  EXPECT_NEAR(rec.at(rec.published() - 1, 0), run.end().t - 5e-4, 1e-9);
}

TEST(RunLoop, UnknownControllerAndBadParametersAreClearErrors) {
  const auto& s = library().get("ch2-regulation");
  lab::RunOptions opt;
  opt.controller = "nope";
  try {
    lab::buildExperiment(s, opt);
    FAIL();
  } catch (const lab::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("allowed: smc"), std::string::npos) << e.what();
    EXPECT_FALSE(e.allowed().empty());
  }
  opt.controller = "smc";
  opt.params = {{"k", {1, 2, 3}}};
  EXPECT_THROW(lab::buildExperiment(s, opt), lab::ScenarioError);
  opt.params = {{"zzz", {1}}};
  try {
    lab::buildExperiment(s, opt);
    FAIL();
  } catch (const lab::ScenarioError& e) {
    EXPECT_EQ(e.allowed(), (std::vector<std::string>{"lambda", "k", "W", "D"}));
  }
  opt.params = {};
  opt.duration = -1;
  EXPECT_THROW(lab::buildExperiment(s, opt), lab::ScenarioError);
}

}  // namespace

namespace {
// Issue 17 #1: ch3-impedance's x_d (m) went through the joint reference slot,
// so e = q − x_d mixed rad and m. A task-space run records x, x_d, e_x and the
// contact force per axis and computes the metrics on them, in m and N.
TEST(TaskSpaceRun, RecordsTaskChannelsAndMetricsInMetresAndNewtons) {
  const auto& s = library().get("ch3-impedance");
  lab::RunOptions opt;
  opt.duration = 0.3;
  lab::Run run(lab::buildExperiment(s, opt));
  run.runToEnd();
  ASSERT_EQ(run.status(), lab::RunStatus::completed) << run.end().cause;
  const auto& rec = run.recorder();
  // No joint reference channels: there is no q_d.
  EXPECT_LT(rec.channelIndex("qd1"), 0);
  EXPECT_LT(rec.channelIndex("e1"), 0);
  EXPECT_LT(rec.channelIndex("dqd1"), 0);
  for (const auto& [name, group, unit] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"x1", "x", "m"}, {"xd2", "x_d", "m"}, {"ex3", "e_x", "m"}, {"f3", "force", "N"}, {"tau1", "tau", "N·m"}}) {
    const int c = rec.channelIndex(name);
    ASSERT_GE(c, 0) << name;
    EXPECT_EQ(rec.channels()[static_cast<std::size_t>(c)].group, group) << name;
    EXPECT_EQ(rec.channels()[static_cast<std::size_t>(c)].unit, unit) << name;
  }
  // x at t = 0 is the tool at q = 0, [0, 0, 0.56] m (plus the position noise); x_d(0) = [0.3, 0.3, 0.3].
  const auto x = rec.row(0);
  EXPECT_NEAR(x[static_cast<std::size_t>(rec.channelIndex("x3"))], 0.56, 1e-3);
  EXPECT_NEAR(x[static_cast<std::size_t>(rec.channelIndex("xd1"))], 0.3, 1e-12);
  EXPECT_NEAR(x[static_cast<std::size_t>(rec.channelIndex("ex3"))], 0.26, 1e-3);
  // The tool reaches the z wall within 0.3 s: a contact force is recorded.
  double fz = 0;
  for (double v : rec.column(static_cast<std::size_t>(rec.channelIndex("f3")))) fz = std::max(fz, std::abs(v));
  EXPECT_GT(fz, 1.0);
  // Metrics per axis on e_x (m), the contact force as the axis's effort (N).
  const auto doc = lab::runJson(run, lab::runMetrics(run));
  EXPECT_EQ(doc.at("reference_space"), "task");
  ASSERT_EQ(doc.at("axes").size(), 3u);
  const auto& z = doc.at("axes")[2];
  EXPECT_EQ(z.at("name"), "z");
  EXPECT_EQ(z.at("unit"), "m");
  EXPECT_EQ(z.at("effort_unit"), "N");
  EXPECT_NEAR(z.at("metrics").at("e_peak").get<double>(), 0.26, 0.01);
  EXPECT_NEAR(z.at("metrics").at("u_max").get<double>(), fz, 1e-12);
  // The joints keep their torque metrics; their error metrics say why they are null.
  const auto& j1 = doc.at("joints")[0];
  EXPECT_TRUE(j1.at("metrics").at("masse").is_null());
  EXPECT_NE(j1.at("reasons").at("masse").get<std::string>().find("per axis"), std::string::npos);
  EXPECT_GT(j1.at("metrics").at("u_max").get<double>(), 0.0);
  // The table prints the axes with their units.
  std::ostringstream table;
  lab::printMetricsTable({{"scenario", s.id}, {"runs", nlohmann::json::array({doc})}}, table);
  EXPECT_NE(table.str().find("z       variable_c2"), std::string::npos) << table.str();
  EXPECT_NE(table.str().find("m,N"), std::string::npos) << table.str();
}

// Joint-space presets keep their layout exactly.
TEST(TaskSpaceRun, JointSpaceLayoutIsUnchanged) {
  lab::RunOptions opt;
  opt.duration = 0.01;
  lab::Run run(lab::buildExperiment(library().get("ch2-regulation"), opt));
  const auto& ch = run.recorder().channels();
  std::string names;
  for (std::size_t i = 0; i < 9; ++i) names += ch[i].name + ",";
  EXPECT_EQ(names, "t,q1,qd1,e1,tau1,q2,qd2,e2,tau2,");
  EXPECT_GE(run.recorder().channelIndex("dqd2"), 0);
  EXPECT_LT(run.recorder().channelIndex("x1"), 0);
}
}  // namespace
