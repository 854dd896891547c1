// labd: the RobustLab lab server — the dashboard's static files, the JSON API
// and the WebSocket run streams (docs/api.md, docs/server.md).
//
//   labd [--port 8080] [--db data/robustlab.db] [--web DIR] [--bind 127.0.0.1]
//        [--allow-origin ORIGIN]... [--scenarios DIR] [--threads N]
//        [--hardware PORT [--arm-config FILE] [--usb-latency-ms MS] [--hardware-limits FILE]]
//        [--tls-cert FILE --tls-key FILE] [--camera URL]
//        [--init-admin NAME] [--session-hours 12] [--session-idle-minutes 120] [--secure-cookies]
//
// Accounts (docs/api.md, "Accounts"): with no users and a loopback --bind, labd
// runs in single-user mode (everything allowed, the page says so). Bound to
// any other address it refuses to start until an admin exists: create one
// with `labctl users add NAME --role admin` or start with --init-admin NAME
// (password from ROBUSTLAB_ADMIN_PASSWORD, else generated and printed once).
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
#include "robustlab/db/accounts.hpp"
#include "robustlab/hardware/driver.hpp"
#include "robustlab/hardware/local_backend.hpp"
#include "robustlab/server/access.hpp"
#include "robustlab/server/api.hpp"
#include "robustlab/server/arm_schedule.hpp"
#include "robustlab/server/camera.hpp"
#include "robustlab/server/exercise_service.hpp"
#include "robustlab/server/http_server.hpp"
#include "robustlab/server/routes.hpp"
#include "robustlab/server/pdf.hpp"
#include "robustlab/server/run_manager.hpp"

#include <CLI/CLI.hpp>
#include <boost/asio/ip/address.hpp>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>

