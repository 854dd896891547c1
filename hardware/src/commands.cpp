#include "robustlab/hardware/commands.hpp"

#include "robustlab/hardware/arm.hpp"
#include "robustlab/hardware/calibration.hpp"
#include "robustlab/hardware/emulator.hpp"
#include "robustlab/lab/numbers.hpp"

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <functional>
#include <pthread.h>

#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>

namespace rl::hw {

namespace {

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// --name value / --flag parsing against a list of allowed options.
struct Args {
  std::map<std::string, std::string> values;
  Args(int argc, char** argv, const std::vector<std::string>& withValue, const std::vector<std::string>& flags) {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--help" || a == "-h") {
        values["--help"] = "1";
        continue;
      }
      if (std::find(flags.begin(), flags.end(), a) != flags.end()) {
        values[a] = "1";
        continue;
      }
      if (std::find(withValue.begin(), withValue.end(), a) != withValue.end()) {
        if (i + 1 >= argc) throw BadInput(a + " needs a value");
        values[a] = argv[++i];
        continue;
      }
      std::string allowed;
      for (const auto& w : withValue) allowed += " " + w;
      for (const auto& f : flags) allowed += " " + f;
      throw BadInput("unknown option '" + a + "' (allowed:" + allowed + ")");
    }
  }
  bool has(const std::string& k) const { return values.count(k) != 0; }
  std::string get(const std::string& k, const std::string& d = "") const {
    auto it = values.find(k);
    return it == values.end() ? d : it->second;
  }
  // Through the shared number parser (lab/numbers.hpp): decimal only, the value echoed as typed.
  double number(const std::string& k, double d, double lo, double hi) const {
    if (!has(k)) return d;
    try {
      return lab::numparse::toDouble(get(k), k, lo, hi);
    } catch (const lab::numparse::NumberError& e) {
      throw BadInput(e.what());
    }
  }
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

// A serial port or emulator link that does not exist is bad input (exit 2), not a failure.
void requirePort(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw BadInput("--port '" + path + "': no such file (give a serial port such as /dev/ttyUSB0, or an emulator's link)");
}

double parseBaud(const std::string& s) {
  const auto p = lab::numparse::parseDouble(s);
  const double v = p.value;
  if (!p || !units::baudValueFor(v))
    throw BadInput("baud '" + s + "' is not a Dynamixel rate (2,000,000 / (v + 1) within 3 %, e.g. 1000000, "
                   "500000, 115200, 57600)");
  return units::baudFromValue(*units::baudValueFor(v));
}

std::vector<std::uint8_t> parseIds(const std::string& s) {
  std::vector<std::uint8_t> ids;
  for (const auto& p : split(s, ',')) {
    const auto v = lab::numparse::parseInt(p, 0, proto::kMaxId).value;
    if (!lab::numparse::parseInt(p, 0, proto::kMaxId))
      throw BadInput("--ids: '" + p + "' is not a servo ID (0..253)");
    ids.push_back(static_cast<std::uint8_t>(v));
  }
  if (ids.empty()) throw BadInput("--ids: give at least one ID, e.g. 1,2,3");
  return ids;
}

int guarded(const char* name, const std::function<int()>& fn) {
  try {
    return fn();
  } catch (const BadInput& e) {
    std::cerr << "labctl hw " << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "labctl hw " << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "labctl hw " << name << ": " << e.what() << "\n";
    return 1;
  }
}

const char* modelName(std::uint16_t n) {
  if (n == 28) return "RX-28";
  if (n == 64) return "RX-64";
  return "unknown";
}

}  // namespace

