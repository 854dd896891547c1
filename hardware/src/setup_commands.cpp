// `labctl hw scan | setup | calibrate`: the commands that talk to servos
// directly (labd must not be running on the port: the port lock says so).
#include "cli_args.hpp"
#include "robustlab/hardware/calibration.hpp"
#include "robustlab/hardware/commands.hpp"
#include "robustlab/hardware/port_lock.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>

namespace rl::hw {

using namespace cli;

namespace {

const char* modelName(std::uint16_t n) {
  if (n == 28) return "RX-28";
  if (n == 64) return "RX-64";
  return "unknown";
}

SerialOptions ownerOptions(const char* command) {
  SerialOptions o;
  o.owner = std::string("labctl hw ") + command + " (pid " + std::to_string(getpid()) + ")";
  return o;
}

// The bus over `port`, with the USB latency allowance from the option or the
// adapter's latency timer, and echo detection.
BusConfig busConfigFor(const SerialPort& port, const Args& a) {
  BusConfig bc;
  if (a.has("--usb-latency-ms"))
    bc.usbLatency = std::chrono::microseconds(static_cast<long long>(a.number("--usb-latency-ms", 0, 0, 255) * 1000));
  else if (port.latencyTimerMs() > 0)
    bc.usbLatency = std::chrono::milliseconds(port.latencyTimerMs());
  return bc;
}

void warnLatency(const SerialPort& port) {
  if (!port.latencyWarning().empty()) std::cerr << "warning: " << port.latencyWarning() << "\n";
}

std::string rateText(double b) {
  char s[32];
  std::snprintf(s, sizeof s, "%.0f", b);
  return s;
}

}  // namespace

int runScanCommand(int argc, char** argv) {
  return guarded("scan", [&] {
    Args a(argc, argv, {"--port", "--baud", "--ids", "--timeout-ms", "--usb-latency-ms"}, {"--json"});
    if (a.has("--help")) {
      std::cout << "labctl hw scan --port PATH [--baud B[,B...]|all] [--ids FIRST-LAST] [--timeout-ms N]\n"
                   "               [--usb-latency-ms MS] [--json]\n"
                   "Pings every ID at each baud rate and reads the model of each servo found. Each ping waits its\n"
                   "wire time at that rate, the servos' return delay, the USB latency allowance and --timeout-ms.\n";
      return 0;
    }
    requirePort(a.get("--port"));
    std::vector<double> bauds;
    const std::string b = a.get("--baud", "all");
    if (b == "all") bauds = standardScanBauds();
    else
      for (const auto& s : split(b, ',')) bauds.push_back(parseBaud(s, "--baud"));
    int first = 0, last = proto::kMaxId;
    if (a.has("--ids")) {
      const auto r = split(a.get("--ids"), '-');
      if (r.size() != 2) throw BadInput("--ids: expected FIRST-LAST, e.g. 0-20");
      const auto f = lab::numparse::parseInt(r[0], 0, proto::kMaxId), l = lab::numparse::parseInt(r[1], 0, proto::kMaxId);
      if (!f || !l) throw BadInput("--ids '" + a.get("--ids") + "': FIRST and LAST must be whole numbers in 0..253");
      first = static_cast<int>(f.value);
      last = static_cast<int>(l.value);
      if (first > last)
        throw BadInput("--ids: FIRST-LAST must satisfy 0 <= FIRST <= LAST <= 253");
    }
    const double timeoutMs = a.number("--timeout-ms", 3, 0.1, 1000);
    SerialPort port(a.get("--port"), bauds.front(), ownerOptions("scan"));
    warnLatency(port);
    Bus bus(port, busConfigFor(port, a));
    const bool echo = bus.detectEcho();
    const auto found = bus.scan(bauds, static_cast<std::uint8_t>(first), static_cast<std::uint8_t>(last),
                                std::chrono::microseconds(static_cast<long long>(timeoutMs * 1000)));
    bool factory = false;
    for (const auto& f : found) factory = factory || f.baudValue == 34;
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
      std::printf("%zu servo(s) found on %s (low latency: %s%s)\n", found.size(), a.get("--port").c_str(),
                  port.lowLatency().c_str(), echo ? "; the adapter echoes: its echo is skipped" : "");
      if (factory)
        std::printf("servos at 57,143 bps are factory-fresh (or were set so): give each its ID, rate and return delay\n"
                    "with: labctl hw setup --port %s --id ID --new-id NEW --baud 1000000 --return-delay 0\n",
                    a.get("--port").c_str());
    }
    return 0;
  });
}

