// Issue 10, finding 2, end to end: the Chapter 5 presets with their compared
// controllers through labd's hardware backend (driver process, pty) against
// `labctl hw emulate --arm cool3` track as they do in simulation — RMSE per
// joint within 2× of the same preset simulated — and end `completed`; a
// payload the servos cannot carry ends `degraded`, never `completed`.
#include "labd_hardware.hpp"

#include <gtest/gtest.h>

#include <cstdio>

using namespace labd_test;

namespace {

constexpr double kDuration = 4.0;  // s of each preset (the presets run 12 s)

json runBody(const std::string& scenario, const std::string& controller, const std::string& backend) {
  json b = {{"scenario", scenario}, {"controller", controller}, {"duration", kDuration}};
  if (backend == "hardware") b["backend"] = "hardware";
  else b["mode"] = "fast";
  return b;
}

std::vector<double> rmse(const json& run) {
  std::vector<double> out;
  for (const auto& j : run.value("metrics", json::array()))
    if (j.value("space", "joint") == "joint") out.push_back(j["metrics"].value("rmse", -1.0));
  return out;
}

json runTo(unsigned short port, const json& body, double seconds) {
  const auto r = post(port, "/api/runs", body);
  EXPECT_EQ(r.status, 201) << body.dump() << " → " << r.body;
  if (r.status != 201) return json::object();
  // A watching client, as from the dashboard (without one the arm is not held; with one that leaves it is).
  WsClient ws(port, "/ws/runs/" + std::to_string(r.j().value("id", 0LL)));
  ws.all(std::chrono::seconds(static_cast<int>(seconds)));
  return waitEnded(port, r.j().value("id", 0LL), seconds);
}

}  // namespace

TEST(LabdHardwareTracking, Chapter5PresetsTrackAsInSimulation) {
  const auto dir = freshDir("track");
  Emulator emu(dir / "arm");
  Labd labd(dir / "hw.db", {"--hardware", emu.link().string()});
  const auto port = labd.port();
  const std::vector<std::pair<std::string, std::vector<std::string>>> presets = {
      {"ch5-cool-absmc", {"servo_direct", "absmc_pid", "absmc_npid"}},
      {"ch5-cool-absmc-5ms", {"servo_direct", "absmc_pid", "absmc_npid"}},
      {"ch5-cool-abftsmc", {"servo_direct", "absmc_npid", "abftsmc"}},
  };
  for (const auto& [scenario, controllers] : presets) {
    for (const auto& controller : controllers) {
      SCOPED_TRACE(scenario + " / " + controller);
      const json sim = runTo(port, runBody(scenario, controller, "sim"), 60);
      const json hw = runTo(port, runBody(scenario, controller, "hardware"), 90);
      ASSERT_EQ(sim.value("status", ""), "completed") << sim.dump().substr(0, 400);
      EXPECT_EQ(hw.value("status", ""), "completed") << hw.value("end", json()).dump() << " "
                                                     << hw.value("hardware", json()).dump();
      EXPECT_EQ(hw.value("backend", ""), "hardware");
      // It started at q(0) after the move there, and ran the whole duration.
      EXPECT_NEAR(hw.value("t", 0.0), kDuration, 0.1) << hw.value("end", json()).dump();
      EXPECT_EQ(eventsOfType(hw, "approach_done").size(), 1u) << hw.value("events", json()).dump().substr(0, 600);
      const auto s = rmse(sim), h = rmse(hw);
      ASSERT_EQ(s.size(), 3u);
      ASSERT_EQ(h.size(), 3u);
      std::printf("%-20s %-13s RMSE sim %.3f %.3f %.3f | hardware %.3f %.3f %.3f rad; saturated %s, overruns %lld\n",
                  scenario.c_str(), controller.c_str(), s[0], s[1], s[2], h[0], h[1], h[2],
                  hw["hardware"]["joints"].dump().size() > 2 ? [&] {
                    std::string f;
                    for (const auto& j : hw["hardware"]["joints"])
                      f += (f.empty() ? "" : "/") + std::to_string(j.value("saturated_fraction", 0.0)).substr(0, 4);
                    return f;
                  }().c_str() : "-",
                  hw["hardware"].value("overruns", 0LL));
      for (int j = 0; j < 3; ++j) {
        EXPECT_GT(s[j], 0.0);
        EXPECT_LE(h[j], 2.0 * s[j]) << "joint " << j + 1 << ": hardware RMSE " << h[j] << " vs simulation " << s[j];
      }
    }
  }
  labd.kill9();
  std::filesystem::remove_all(dir);
}

// Before: runs whose commands were refused or saturated all along ended
// `completed` with metrics. A payload the servos cannot hold up (their
// 3.6 N·m) saturates the torque most of the run: `degraded`, with the share.
TEST(LabdHardwareTracking, APayloadThatForcesSaturationEndsDegraded) {
  const auto dir = freshDir("degraded");
  Emulator emu(dir / "arm", {"--payload", "1.5"});
  Labd labd(dir / "hw.db", {"--hardware", emu.link().string()});
  const auto port = labd.port();
  const json hw = runTo(port, runBody("ch5-cool-absmc", "absmc_pid", "hardware"), 90);
  EXPECT_EQ(hw.value("status", ""), "degraded") << hw.value("end", json()).dump() << " "
                                                << hw.value("hardware", json()).dump();
  EXPECT_NE(hw["end"].value("cause", "").find("saturated"), std::string::npos) << hw["end"].dump();
  ASSERT_TRUE(hw["hardware"].is_object());
  EXPECT_TRUE(hw["hardware"].value("degraded", false));
  double worst = 0;
  for (const auto& j : hw["hardware"]["joints"]) worst = std::max(worst, j.value("saturated_fraction", 0.0));
  EXPECT_GT(worst, hw["hardware"].value("saturation_share", 1.0));
  EXPECT_FALSE(eventsOfType(hw, "saturation").empty());
  // Listed as degraded.
  const json list = get(port, "/api/runs?status=degraded").j();
  EXPECT_EQ(list.value("total", 0), 1) << list.dump().substr(0, 300);
  labd.kill9();
  std::filesystem::remove_all(dir);
}
