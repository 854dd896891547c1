// labd: the RobustLab lab server — the dashboard's static files, the JSON API
// and the WebSocket run streams (docs/api.md, docs/server.md).
//
//   labd [--port 8080] [--db data/robustlab.db] [--web DIR] [--bind 127.0.0.1]
//        [--allow-origin ORIGIN]... [--scenarios DIR] [--threads N]
//        [--hardware PORT [--arm-config FILE] [--usb-latency-ms MS]]
//
// --hardware: the serial port of the arm (a USB2Dynamixel's /dev/ttyUSB0, or
// the link of `labctl hw emulate`); runs with "backend": "hardware" lease it.
// The bus is driven by a separate driver process (`labd hw-driver`) that
// switches torque off when labd dies by any signal (docs/hardware.md).
//
// --port 0 picks a free port; the chosen URL is printed on start:
//   RobustLab listening on http://127.0.0.1:8080/
// SIGINT / SIGTERM: running runs are stopped and stored, then labd exits 0.
#include "robustlab/db/database.hpp"
#include "robustlab/db/instance_lock.hpp"
#include "robustlab/hardware/driver.hpp"
#include "robustlab/hardware/local_backend.hpp"
#include "robustlab/server/api.hpp"
#include "robustlab/server/exercise_service.hpp"
#include "robustlab/server/http_server.hpp"
#include "robustlab/server/routes.hpp"
#include "robustlab/server/pdf.hpp"
#include "robustlab/server/run_manager.hpp"

#include <CLI/CLI.hpp>
#include <boost/asio/ip/address.hpp>

#include <unistd.h>

#include <filesystem>
#include <iostream>