int runScanCommand(int argc, char** argv) {
  return guarded("scan", [&] {
    Args a(argc, argv, {"--port", "--baud", "--ids", "--timeout-ms"}, {"--json"});
    if (a.has("--help")) {
      std::cout << "labctl hw scan --port PATH [--baud B[,B...]|all] [--ids FIRST-LAST] [--timeout-ms N] [--json]\n"
                   "Pings every ID at each baud rate and reads the model of each servo found.\n";
      return 0;
    }
    if (!a.has("--port")) throw BadInput("--port PATH is required (a serial port, or an emulator's link)");
    std::vector<double> bauds;
    const std::string b = a.get("--baud", "all");
    if (b == "all") bauds = standardScanBauds();
    else
      for (const auto& s : split(b, ',')) bauds.push_back(parseBaud(s));
    int first = 0, last = proto::kMaxId;
    if (a.has("--ids")) {
      const auto r = split(a.get("--ids"), '-');
      if (r.size() != 2) throw BadInput("--ids: expected FIRST-LAST, e.g. 0-20");
      const auto f = lab::numparse::parseInt(r[0], 0, proto::kMaxId), l = lab::numparse::parseInt(r[1], 0, proto::kMaxId);
      if (!f || !l) throw BadInput("--ids '" + a.get("--ids") + "': FIRST and LAST must be whole numbers in 0..253");
      first = static_cast<int>(f.value);
      last = static_cast<int>(l.value);
      if (first < 0 || last > proto::kMaxId || first > last)
        throw BadInput("--ids: FIRST-LAST must satisfy 0 <= FIRST <= LAST <= 253");
    }
    const double timeoutMs = a.number("--timeout-ms", 3, 0.1, 1000);
    requirePort(a.get("--port"));
    SerialPort port(a.get("--port"), bauds.front());
    Bus bus(port);
    const auto found = bus.scan(bauds, static_cast<std::uint8_t>(first), static_cast<std::uint8_t>(last),
                                std::chrono::microseconds(static_cast<long long>(timeoutMs * 1000)));
    if (a.has("--json")) {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& f : found)
        j.push_back({{"baud", f.baud}, {"baud_value", f.baudValue}, {"id", f.id}, {"model_number", f.modelNumber},
                     {"model", modelName(f.modelNumber)}, {"firmware", f.firmware},
                     {"errors", proto::describeErrors(f.error)}});
      std::cout << j.dump(2) << "\n";
    } else {
      std::printf("%-10s %-4s %-8s %-9s %s\n", "baud", "id", "model", "firmware", "errors");
      for (const auto& f : found)
        std::printf("%-10.0f %-4d %-8s %-9d %s\n", f.baud, f.id, modelName(f.modelNumber), f.firmware,
                    proto::describeErrors(f.error).c_str());
      std::printf("%zu servo(s) found on %s (low latency: %s)\n", found.size(), a.get("--port").c_str(),
                  port.lowLatency().c_str());
    }
    return 0;
  });
}

int runEmulatorCommand(int argc, char** argv) {
  return guarded("emulate", [&] {
    Args a(argc, argv,
           {"--link", "--baud", "--ids", "--model", "--return-delay", "--drop", "--bad-checksum", "--corrupt",
            "--garbage", "--seed", "--arm", "--payload", "--load-inertia"},
           {"--torque-on"});
    if (a.has("--help")) {
      std::cout << "labctl hw emulate --link PATH [--baud B] [--ids 1,2,3] [--model rx28|rx64] [--return-delay US]\n"
                   "                  [--arm none|cool3] [--payload KG] [--load-inertia KGM2]\n"
                   "                  [--drop P] [--bad-checksum P] [--corrupt P] [--garbage P] [--seed N] [--torque-on]\n"
                   "Serves emulated RX servos on a pseudo-terminal; PATH becomes a symlink to it.\n";
      return 0;
    }
    if (!a.has("--link")) throw BadInput("--link PATH is required (where the pty symlink goes)");
    EmulatorConfig c;
    c.ids = parseIds(a.get("--ids", "1,2,3"));
    const auto m = modelFromName(a.get("--model", "rx28"));
    if (!m) throw BadInput("--model '" + a.get("--model") + "' is not known (allowed: rx28, rx64)");
    c.model = *m;
    c.baudValue = *units::baudValueFor(parseBaud(a.get("--baud", "1000000")));
    const double rd = a.number("--return-delay", 0, 0, 508);
    c.returnDelayValue = static_cast<std::uint8_t>(rd / 2);
    c.faults.dropReply = a.number("--drop", 0, 0, 1);
    c.faults.badChecksum = a.number("--bad-checksum", 0, 0, 1);
    c.faults.corruptByte = a.number("--corrupt", 0, 0, 1);
    c.faults.garbageBefore = a.number("--garbage", 0, 0, 1);
    c.faults.seed = static_cast<std::uint64_t>(a.number("--seed", 1, 0, 1e18));
    c.torqueEnabled = a.has("--torque-on");
    // Joint dynamics behind the servos: independent joints with a load
    // inertia (default), or a rigid-body arm model such as the COOL 3-DoF arm.
    const std::string arm = a.get("--arm", "none");
    if (arm != "none") {
      try {
        c.arm = sim::makeModel(arm, {{"payload", a.number("--payload", 0.1, 0, 5)}});
      } catch (const std::invalid_argument& e) {
        throw BadInput(std::string("--arm: ") + e.what());
      }
      if (c.arm->dof() != static_cast<int>(c.ids.size()))
        throw BadInput("--arm " + arm + " has " + std::to_string(c.arm->dof()) + " joints but " +
                       std::to_string(c.ids.size()) + " servo IDs were given");
      c.viscous = sim::Vec::Constant(c.arm->dof(), 0.04);  // SPEC 2.4 joint friction
      c.coulomb = sim::Vec::Constant(c.arm->dof(), 0.007);
    } else {
      c.loadInertia = sim::Vec::Constant(static_cast<int>(c.ids.size()), a.number("--load-inertia", 1e-3, 0, 10));
    }
    // Block the stop signals before the emulator thread starts, then wait.
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    PtyEmulator emu(c, a.get("--link"));
    emu.start();
    std::printf("emulating %zu %s servo(s) (IDs %s, joints: %s) at %.0f bps, return delay %.0f us on %s -> %s\n",
                c.ids.size(), c.model == ServoModel::rx28 ? "RX-28" : "RX-64", a.get("--ids", "1,2,3").c_str(),
                arm == "none" ? "independent" : arm.c_str(),
                units::baudFromValue(c.baudValue), c.returnDelayValue * 2.0, a.get("--link").c_str(),
                emu.slavePath().c_str());
    std::fflush(stdout);
    int sig = 0;
    sigwait(&set, &sig);
    emu.stop();
    std::printf("stopped (%s), %llu bytes received\n", sig == SIGINT ? "SIGINT" : "signal",
                static_cast<unsigned long long>(emu.bytesReceived()));
    return 0;
  });
}

