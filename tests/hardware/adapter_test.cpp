// Issue 10, finding 5 (real adapters) and the emulator's fidelity: echoing
// adapters, USB latency, low baud rates, factory-fresh servos and their
// set-up, calibration that refuses late replies and leaves the shipped
// config alone. Over a pseudo-terminal in real time (generous allowances:
// the machine may be loaded), and `labctl hw …` as a separate program.
#include "robustlab/hardware/calibration.hpp"
#include "robustlab/hardware/emulator.hpp"
#include "robustlab/hardware/local_backend.hpp"
#include "robustlab/hardware/realtime.hpp"
#include "../support/run_command.hpp"

#include <gtest/gtest.h>

#include <pthread.h>
#include <sched.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

using namespace rl::hw;
using namespace std::chrono_literals;

namespace {

BusConfig testBus() {
  BusConfig bc;
  bc.latencyMargin = 30ms;
  bc.retries = 3;
  return bc;
}

std::string readAll(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

#ifdef LABCTL_PATH
std::pair<int, std::string> labctl(const std::vector<std::string>& args) {
  return rl::test::runCommand(LABCTL_PATH, args);
}
#endif

}  // namespace

// Before: an adapter that echoes what the host sends made scan list IDs 0–9
// (each ping's echo read as a reply) and labd read "model 512".
TEST(RealAdapters, EchoIsDetectedAndDiscarded) {
  for (const bool echo : {false, true}) {
    EmulatorConfig c;
    c.adapter.echo = echo;
    PtyEmulator emu(c);
    emu.start();
    SerialPort port(emu.path(), 1'000'000);
    Bus bus(port, testBus());
    EXPECT_EQ(bus.detectEcho(), echo);
    const auto found = bus.scan({1'000'000}, 0, 9, 20ms);
    ASSERT_EQ(found.size(), 3u) << "echo " << echo;
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(found[i].id, i + 1);
      EXPECT_EQ(found[i].modelNumber, 28) << "echo " << echo;
    }
    std::uint16_t model = 0;
    ASSERT_TRUE(bus.read16(2, addr::model_number, model).ok());
    EXPECT_EQ(model, 28);
    if (echo) {
      EXPECT_GT(bus.stats().echoBytes, 0u);
    }
  }
}

// Before: with the FTDI default latency (16 ms) scan found 1 of 3 servos.
TEST(RealAdapters, UsbLatencyIsAllowedFor) {
  EmulatorConfig c;
  c.adapter.usbLatency = 0.016;
  PtyEmulator emu(c);
  emu.start();
  SerialPort port(emu.path(), 1'000'000);
  BusConfig bc = testBus();
  bc.usbLatency = 16ms;
  Bus bus(port, bc);
  const auto found = bus.scan({1'000'000}, 0, 5, 3ms);
  ASSERT_EQ(found.size(), 3u);
  std::uint16_t pos = 0;
  EXPECT_TRUE(bus.read16(3, addr::present_position, pos).ok());
}

// Before: a fixed 3 ms timeout, so at 9,615 or 19,231 bps (a ping's reply
// alone takes 6 ms at 9,615) scan never found a servo.
TEST(RealAdapters, ScanFindsServosAtLowRates) {
  for (const std::uint8_t value : {207, 103}) {  // 9,615 and 19,231 bps
    EmulatorConfig c;
    c.baudValue = value;
    PtyEmulator emu(c);
    emu.start();
    SerialPort port(emu.path(), 1'000'000);
    Bus bus(port, testBus());
    const auto found = bus.scan({units::baudFromValue(value)}, 0, 4, 3ms);
    ASSERT_EQ(found.size(), 3u) << units::baudFromValue(value) << " bps";
    EXPECT_EQ(found[0].baudValue, value);
  }
}

TEST(EmulatorFidelity, FactoryFreshServosAndActionWithNothingRegistered) {
  EmulatorConfig c;
  c.factory = true;
  ServoBusEmulator emu(c);
  for (std::uint8_t id : {1, 2, 3}) {
    EXPECT_EQ(emu.reg8(id, addr::baud_rate), 34);      // 57,143 bps
    EXPECT_EQ(emu.reg8(id, addr::return_delay), 250);  // 500 µs
    EXPECT_EQ(emu.reg8(id, addr::cw_compliance_margin), 1);
    EXPECT_EQ(emu.reg8(id, addr::ccw_compliance_margin), 1);
  }
  EXPECT_NEAR(emu.returnDelay(1), 500e-6, 1e-9);
  // ACTION addressed to one servo with nothing registered: the instruction error.
  proto::Frame f;
  ASSERT_TRUE(proto::encodeInstruction(2, static_cast<std::uint8_t>(proto::Instruction::action), {}, f));
  proto::Parser p;
  p.push(f.view());
  ASSERT_EQ(p.next(), proto::ParseEvent::packet);
  std::vector<std::uint8_t> out;
  ASSERT_TRUE(emu.handle(p.packet(), 0.0, out));
  proto::Parser q;
  q.push(out);
  ASSERT_EQ(q.next(), proto::ParseEvent::packet);
  EXPECT_EQ(q.packet().code, proto::err::instruction);
}