int main(int argc, char** argv) {
  using namespace rl;
  // `labd hw-driver`: the hardware driver process labd starts for --hardware
  // (hardware/include/robustlab/hardware/driver.hpp), on fds 3 and 4.
  if (argc >= 2 && std::string(argv[1]) == "hw-driver") return hw::runDriverProcess(3, 4);
  CLI::App app{"labd — RobustLab lab server: dashboard, JSON API and WebSocket run streams"};
  server::ServerOptions opt;
  std::string dbPath = "data/robustlab.db";
  std::string webDir;
  std::string scenarioDir;
  std::string exerciseDir;
  int idleSeconds = 30;
  std::string hardwarePort;
  std::string armConfig = hw::defaultArmConfigPath();
  app.add_option("--port", opt.port, "TCP port (0: any free port)")->capture_default_str();
  app.add_option("--bind", opt.bind, "address to listen on")->capture_default_str();
  bool trustNetwork = false;
  app.add_flag("--trust-network", trustNetwork,
               "listen beyond loopback although labd has no sign-in: everyone who can reach the port may "
               "start, stop and delete runs (an isolated lab network, or a proxy that signs users in)");
  app.add_option("--db", dbPath, "SQLite database file (its directory is created)")->capture_default_str();
  app.add_option("--web", webDir, "directory of the built dashboard (default: the source tree's web/dist)");
  app.add_option("--allow-origin", opt.allowedOrigins,
                 "extra Origin allowed to send state-changing requests and open WebSockets ('*': any); repeatable");
  app.add_option("--allow-host", opt.allowedHosts,
                 "extra Host name that reaches labd (DNS name, reverse proxy): NAME or NAME:PORT; repeatable");
  app.add_option("--scenarios", scenarioDir, "directory of scenario presets (default: the shipped ones)");
  app.add_option("--exercises", exerciseDir,
                 "directory of exercises (default: $ROBUSTLAB_EXERCISES or the shipped ones; 'none': serve none)");
  app.add_option("--threads", opt.threads, "I/O threads")->check(CLI::Range(1, 64))->capture_default_str();
  app.add_option("--workers", opt.workers, "worker threads (database, exports, reports)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--max-connections", opt.maxConnections,
                 "open connections at most (0: the file-descriptor limit less a reserve)")
      ->capture_default_str();
  app.add_option("--idle-timeout", idleSeconds, "seconds before an idle HTTP connection is closed")
      ->check(CLI::Range(1, 3600))
      ->capture_default_str();
  app.add_option("--hardware", hardwarePort, "serial port of the arm (or an emulator's link); enables hardware runs");
  app.add_option("--arm-config", armConfig, "arm configuration (JSON) for --hardware")->capture_default_str();
  double usbLatencyMs = -1;
  app.add_option("--usb-latency-ms", usbLatencyMs,
                 "USB latency allowance of the serial adapter (ms; default: its latency timer from sysfs)")
      ->check(CLI::Range(0.0, 255.0));
  bool inProcess = false;
  app.add_flag("--hardware-in-process", inProcess,
               "drive the bus inside labd instead of a separate driver process (debugging only: a labd crash "
               "then leaves the arm's torque on)");
  unsigned long memoryBudgetMiB = 1024, minFreeDiskMiB = 256;
  app.add_option("--memory-budget", memoryBudgetMiB,
                 "MiB of samples labd holds in memory at once (live runs, replays); past it: 503")
      ->check(CLI::Range(16ul, 1ul << 20))
      ->capture_default_str();
  app.add_option("--min-free-disk", minFreeDiskMiB, "MiB of free disk below which new runs are refused")
      ->capture_default_str();
  bool printRoutes = false;
  int pdfTimeoutSeconds = 90;
  app.add_option("--pdf-timeout", pdfTimeoutSeconds, "seconds Chromium may take to print a PDF report")
      ->check(CLI::Range(5, 3600))
      ->capture_default_str();
  app.add_flag("--print-routes", printRoutes, "print the route table (Markdown, as in docs/api.md) and exit");
  CLI11_PARSE(app, argc, argv);
  server::setDefaultPdfTimeout(std::chrono::seconds(pdfTimeoutSeconds));
  if (printRoutes) {
    std::cout << server::routesMarkdown();
    return 0;
  }
  opt.idleTimeout = std::chrono::seconds(idleSeconds);

  try {
    const lab::ScenarioLibrary lib(scenarioDir.empty() ? lab::defaultScenarioDir() : std::filesystem::path(scenarioDir));
    std::filesystem::path web = webDir;
    if (web.empty() && std::filesystem::is_directory(ROBUSTLAB_WEB_DIST)) web = ROBUSTLAB_WEB_DIST;
    if (!webDir.empty() && !std::filesystem::is_directory(web)) {
      std::cerr << "labd: --web '" << webDir << "' is not a directory\n";
      return 2;
    }
    // One labd per database: a second one would mark the first one's live runs interrupted.
    db::InstanceLock dbLock(db::lockFileOf(dbPath), "the database '" + dbPath + "'");
    db::Database database(dbPath);
    if (const int n = database.markInterrupted())
      std::cerr << "labd: " << n << " run(s) left running by a previous labd marked interrupted (their flushed samples are kept)\n";
    // The arm outlives the run manager: its runs hold leases on it.
    std::unique_ptr<hw::HardwareBackend> hardware;
    if (!hardwarePort.empty()) {
      const hw::ArmConfig arm = hw::ArmConfig::load(armConfig);
      if (inProcess) {
        hw::LocalBackendOptions o;
        o.usbLatencyMs = usbLatencyMs;
        o.serial.owner = "labd (pid " + std::to_string(getpid()) + ")";
        hardware = std::make_unique<hw::LocalHardwareBackend>(hardwarePort, arm, o);
      } else {
        hw::DriverOptions o;
        o.usbLatencyMs = usbLatencyMs;
        hardware = std::make_unique<hw::DriverHardwareBackend>(hardwarePort, arm, o);
      }
      std::cout << "labd: hardware '" << hardware->config().name << "' on " << hardwarePort << std::endl;
    }
    server::Limits limits;
    limits.memoryBudget = static_cast<std::size_t>(memoryBudgetMiB) << 20;
    limits.minFreeDisk = static_cast<unsigned long long>(minFreeDiskMiB) << 20;
    // The exercises, validated now: a file that does not fit stops labd with its error. They
    // outlive the run manager: a run of a task points to the task's preset.
    std::unique_ptr<server::ExerciseService> exerciseService;
    if (exerciseDir != "none") {
      const std::filesystem::path dir = exerciseDir.empty() ? exercises::defaultExerciseDir() : std::filesystem::path(exerciseDir);
      if (std::filesystem::is_directory(dir)) {
        exerciseService = std::make_unique<server::ExerciseService>(lib, dir);
      } else if (!exerciseDir.empty()) {
        std::cerr << "labd: --exercises '" << exerciseDir << "' is not a directory\n";
        return 2;
      }
    }
    // Nothing beyond this machine without sign-in, unless the operator says the network is trusted.
    const auto bound = boost::asio::ip::make_address(opt.bind);
    if (!bound.is_loopback() && !trustNetwork) {
      std::cerr << "labd: --bind " << opt.bind << " would let anyone who can reach this machine start, stop and "
                << "delete runs" << (hardware ? " and move the arm" : "") << ": labd has no sign-in. Bind "
                << "127.0.0.1 (the default) or ::1, or add --trust-network if every user of this network may "
                << "do that.\n";
      return 2;
    }
    server::RunManager runs(database, limits);
    server::Api api(lib, runs, database, web, hardware.get());
    api.services().exercises = exerciseService.get();
    server::HttpServer http(api, runs, opt);
    http.listen();
    std::cout << "RobustLab listening on " << http.url() << std::endl;
    if (bound.is_unspecified())
      std::cout << "labd: WARNING: listening on every network interface (" << opt.bind
                << "): anyone who can reach this machine on port " << http.port()
                << " can open the dashboard, start and stop runs, delete them"
                << (hardware ? " and move the arm" : "") << ". On this machine use http://127.0.0.1:" << http.port()
                << "/. Bind 127.0.0.1 (the default) unless every user of this network may do that." << std::endl;
    else if (!bound.is_loopback())
      std::cout << "labd: WARNING: listening on " << opt.bind << ", beyond this machine: anyone who can reach "
                << opt.bind << ":" << http.port() << " can start and stop runs" << (hardware ? " and move the arm" : "")
                << "." << std::endl;
    if (web.empty()) std::cout << "labd: the dashboard is not built; serving a placeholder page" << std::endl;
    http.run();
    std::cout << "labd: stopped" << std::endl;
    return 0;
  } catch (const lab::ScenarioError& e) {
    std::cerr << "labd: " << e.what() << "\n";
    return 2;
  } catch (const hw::HardwareError& e) {
    std::cerr << "labd: hardware: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "labd: " << e.what() << "\n";
    return 1;
  }
}