int runSetupCommand(int argc, char** argv) {
  return guarded("setup", [&] {
    Args a(argc, argv, {"--port", "--id", "--new-id", "--baud", "--return-delay", "--from-baud", "--usb-latency-ms"}, {});
    if (a.has("--help")) {
      std::cout << "labctl hw setup --port PATH --id ID [--new-id NEW] [--baud B] [--return-delay US] [--from-baud B0]\n"
                   "                [--usb-latency-ms MS]\n"
                   "Sets one servo's ID, baud rate and return delay (EEPROM), e.g. a factory-fresh RX-28 (ID 1,\n"
                   "57,143 bps, 500 us): labctl hw setup --port /dev/ttyUSB0 --id 1 --new-id 2 --baud 1000000\n"
                   "--return-delay 0. The servo is looked for at every standard rate unless --from-baud is given;\n"
                   "connect one new servo at a time. The result is read back at the new settings.\n";
      return 0;
    }
    requirePort(a.get("--port"));
    if (!a.has("--id")) throw BadInput("--id ID is required (the servo's present ID; factory default 1)");
    const int id = a.integer("--id", 1, 0, proto::kMaxId);
    const int newId = a.integer("--new-id", id, 0, proto::kMaxId);
    if (!a.has("--new-id") && !a.has("--baud") && !a.has("--return-delay"))
      throw BadInput("nothing to set: give --new-id, --baud and/or --return-delay");
    const int delay = a.integer("--return-delay", -1, 0, 508);
    if (a.has("--return-delay") && delay % 2)
      throw BadInput("--return-delay " + std::to_string(delay) + ": the servo counts in 2 us steps (allowed: even, 0..508)");
    const double target = a.has("--baud") ? parseBaud(a.get("--baud"), "--baud") : 0;
    std::vector<double> from = a.has("--from-baud") ? std::vector<double>{parseBaud(a.get("--from-baud"), "--from-baud")}
                                                    : standardScanBauds();
    SerialPort port(a.get("--port"), from.front(), ownerOptions("setup"));
    warnLatency(port);
    Bus bus(port, busConfigFor(port, a));
    bus.detectEcho();
    // 1. Where is it?
    double at = 0;
    for (double b : from) {
      if (!port.setBaud(b)) continue;
      bus.config().returnDelay = 508e-6;
      if (bus.ping(static_cast<std::uint8_t>(id)).ok()) {
        at = b;
        break;
      }
    }
    if (at == 0)
      throw std::runtime_error("servo ID " + std::to_string(id) + " does not answer on " + a.get("--port") +
                               " at any of the rates tried; check its power and cable (labctl hw scan lists what answers)");
    std::printf("found servo ID %d at %s bps\n", id, rateText(at).c_str());
    std::uint8_t rd = 0;
    if (bus.read8(static_cast<std::uint8_t>(id), addr::return_delay, rd).ok())
      bus.config().returnDelay = rd * units::kSecondsPerReturnDelayUnit;
    // 2. The new ID must be free on this bus.
    if (newId != id && bus.ping(static_cast<std::uint8_t>(newId)).ok())
      throw std::runtime_error("ID " + std::to_string(newId) + " is already used by another servo on this bus; pick another --new-id");
    auto mustWrite = [&](std::uint8_t who, std::uint8_t address, std::uint8_t value, const char* what) {
      const Reply r = bus.write8(who, address, value);
      if (!r.ok()) throw std::runtime_error(std::string("cannot write the ") + what + ": " + toString(r.status));
      if (r.error) throw std::runtime_error(std::string("the servo refused the ") + what + ": " + proto::describeErrors(r.error));
    };
    // 3. Return delay, then ID (the answer then comes from the new ID), then the rate last.
    std::uint8_t cur = static_cast<std::uint8_t>(id);
    if (delay >= 0) mustWrite(cur, addr::return_delay, static_cast<std::uint8_t>(delay / 2), "return delay");
    if (delay >= 0) bus.config().returnDelay = delay * 1e-6;
    if (newId != id) {
      const int saved = bus.config().retries;
      bus.config().retries = 0;
      bus.write8(cur, addr::id, static_cast<std::uint8_t>(newId));  // its reply comes from the new ID
      bus.config().retries = saved;
      cur = static_cast<std::uint8_t>(newId);
      if (!bus.ping(cur).ok()) throw std::runtime_error("the servo does not answer as ID " + std::to_string(newId) + " after the change");
    }
    double finalRate = at;
    if (target > 0 && std::abs(target - at) / at > 0.03) {
      const int saved = bus.config().retries;
      bus.config().retries = 0;
      bus.write8(cur, addr::baud_rate, *units::baudValueFor(target));  // it may answer at either rate
      bus.config().retries = saved;
      if (!port.setBaud(target)) throw std::runtime_error("the adapter cannot be set to " + rateText(target) + " bps");
      finalRate = target;
    }
    // 4. Read it all back at the new settings.
    std::uint8_t back[2] = {};
    if (!bus.ping(cur).ok() || !bus.read(cur, addr::baud_rate, back).ok())
      throw std::runtime_error("the servo does not answer as ID " + std::to_string(cur) + " at " + rateText(finalRate) +
                               " bps after the change; run labctl hw scan --port " + a.get("--port"));
    std::printf("servo ID %d: %s bps, return delay %d us (read back)\n", cur,
                rateText(units::baudFromValue(back[0])).c_str(), back[1] * 2);
    return 0;
  });
}

