// labd's hardware path end to end: `labctl hw emulate` serves three emulated
// RX-28s with the COOL 3-DoF dynamics on a pseudo-terminal, labd is started
// with --hardware on its link (its driver process drives the bus), and runs
// lease the arm over the real serial stack. Timing bounds are generous: the
// machine is shared.
#include "labd_hardware.hpp"

#include <gtest/gtest.h>

#include <cstring>

using namespace labd_test;

namespace {

// The thesis's 48 ms period: these tests are about state and safety, and a
// shared, loaded machine must not turn them into timing tests (the 5 ms
// preset runs in test_labd_hardware_tracking.cpp).
const char* kHwScenario = "ch5-cool-absmc";

json hardwareRun(double duration) {
  return {{"scenario", kHwScenario}, {"controller", "servo_direct"}, {"duration", duration}, {"backend", "hardware"}};
}

json with(json body, const std::string& key, const json& value) {
  body[key] = value;
  return body;
}

long long startHardwareRun(unsigned short port, const json& body) {
  const auto r = post(port, "/api/runs", body);
  EXPECT_EQ(r.status, 201) << r.body;
  return r.j().value("id", 0LL);
}

json storedRun(unsigned short port, long long id) {
  json stored = json::object();
  eventually([&] {
    stored = get(port, "/api/runs/" + std::to_string(id)).j();
    return stored.value("stored", false);
  });
  return stored;
}

}  // namespace