// Before: factory-fresh servos (57,143 bps, 500 µs) gave "does not answer:
// timeout" with no hint, and no command could set them up.
TEST(RealAdapters, FactoryFreshServosGetAHintAndSetupFixesThem) {
  EmulatorConfig c;
  c.factory = true;
  c.ids = {1};
  PtyEmulator emu(c);
  emu.start();
  ArmConfig one = ArmConfig::coolArm();
  one.joints.resize(1);
  {
    LocalBackendOptions o;
    o.bus = testBus();
    o.supervise = false;
    LocalHardwareBackend backend(emu.path(), one, o);
    const std::string hint = backend.baudHint();
    EXPECT_NE(hint.find("57143"), std::string::npos) << hint;
    EXPECT_NE(hint.find("factory default"), std::string::npos) << hint;
    EXPECT_NE(hint.find("labctl hw setup"), std::string::npos) << hint;
    EXPECT_EQ(backend.status().value("hint", ""), hint);
  }
#ifdef LABCTL_PATH
  const auto [code, out] = labctl({"hw", "setup", "--port", emu.path(), "--id", "1", "--new-id", "2", "--baud",
                                   "1000000", "--return-delay", "0", "--usb-latency-ms", "20"});
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("read back"), std::string::npos) << out;
  emu.withCore([](ServoBusEmulator& core) {
    ASSERT_EQ(core.ids(), std::vector<std::uint8_t>{2});
    EXPECT_EQ(core.reg8(2, addr::return_delay), 0);
    EXPECT_NEAR(core.baud(2), 1'000'000, 1);
  });
  // Bad input is named.
  const auto [bad, msg] = labctl({"hw", "setup", "--port", emu.path(), "--id", "2", "--return-delay", "3"});
  EXPECT_EQ(bad, 2) << msg;
  EXPECT_NE(msg.find("even"), std::string::npos) << msg;
#endif
}

// Before: with a 16 ms USB latency and no allowance, calibration "succeeded"
// from replies to earlier requests (k_p 17.4 instead of ≈ 22).
TEST(RealAdapters, CalibrationRejectsLateReplies) {
  EmulatorConfig c;
  c.adapter.usbLatency = 0.016;
  PtyEmulator emu(c);
  emu.start();
  SerialPort port(emu.path(), 1'000'000);
  BusConfig bc;  // no USB latency allowance: replies come after their timeout
  bc.latencyMargin = 2ms;
  Bus bus(port, bc);
  CalibrationOptions o;
  o.step = 0.05;
  o.duration = 0.3;
  o.repeats = 1;
  try {
    const auto r = calibrate(bus, ArmConfig::coolArm(), o);
    ADD_FAILURE() << "calibration succeeded from late replies: k_p " << r.at(0).kp;
  } catch (const HardwareError& e) {
    EXPECT_NE(std::string(e.what()).find("latency"), std::string::npos) << e.what();
  }
  // Torque off on the way out (the emulator may take a moment to read it on a loaded machine).
  bool off = false;
  for (int k = 0; k < 200 && !off; ++k) {
    emu.withCore([&](ServoBusEmulator& core) {
      off = core.reg8(1, addr::torque_enable) == 0 && core.reg8(2, addr::torque_enable) == 0 &&
            core.reg8(3, addr::torque_enable) == 0;
    });
    if (!off) std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(off) << "torque left on after a rejected calibration";
}

#ifdef LABCTL_PATH
// Before: `labctl hw calibrate` without --out overwrote the tracked
// hardware/config/cool_arm.json and dropped its notes.
TEST(RealAdapters, CalibrateNeverOverwritesTheShippedConfig) {
  // The emulator's thread answers like a servo even on a loaded machine
  // (real-time priority, as `labctl hw emulate` has; this thread goes back).
  const bool rt = requestRealtime(kDriverPriority + 5).empty();
  PtyEmulator emu(EmulatorConfig{});
  emu.start();
  if (rt) {
    sched_param normal{};
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  }
  const std::string shipped = defaultArmConfigPath();
  const std::string before = readAll(shipped);
  ASSERT_FALSE(before.empty());
  auto [code, out] = labctl({"hw", "calibrate", "--port", emu.path(), "--step", "0.05", "--duration", "0.6"});
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("not stored"), std::string::npos) << out;
  EXPECT_EQ(readAll(shipped), before) << "the shipped config was rewritten";
  // --out writes a copy that keeps the notes.
  const auto dir = std::filesystem::temp_directory_path() / ("rl-calib-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string copy = (dir / "arm.json").string();
  std::tie(code, out) = labctl({"hw", "calibrate", "--port", emu.path(), "--step", "0.05", "--duration", "0.6", "--out", copy});
  ASSERT_EQ(code, 0) << out;
  const auto j = nlohmann::json::parse(readAll(copy));
  EXPECT_EQ(j.value("notes", ""), nlohmann::json::parse(before).value("notes", "?"));
  EXPECT_NEAR(j["joints"][0].value("kp", 0.0), 23.0, 23.0 * 0.15);
  EXPECT_EQ(readAll(shipped), before);
  std::filesystem::remove_all(dir);
}
#endif