int runCalibrateCommand(int argc, char** argv) {
  return guarded("calibrate", [&] {
    Args a(argc, argv, {"--port", "--config", "--out", "--step", "--duration", "--repeats", "--usb-latency-ms"}, {"--json"});
    if (a.has("--help")) {
      std::cout << "labctl hw calibrate --port PATH [--config FILE] [--out FILE] [--step RAD] [--duration S]\n"
                   "                    [--repeats N] [--usb-latency-ms MS] [--json]\n"
                   "Step tests on every joint, least-squares fit of each servo's k_p, stored in --out (default: the\n"
                   "--config file). The shipped hardware/config/cool_arm.json is only written when --out names it.\n";
      return 0;
    }
    requirePort(a.get("--port"));
    const std::string shipped = defaultArmConfigPath();
    const std::string configPath = a.get("--config", shipped);
    ArmConfig cfg = ArmConfig::load(configPath);
    CalibrationOptions o;
    o.step = a.number("--step", o.step, 0.01, 0.3);
    o.duration = a.number("--duration", o.duration, 0.1, 5);
    o.repeats = static_cast<int>(a.number("--repeats", o.repeats, 1, 10));
    auto same = [](const std::string& x, const std::string& y) {
      std::error_code e1, e2;
      const auto cx = std::filesystem::weakly_canonical(x, e1), cy = std::filesystem::weakly_canonical(y, e2);
      return !e1 && !e2 && cx == cy;
    };
    std::string out = a.get("--out");
    if (out.empty() && !same(configPath, shipped)) out = configPath;
    SerialPort port(a.get("--port"), cfg.baud, ownerOptions("calibrate"));
    warnLatency(port);
    installSignalTorqueOff();
    const int slot = registerSignalTorqueOff(port.fd());
    BusConfig bc = busConfigFor(port, a);
    bc.returnDelay = cfg.returnDelayUs * 1e-6;
    Bus bus(port, bc);
    bus.detectEcho();
    std::vector<JointCalibration> result;
    try {
      result = calibrate(bus, cfg, o);
    } catch (...) {
      unregisterSignalTorqueOff(slot);
      throw;
    }
    unregisterSignalTorqueOff(slot);
    applyCalibration(cfg, result);
    if (!out.empty()) cfg.save(out);
    if (a.has("--json")) {
      std::cout << nlohmann::json{{"config", out.empty() ? nlohmann::json(nullptr) : nlohmann::json(out)},
                                  {"joints", calibrationJson(result)}}
                       .dump(2)
                << "\n";
    } else {
      std::printf("%-6s %-4s %-12s %-14s %s\n", "joint", "id", "kp N·m/rad", "J kg·m²", "steps");
      for (const auto& r : result) {
        std::string steps;
        for (double k : r.kpPerStep) steps += (steps.empty() ? "" : ", ") + std::to_string(k).substr(0, 6);
        std::printf("%-6s %-4d %-12.3f %-14.5f %s\n", r.joint.c_str(), r.id, r.kp, r.inertia, steps.c_str());
      }
      if (out.empty())
        std::printf("not stored: the shipped %s is only written when --out names it; pass --out FILE to keep these "
                    "values (then labd --arm-config FILE)\n",
                    shipped.c_str());
      else
        std::printf("stored in %s\n", out.c_str());
    }
    return 0;
  });
}

}  // namespace rl::hw