int runCalibrateCommand(int argc, char** argv) {
  return guarded("calibrate", [&] {
    Args a(argc, argv, {"--port", "--config", "--out", "--step", "--duration", "--repeats"}, {"--json"});
    if (a.has("--help")) {
      std::cout << "labctl hw calibrate --port PATH [--config FILE] [--out FILE] [--step RAD] [--duration S]\n"
                   "                    [--repeats N] [--json]\n"
                   "Step tests on every joint, least-squares fit of each servo's k_p, stored in the arm config\n"
                   "(--out, default: the --config file, default: the shipped cool_arm.json).\n";
      return 0;
    }
    if (!a.has("--port")) throw BadInput("--port PATH is required");
    const std::string configPath = a.get("--config", defaultArmConfigPath());
    ArmConfig cfg = ArmConfig::load(configPath);
    CalibrationOptions o;
    o.step = a.number("--step", o.step, 0.01, 0.3);
    o.duration = a.number("--duration", o.duration, 0.1, 5);
    o.repeats = static_cast<int>(a.number("--repeats", o.repeats, 1, 10));
    requirePort(a.get("--port"));
    SerialPort port(a.get("--port"), cfg.baud);
    installSignalTorqueOff();
    const int slot = registerSignalTorqueOff(port.fd());
    Bus bus(port);
    const auto result = calibrate(bus, cfg, o);
    unregisterSignalTorqueOff(slot);
    applyCalibration(cfg, result);
    const std::string out = a.get("--out", configPath);
    cfg.save(out);
    if (a.has("--json")) {
      std::cout << nlohmann::json{{"config", out}, {"joints", calibrationJson(result)}}.dump(2) << "\n";
    } else {
      std::printf("%-6s %-4s %-12s %-14s %s\n", "joint", "id", "kp N·m/rad", "J kg·m²", "steps");
      for (const auto& r : result) {
        std::string steps;
        for (double k : r.kpPerStep) steps += (steps.empty() ? "" : ", ") + std::to_string(k).substr(0, 6);
        std::printf("%-6s %-4d %-12.3f %-14.5f %s\n", r.joint.c_str(), r.id, r.kp, r.inertia, steps.c_str());
      }
      std::printf("stored in %s\n", out.c_str());
    }
    return 0;
  });
}

int runHwCommand(int argc, char** argv) {
  const std::string sub = argc >= 2 ? argv[1] : "";
  if (sub == "scan") return runScanCommand(argc - 1, argv + 1);
  if (sub == "emulate") return runEmulatorCommand(argc - 1, argv + 1);
  if (sub == "calibrate") return runCalibrateCommand(argc - 1, argv + 1);
  if (sub == "--help" || sub == "-h" || sub.empty()) {
    std::cout << "labctl hw scan|emulate|calibrate [options]   (--help on each for its options)\n";
    return sub.empty() ? 2 : 0;
  }
  std::cerr << "labctl hw: unknown subcommand '" << sub << "' (allowed: scan, emulate, calibrate)\n";
  return 2;
}

}  // namespace rl::hw