namespace {

// 127.0.0.0/8 and ::1 (and v4-mapped loopback).
bool isLoopback(const std::string& bind) {
  boost::system::error_code ec;
  const auto a = boost::asio::ip::make_address(bind, ec);
  if (ec) return false;
  if (a.is_v4()) return a.to_v4().is_loopback();
  const auto v6 = a.to_v6();
  if (v6.is_v4_mapped()) return boost::asio::ip::make_address_v4(boost::asio::ip::v4_mapped, v6).is_loopback();
  return v6.is_loopback();
}

}  // namespace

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
  std::string hardwareLimits;
  app.add_option("--hardware-limits", hardwareLimits,
                 "limits of hardware runs per role (JSON: {role: {max_duration, torque_limit, speed_limit, params}})");
  app.add_option("--tls-cert", opt.tlsCert, "serve HTTPS and WSS with this PEM certificate (chain); needs --tls-key");
  app.add_option("--tls-key", opt.tlsKey, "the PEM private key of --tls-cert");
  std::string cameraUrl;
  app.add_option("--camera", cameraUrl, "an MJPEG stream to relay to signed-in users (e.g. ustreamer's http://127.0.0.1:8080/stream)");
  std::string initAdmin;
  app.add_option("--init-admin", initAdmin,
                 "create this admin if there is none (password: $ROBUSTLAB_ADMIN_PASSWORD, else printed once)")
      ->envname("ROBUSTLAB_INIT_ADMIN");
  server::AccessOptions access;
  double sessionHours = access.sessions.lifetime / 3600, idleMinutes = access.sessions.idle / 60;
  app.add_option("--session-hours", sessionHours, "a sign-in lasts this long at most")
      ->check(CLI::Range(0.01, 24.0 * 31))
      ->capture_default_str();
  app.add_option("--session-idle-minutes", idleMinutes, "a session unused this long ends")
      ->check(CLI::Range(1.0, 60.0 * 24 * 31))
      ->capture_default_str();
  app.add_flag("--secure-cookies", access.secureCookies,
               "mark the session cookie Secure over plain HTTP too (behind a reverse proxy that serves HTTPS)");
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
  bool printRoutes = false, printPermissions = false;
  int pdfTimeoutSeconds = 90;
  app.add_option("--pdf-timeout", pdfTimeoutSeconds, "seconds Chromium may take to print a PDF report")
      ->check(CLI::Range(5, 3600))
      ->capture_default_str();
  app.add_flag("--print-routes", printRoutes, "print the route table (Markdown, as in docs/api.md) and exit");
  app.add_flag("--print-permissions", printPermissions,
               "print the permission table (Markdown, as in docs/api.md) and exit");
  CLI11_PARSE(app, argc, argv);
  server::setDefaultPdfTimeout(std::chrono::seconds(pdfTimeoutSeconds));
  if (printRoutes) {
    std::cout << server::routesMarkdown();
    return 0;
  }
  if (printPermissions) {
    std::cout << server::permissionsMarkdown();
    return 0;
  }
  access.sessions.lifetime = sessionHours * 3600;
  access.sessions.idle = idleMinutes * 60;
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
    // Accounts: the first admin, and the safe default beyond loopback.
    db::Accounts accounts(database);
    if (!initAdmin.empty()) {
      const char* env = std::getenv("ROBUSTLAB_ADMIN_PASSWORD");
      const auto made = accounts.ensureAdmin(initAdmin, env ? env : "");
      if (made.created && made.generated)
        std::cout << "labd: created admin '" << initAdmin << "' with one-time password: " << made.password
                  << "\nlabd: (shown only now; change it with labctl users passwd " << initAdmin << ")" << std::endl;
      else if (made.created)
        std::cout << "labd: created admin '" << initAdmin << "' with the password from ROBUSTLAB_ADMIN_PASSWORD"
                  << std::endl;
    }
    access.singleUserAllowed = isLoopback(opt.bind);
    if (!access.singleUserAllowed && accounts.countAdmins() == 0) {
      std::cerr << "labd: --bind " << opt.bind << " reaches beyond this computer, and there is no admin account yet;\n"
                << "labd: nothing may run there without accounts. Create one first:\n"
                << "labd:   labctl users add NAME --role admin --db " << dbPath << "\n"
                << "labd: or start once with --init-admin NAME (password from ROBUSTLAB_ADMIN_PASSWORD, or printed)\n";
      return 2;
    }
    server::HardwarePolicy policy =
        hardwareLimits.empty() ? server::HardwarePolicy::defaults() : server::HardwarePolicy::load(hardwareLimits);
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
    server::RunManager runs(database, limits);
    server::Api api(lib, runs, database, web, hardware.get());
    api.services().exercises = exerciseService.get();
    server::Access guard(api.services(), access);
    guard.install(api);
    server::ArmSchedule schedule(api.services(), guard, policy);
    schedule.install(api);
    std::unique_ptr<server::CameraRelay> camera;
    if (!cameraUrl.empty()) {
      camera = std::make_unique<server::CameraRelay>(cameraUrl);
      camera->start();
      api.services().camera = camera.get();
      std::cout << "labd: relaying the camera " << cameraUrl << " to signed-in users" << std::endl;
    }
    if (guard.singleUserMode())
      std::cout << "labd: single-user mode (no accounts; listening on loopback only): everything is allowed" << std::endl;
    else
      std::cout << "labd: accounts mode (" << accounts.countUsers() << " user(s)); sign in at /#/signin" << std::endl;
    server::HttpServer http(api, runs, opt);
    http.listen();
    std::cout << "RobustLab listening on " << http.url() << std::endl;
    if (!isLoopback(opt.bind)) {
      const bool everywhere = boost::asio::ip::make_address(opt.bind).is_unspecified();
      std::cout << "labd: listening on " << (everywhere ? "every network interface (" + opt.bind + ")" : opt.bind)
                << ", beyond this machine: every request needs a signed-in user or an API token";
      if (everywhere)
        std::cout << ". On this machine use " << (opt.tlsCert.empty() ? "http" : "https") << "://127.0.0.1:" << http.port()
                  << "/";
      if (opt.tlsCert.empty())
        std::cout << ". Without --tls-cert/--tls-key passwords and cookies cross the network unencrypted (use TLS, "
                     "or a reverse proxy that serves HTTPS with --secure-cookies)";
      std::cout << "." << std::endl;
    }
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
  } catch (const std::invalid_argument& e) {
    std::cerr << "labd: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "labd: " << e.what() << "\n";
    return 1;
  }
}
