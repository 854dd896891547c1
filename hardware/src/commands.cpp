#include "robustlab/hardware/commands.hpp"

#include "cli_args.hpp"
#include "robustlab/hardware/driver.hpp"
#include "robustlab/hardware/emulator.hpp"
#include "robustlab/hardware/realtime.hpp"
#include "robustlab/lab/numbers.hpp"

#include <pthread.h>
#include <sys/stat.h>

#include <csignal>
#include <cstdio>
#include <iostream>

namespace rl::hw {

namespace cli {

void requirePort(const std::string& port) {
  struct stat st {};
  if (port.empty()) throw BadInput("--port PATH is required (a serial port such as /dev/ttyUSB0, or an emulator's link)");
  if (::stat(port.c_str(), &st) != 0)
    throw BadInput("--port '" + port + "': no such device (give the adapter's device, e.g. /dev/ttyUSB0, or the link "
                   "of `labctl hw emulate --link PATH`)");
  if (!S_ISCHR(st.st_mode))
    throw BadInput("--port '" + port + "' is not a serial device (a character device such as /dev/ttyUSB0)");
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

}  // namespace cli

using namespace cli;

int runEmulatorCommand(int argc, char** argv) {
  return guarded("emulate", [&] {
    Args a(argc, argv,
           {"--link", "--baud", "--ids", "--model", "--return-delay", "--drop", "--bad-checksum", "--corrupt",
            "--garbage", "--seed", "--arm", "--payload", "--load-inertia", "--usb-latency-ms", "--silent",
            "--stuck-torque", "--q0"},
           {"--torque-on", "--factory", "--echo"});
    if (a.has("--help")) {
      std::cout << "labctl hw emulate --link PATH [--baud B] [--ids 1,2,3] [--model rx28|rx64] [--return-delay US]\n"
                   "                  [--factory] [--arm none|cool3] [--payload KG] [--load-inertia KGM2]\n"
                   "                  [--echo] [--usb-latency-ms MS] [--silent IDS] [--stuck-torque IDS] [--q0 Q,Q,Q]\n"
                   "                  [--drop P] [--bad-checksum P] [--corrupt P] [--garbage P] [--seed N] [--torque-on]\n"
                   "Serves emulated RX servos on a pseudo-terminal; PATH becomes a symlink to it.\n"
                   "  --factory         factory-fresh servos: 57,143 bps and a 500 us return delay\n"
                   "  --echo            the adapter echoes every byte the host sends\n"
                   "  --usb-latency-ms  replies reach the host only after the adapter's latency timer (FTDI: 16)\n"
                   "  --silent          servos that never answer;  --stuck-torque: servos that ignore torque off\n"
                   "  --q0              where the joints are at power-up (rad), default 0\n";
      return 0;
    }
    if (!a.has("--link")) throw BadInput("--link PATH is required (where the pty symlink goes)");
    EmulatorConfig c;
    c.ids = parseIds(a.get("--ids", "1,2,3"));
    if (c.ids.empty()) throw BadInput("--ids: give at least one ID, e.g. 1,2,3");
    const auto m = modelFromName(a.get("--model", "rx28"));
    if (!m) throw BadInput("--model '" + a.get("--model") + "' is not known (allowed: rx28, rx64)");
    c.model = *m;
    c.factory = a.has("--factory");
    if (c.factory && (a.has("--baud") || a.has("--return-delay")))
      throw BadInput("--factory sets 57,143 bps and 500 us: do not combine it with --baud or --return-delay");
    c.baudValue = *units::baudValueFor(parseBaud(a.get("--baud", "1000000"), "--baud"));
    const double rd = a.number("--return-delay", 0, 0, 508);
    c.returnDelayValue = static_cast<std::uint8_t>(rd / 2);
    c.faults.dropReply = a.number("--drop", 0, 0, 1);
    c.faults.badChecksum = a.number("--bad-checksum", 0, 0, 1);
    c.faults.corruptByte = a.number("--corrupt", 0, 0, 1);
    c.faults.garbageBefore = a.number("--garbage", 0, 0, 1);
    c.faults.seed = static_cast<std::uint64_t>(a.number("--seed", 1, 0, 1e18));
    c.faults.silentIds = parseIds(a.get("--silent"), "--silent");
    c.faults.stuckTorqueIds = parseIds(a.get("--stuck-torque"), "--stuck-torque");
    c.adapter.echo = a.has("--echo");
    c.adapter.usbLatency = a.number("--usb-latency-ms", 0, 0, 255) * 1e-3;
    c.torqueEnabled = a.has("--torque-on");
    if (a.has("--q0")) {
      const auto parts = split(a.get("--q0"), ',');
      if (parts.size() != c.ids.size())
        throw BadInput("--q0: give one angle (rad) per servo (" + std::to_string(c.ids.size()) + "), e.g. 0.5,-0.3,0");
      c.q0 = sim::Vec::Zero(static_cast<int>(parts.size()));
      for (std::size_t i = 0; i < parts.size(); ++i) {
        const auto p = lab::numparse::parseDouble(parts[i]);
        const double v = p.value;
        if (!p || !(v >= units::minRad() && v <= units::maxRad()))
          throw BadInput("--q0: '" + parts[i] + "' is not an angle in [-2.62, 2.61] rad");
        c.q0[static_cast<int>(i)] = v;
      }
    }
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
    // Real servos answer within their return delay whatever the host does:
    // the emulator's thread asks for real-time priority (above the driver's).
    const std::string rt = requestRealtime(kDriverPriority + 5);
    if (!rt.empty()) std::fprintf(stderr, "labctl hw emulate: %s\n", rt.c_str());
    PtyEmulator emu(c, a.get("--link"));
    emu.start();
    const double baud = units::baudFromValue(c.factory ? 34 : c.baudValue);
    const double delay = c.factory ? 500.0 : c.returnDelayValue * 2.0;
    std::printf("emulating %zu %s servo(s) (IDs %s, joints: %s) at %.0f bps, return delay %.0f us%s%s on %s -> %s\n",
                c.ids.size(), c.model == ServoModel::rx28 ? "RX-28" : "RX-64", a.get("--ids", "1,2,3").c_str(),
                arm == "none" ? "independent" : arm.c_str(), baud, delay, c.adapter.echo ? ", echoing adapter" : "",
                c.adapter.usbLatency > 0 ? (", USB latency " + Args::fmt(c.adapter.usbLatency * 1e3) + " ms").c_str() : "",
                a.get("--link").c_str(), emu.slavePath().c_str());
    std::fflush(stdout);
    int sig = 0;
    sigwait(&set, &sig);
    emu.stop();
    std::printf("stopped (%s), %llu bytes received\n", sig == SIGINT ? "SIGINT" : "signal",
                static_cast<unsigned long long>(emu.bytesReceived()));
    return 0;
  });
}

int runDriverCommand(int, char**) { return runDriverProcess(3, 4); }

int runHwCommand(int argc, char** argv) {
  const std::string sub = argc >= 2 ? argv[1] : "";
  if (sub == "scan") return runScanCommand(argc - 1, argv + 1);
  if (sub == "emulate") return runEmulatorCommand(argc - 1, argv + 1);
  if (sub == "calibrate") return runCalibrateCommand(argc - 1, argv + 1);
  if (sub == "setup") return runSetupCommand(argc - 1, argv + 1);
  if (sub == "driver") return runDriverCommand(argc - 1, argv + 1);
  if (sub == "--help" || sub == "-h" || sub.empty()) {
    std::cout << "labctl hw scan|setup|calibrate|emulate [options]   (--help on each for its options)\n";
    return sub.empty() ? 2 : 0;
  }
  std::cerr << "labctl hw: unknown subcommand '" << sub << "' (allowed: scan, setup, calibrate, emulate)\n";
  return 2;
}

}  // namespace rl::hw