TEST(LabdHardware, StatusRunStoredAndOneOwnerAtATime) {
  const auto dir = freshDir("run");
  Emulator emu(dir / "arm");
  Labd labd(dir / "hw.db", {"--hardware", emu.link().string()});
  const auto port = labd.port();

  const auto status = get(port, "/api/hardware");
  ASSERT_EQ(status.status, 200) << status.body;
  const json s = status.j();
  EXPECT_EQ(s.value("backend", ""), "hardware");
  EXPECT_TRUE(s["owner"].is_null());
  EXPECT_EQ(s.value("state", ""), "ready") << s.dump();
  EXPECT_TRUE(s.value("torque_off", false)) << s.dump();
  for (const char* k : {"cycle_ms", "mean_cycle_ms", "retries", "timeouts", "checksum_errors", "failures"})
    EXPECT_TRUE(s["health"].contains(k)) << k << " missing in " << s.dump();
  EXPECT_GT(s["driver"].value("pid", 0), 0) << s.dump();

  // Hardware runs are realtime at wall-clock speed only.
  auto fast = post(port, "/api/runs", with(hardwareRun(1.5), "mode", "fast"));
  EXPECT_EQ(fast.status, 400) << fast.body;
  EXPECT_NE(fast.body.find("realtime"), std::string::npos) << fast.body;
  // A scenario whose joint count differs from the arm's: 400 naming both.
  auto mismatch = post(port, "/api/runs", {{"scenario", "ch2-regulation"}, {"backend", "hardware"}});
  EXPECT_EQ(mismatch.status, 400) << mismatch.body;
  EXPECT_NE(mismatch.body.find("ch2-regulation"), std::string::npos) << mismatch.body;
  EXPECT_NE(mismatch.body.find("has 3"), std::string::npos) << mismatch.body;
  EXPECT_TRUE(waitReleased(port)["owner"].is_null());

  const long long id = startHardwareRun(port, hardwareRun(1.5));
  EXPECT_EQ(get(port, "/api/hardware").j().value("owner", json()).dump(), json(std::to_string(id)).dump());

  // Only one run owns the arm; simulated runs are unaffected.
  const auto second = post(port, "/api/runs", hardwareRun(1.5));
  EXPECT_EQ(second.status, 409) << second.body;
  EXPECT_EQ(second.j().value("error", ""), "conflict");
  const auto sim = post(port, "/api/runs", {{"scenario", kHwScenario}, {"controller", "servo_direct"},
                                            {"duration", 0.5}, {"mode", "fast"}});
  EXPECT_EQ(sim.status, 201) << sim.body;

  // A client watches the whole run (one that leaves makes the arm hold: LastClientGoneHoldsTheArm).
  WsClient ws(port, "/ws/runs/" + std::to_string(id));
  const json header = ws.next();
  ASSERT_TRUE(header.is_object() && header.contains("run")) << header.dump();
  EXPECT_EQ(header.value("type", ""), "header");
  EXPECT_EQ(header.at("run").value("backend", ""), "hardware");
  std::string streamed;
  for (const json& f : ws.all())
    if (f.value("type", "") == "status") streamed = f.value("status", "");

  const json end = waitEnded(port, id, 30);
  EXPECT_EQ(streamed, end.value("status", "")) << "the stream's status frame";
  EXPECT_EQ(end.value("status", ""), "completed") << end.dump();
  EXPECT_EQ(end.value("backend", ""), "hardware");
  EXPECT_GT(end.value("samples", 0LL), 25) << end.dump();  // 1.5 s at 48 ms
  // The lease is given back when the run ends, torque off read back.
  const json after = waitReleased(port);
  EXPECT_TRUE(after["owner"].is_null());
  EXPECT_TRUE(eventually([&] { return get(port, "/api/hardware").j().value("torque_off", false); }));
  EXPECT_GT(after["health"].value("cycles", 0LL), 25) << after.dump();

  // Stored with its backend, samples and hardware statistics, listed with it.
  const json stored = storedRun(port, id);
  EXPECT_TRUE(stored.value("stored", false));
  EXPECT_EQ(stored.value("backend", ""), "hardware");
  ASSERT_TRUE(stored["hardware"].is_object()) << stored.dump().substr(0, 500);
  EXPECT_EQ(stored["hardware"]["joints"].size(), 3u);
  EXPECT_GT(stored["hardware"].value("steps", 0LL), 25);
  const json series = get(port, "/api/runs/" + std::to_string(id) + "/series?channels=t&max_points=100000").j();
  ASSERT_TRUE(series.contains("data")) << series.dump().substr(0, 300);
  EXPECT_EQ(static_cast<long long>(series["data"][0].size()), stored.value("samples", 0LL));
  const json list = get(port, "/api/runs").j();
  bool listed = false;
  for (const auto& r : list["runs"])
    if (r.value("id", 0LL) == id) listed = r.value("backend", "") == "hardware";
  EXPECT_TRUE(listed) << list.dump().substr(0, 500);
  const long long simId = sim.j().value("id", 0LL);
  EXPECT_EQ(waitEnded(port, simId, 30).value("backend", ""), "sim");
  // The new statuses can be filtered on.
  EXPECT_EQ(get(port, "/api/runs?status=degraded").status, 200);
  EXPECT_EQ(get(port, "/api/runs?status=estopped").status, 200);

  // The arm is free again for the next run.
  const long long third = startHardwareRun(port, hardwareRun(0.5));
  waitEnded(port, third, 30);
  labd.kill9();
  emu.stop();
  std::filesystem::remove_all(dir);
}

// Issue 10.1: /api/hardware says torque_off only when read back; a servo that
// keeps its torque is named, and no run starts on it.
TEST(LabdHardware, TorqueOffIsOnlyReportedWhenReadBack) {
  const auto dir = freshDir("stuck");
  Emulator emu(dir / "arm", {"--torque-on", "--stuck-torque", "2"});
  Labd labd(dir / "hw.db", {"--hardware", emu.link().string()});
  const auto port = labd.port();
  const json s = get(port, "/api/hardware").j();
  EXPECT_FALSE(s.value("torque_off", true)) << s.dump();
  ASSERT_EQ(s["torque"].size(), 3u) << s.dump();
  EXPECT_EQ(s["torque"][0], "off");
  EXPECT_EQ(s["torque"][1], "on");
  EXPECT_EQ(s["torque"][2], "off");
  const auto r = post(port, "/api/runs", hardwareRun(1));
  EXPECT_EQ(r.status, 503) << r.body;
  EXPECT_NE(r.body.find("servo ID 2"), std::string::npos) << r.body;
  // An emergency stop cannot make it so either.
  const auto e = post(port, "/api/hardware/estop", json::object());
  ASSERT_EQ(e.status, 200) << e.body;
  EXPECT_FALSE(e.j().value("torque_off", true)) << e.body;
  labd.kill9();
  std::filesystem::remove_all(dir);
}

// Issue 10.1: the port is labd's alone: `labctl hw scan` during a run and a
// second labd on the same port are told who has it; the run is unharmed.
TEST(LabdHardware, TheSerialPortIsExclusive) {
  const auto dir = freshDir("excl");
  Emulator emu(dir / "arm");
  Labd labd(dir / "hw.db", {"--hardware", emu.link().string()});
  const auto port = labd.port();
  const long long id = startHardwareRun(port, hardwareRun(2.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const std::string who = "labd (pid " + std::to_string(labd.pid()) + ")";
  const auto [code, out] = labctl({"hw", "scan", "--port", emu.link().string(), "--baud", "57600,1000000", "--ids", "0-5"});
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("in use by " + who), std::string::npos) << out;
  // A second labd on the same port does not start.
  const auto [secondCode, second] =
      rl::test::runCommand(LABD_PATH, {"--port", "0", "--db", (dir / "second.db").string(), "--hardware", emu.link().string()});
  EXPECT_GT(secondCode, 0) << second;
  EXPECT_NE(second.find("in use by " + who), std::string::npos) << second;
  const json end = waitEnded(port, id, 30);
  EXPECT_EQ(end.value("status", ""), "completed") << end.dump();
  const auto stats = get(port, "/api/runs/" + std::to_string(id)).j();
  labd.kill9();
  std::filesystem::remove_all(dir);
}

// Issue 10.1: an unplugged adapter (the emulator exits mid-run) ends the run
// failed with the torque state unknown, never "off"; labd shows
// disconnected, reconnects when it is back, verifies torque off, runs again.
TEST(LabdHardware, UnpluggedAdapterIsReconnected) {
  const auto dir = freshDir("unplug");
  auto emu = std::make_unique<Emulator>(dir / "arm");
  Labd labd(dir / "hw.db", {"--hardware", (dir / "arm").string()});
  const auto port = labd.port();
  const long long id = startHardwareRun(port, hardwareRun(20));
  ASSERT_TRUE(eventually([&] { return get(port, "/api/runs/" + std::to_string(id)).j().value("phase", "") == "running"; }));
  emu.reset();  // unplugged
  const json end = waitEnded(port, id, 30);
  EXPECT_EQ(end.value("status", ""), "failed") << end.dump();
  const json down = get(port, "/api/hardware").j();
  EXPECT_FALSE(down.value("torque_off", true)) << down.dump();
  EXPECT_TRUE(eventually([&] { return get(port, "/api/hardware").j().value("state", "") == "disconnected"; }))
      << get(port, "/api/hardware").body;
  const auto refused = post(port, "/api/runs", hardwareRun(1));
  EXPECT_EQ(refused.status, 503) << refused.body;
  EXPECT_NE(refused.body.find("disconnected"), std::string::npos) << refused.body;
  emu = std::make_unique<Emulator>(dir / "arm", std::vector<std::string>{"--torque-on"});  // replugged, servos powered
  EXPECT_TRUE(eventually([&] { return get(port, "/api/hardware").j().value("state", "") == "ready"; }, 20))
      << get(port, "/api/hardware").body;
  EXPECT_TRUE(get(port, "/api/hardware").j().value("torque_off", false));
  const long long again = startHardwareRun(port, hardwareRun(0.5));
  EXPECT_EQ(waitEnded(port, again, 30).value("status", ""), "completed");
  labd.kill9();
  std::filesystem::remove_all(dir);
}

// Issue 10.2: the arm is brought to the preset's q(0) first, in a phase of
// its own that shows in the run's status and can be cancelled.
TEST(LabdHardware, RunsStartWithAMoveToTheStartPosition) {
  const auto dir = freshDir("approach");
  Emulator emu(dir / "arm", {"--q0", "0.6,0,0"});  // 1R turned (4R and 7R would fall with torque off)
  Labd labd(dir / "hw.db", {"--hardware", emu.link().string()});
  const auto port = labd.port();
  // Cancelled during the move: the run ends stopped before its first step.
  long long id = startHardwareRun(port, hardwareRun(2));
  ASSERT_TRUE(eventually([&] {
    return get(port, "/api/runs/" + std::to_string(id)).j().value("phase", "") == "moving_to_start";
  }, 5));
  EXPECT_TRUE(eventually([&] { return get(port, "/api/hardware").j().value("state", "") == "moving_to_start"; }, 5))
      << get(port, "/api/hardware").body;
  ASSERT_EQ(post(port, "/api/runs/" + std::to_string(id) + "/stop", json::object()).status, 200);
  json end = waitEnded(port, id, 30);
  EXPECT_EQ(end.value("status", ""), "stopped") << end.dump();
  EXPECT_LE(end.value("steps", 99LL), 1) << end.dump();
  EXPECT_TRUE(eventually([&] { return get(port, "/api/hardware").j().value("torque_off", false); }));
  // Then a whole run: it starts at q(0) = 0 (within the approach tolerance).
  id = startHardwareRun(port, hardwareRun(1.0));
  end = waitEnded(port, id, 60);
  EXPECT_EQ(end.value("status", ""), "completed") << end.dump();
  const json q = get(port, "/api/runs/" + std::to_string(id) + "/series?channels=q1,q2,q3&max_points=100000").j();
  ASSERT_TRUE(q.contains("data")) << q.dump().substr(0, 300);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(q["data"][i][0].get<double>(), 0.0, 0.06) << "joint " << i;
  const json stored = storedRun(port, id);
  EXPECT_EQ(eventsOfType(stored, "approach_done").size(), 1u) << stored["events"].dump();
  labd.kill9();
  std::filesystem::remove_all(dir);
}

// Issue 10.6: an emergency stop ends the run "estopped", with who pressed it,
// the stop in the run's events, and torque off read back.
TEST(LabdHardware, EmergencyStopEndsTheOwningRunEstopped) {
  const auto dir = freshDir("estop");
  Emulator emu(dir / "arm");
  Labd labd(dir / "hw.db", {"--hardware", emu.link().string()});
  const auto port = labd.port();
  const long long id = startHardwareRun(port, hardwareRun(20));
  ASSERT_TRUE(eventually([&] { return get(port, "/api/runs/" + std::to_string(id)).j().value("phase", "") == "running"; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto estop = post(port, "/api/hardware/estop", json::object());
  ASSERT_EQ(estop.status, 200) << estop.body;
  EXPECT_TRUE(estop.j().value("stopped", false));
  EXPECT_EQ(estop.j().value("run", 0LL), id);
  EXPECT_TRUE(estop.j().value("torque_off", false)) << estop.body;
  const json end = waitEnded(port, id, 15);
  EXPECT_EQ(end.value("status", ""), "estopped") << end.dump();
  EXPECT_NE(end["end"].value("cause", "").find("emergency stop by 127.0.0.1 (local user)"), std::string::npos)
      << end.dump();
  EXPECT_LT(end.value("t", 99.0), 15.0) << end.dump();
  const json hw = waitReleased(port);
  EXPECT_TRUE(hw["owner"].is_null()) << hw.dump();
  EXPECT_TRUE(hw.value("torque_off", false)) << hw.dump();
  EXPECT_EQ(hw["last_estop"].value("by", ""), "127.0.0.1 (local user)") << hw.dump();
  const json stored = storedRun(port, id);
  EXPECT_EQ(stored.value("status", ""), "estopped");
  const auto stops = eventsOfType(stored, "emergency_stop");
  ASSERT_EQ(stops.size(), 1u) << stored["events"].dump();
  EXPECT_EQ(stops[0].value("kind", ""), "safety");
  EXPECT_EQ(stops[0].value("by", ""), "127.0.0.1 (local user)");
  labd.kill9();
  std::filesystem::remove_all(dir);
}

TEST(LabdHardware, LastClientGoneHoldsTheArm) {
  const auto dir = freshDir("hold");
  Emulator emu(dir / "arm");
  Labd labd(dir / "hw.db", {"--hardware", emu.link().string()});
  const auto port = labd.port();
  const long long id = startHardwareRun(port, hardwareRun(20));
  {
    WsClient ws(port, "/ws/runs/" + std::to_string(id));
    ASSERT_EQ(ws.next().value("type", ""), "header");
    ASSERT_TRUE(eventually([&] { return get(port, "/api/runs/" + std::to_string(id)).j().value("phase", "") == "running"; }));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const json hw = get(port, "/api/hardware").j();
    EXPECT_FALSE(hw.value("holding", true)) << hw.dump();
    EXPECT_FALSE(hw.value("torque_off", true)) << hw.dump();
  }
  // The client is gone: the backend holds within 100 ms (and torques off after 2 s by itself).
  EXPECT_TRUE(eventually([&] { return get(port, "/api/hardware").j().value("holding", false); }, 3));
  post(port, "/api/runs/" + std::to_string(id) + "/stop", json::object());
  EXPECT_NE(waitEnded(port, id, 15).value("status", "running"), "running");
  labd.kill9();
  std::filesystem::remove_all(dir);
}

TEST(LabdHardware, WithoutHardwareFlagHardwareRunsAreRefused) {
  const auto dir = freshDir("none");
  Labd labd(dir / "hw.db");
  const auto port = labd.port();
  const auto status = get(port, "/api/hardware");
  EXPECT_EQ(status.status, 200);
  EXPECT_EQ(status.j().value("backend", ""), "none");

  const auto r = post(port, "/api/runs", hardwareRun(1));
  EXPECT_EQ(r.status, 409) << r.body;
  EXPECT_EQ(r.j().value("error", ""), "no_hardware");
  EXPECT_EQ(r.j().value("detail", ""), "labd was started without --hardware");
  EXPECT_EQ(post(port, "/api/hardware/estop", json::object()).status, 409);

  const auto bad = post(port, "/api/runs", with(hardwareRun(1), "backend", "robot"));
  EXPECT_EQ(bad.status, 400) << bad.body;
  // A simulated run still says so.
  const auto sim = post(port, "/api/runs", {{"scenario", "ch2-regulation"}, {"mode", "fast"}, {"duration", 0.5}});
  ASSERT_EQ(sim.status, 201) << sim.body;
  EXPECT_EQ(waitEnded(port, sim.j().value("id", 0LL), 30).value("backend", ""), "sim");
  labd.kill9();
  std::filesystem::remove_all(dir);
}

// Issue 10.4: labd dies by a signal during a run (SIGKILL, SIGSEGV, SIGABRT):
// its driver process sees the connection drop, holds, then switches torque
// off — read back over the port once the driver has let it go.
TEST(LabdHardware, KilledLabdLeavesTheArmTorqueOff) {
  for (const int sig : {SIGKILL, SIGSEGV, SIGABRT}) {
    SCOPED_TRACE(strsignal(sig));
    const auto dir = freshDir("killed");
    Emulator emu(dir / "arm");
    {
      Labd labd(dir / "hw.db", {"--hardware", emu.link().string()});
      const auto port = labd.port();
      const long long id = startHardwareRun(port, hardwareRun(30));
      ASSERT_TRUE(eventually([&] { return get(port, "/api/runs/" + std::to_string(id)).j().value("phase", "") == "running"; }));
      // The run holds torque on (read back by the driver within a few cycles).
      ASSERT_TRUE(eventually([&] { return !get(port, "/api/hardware").j().value("torque_off", true); }, 5));
      ::kill(labd.pid(), sig);
      labd.kill9();  // reaps it (it is already dead)
    }
    std::optional<std::array<rl::hw::TorqueState, 3>> st;
    EXPECT_TRUE(eventually([&] {
      st = readTorqueBack(emu.link());
      return st && (*st)[0] == rl::hw::TorqueState::off && (*st)[1] == rl::hw::TorqueState::off &&
             (*st)[2] == rl::hw::TorqueState::off;
    }, 10)) << "torque not confirmed off after labd died";
    std::filesystem::remove_all(dir);
  }
}
