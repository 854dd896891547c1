// labd: the RobustLab lab server — the dashboard's static files, the JSON API
// and the WebSocket run streams (docs/api.md, docs/server.md).
//
//   labd [--port 8080] [--db data/robustlab.db] [--web DIR] [--bind 127.0.0.1]
//        [--allow-origin ORIGIN]... [--scenarios DIR] [--threads N]
//        [--hardware PORT [--arm-config FILE]]
//
// --hardware: the serial port of the arm (a USB2Dynamixel's /dev/ttyUSB0, or
// the link of `labctl hw emulate`); runs with "backend": "hardware" lease it.
//
// --port 0 picks a free port; the chosen URL is printed on start:
//   RobustLab listening on http://127.0.0.1:8080/
// SIGINT / SIGTERM: running runs are stopped and stored, then labd exits 0.
#include "robustlab/db/database.hpp"
#include "robustlab/hardware/backend.hpp"
#include "robustlab/server/api.hpp"
#include "robustlab/server/http_server.hpp"
#include "robustlab/server/routes.hpp"
#include "robustlab/server/run_manager.hpp"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>

int main(int argc, char** argv) {
  using namespace rl;
  CLI::App app{"labd — RobustLab lab server: dashboard, JSON API and WebSocket run streams"};
  server::ServerOptions opt;
  std::string dbPath = "data/robustlab.db";
  std::string webDir;
  std::string scenarioDir;
  int idleSeconds = 30;
  std::string hardwarePort;
  std::string armConfig = hw::defaultArmConfigPath();
  app.add_option("--port", opt.port, "TCP port (0: any free port)")->capture_default_str();
  app.add_option("--bind", opt.bind, "address to listen on")->capture_default_str();
  app.add_option("--db", dbPath, "SQLite database file (its directory is created)")->capture_default_str();
  app.add_option("--web", webDir, "directory of the built dashboard (default: the source tree's web/dist)");
  app.add_option("--allow-origin", opt.allowedOrigins, "extra Origin allowed to open WebSockets ('*': any); repeatable");
  app.add_option("--scenarios", scenarioDir, "directory of scenario presets (default: the shipped ones)");
  app.add_option("--threads", opt.threads, "I/O threads")->check(CLI::Range(1, 64))->capture_default_str();
  app.add_option("--idle-timeout", idleSeconds, "seconds before an idle HTTP connection is closed")
      ->check(CLI::Range(1, 3600))
      ->capture_default_str();
  app.add_option("--hardware", hardwarePort, "serial port of the arm (or an emulator's link); enables hardware runs");
  app.add_option("--arm-config", armConfig, "arm configuration (JSON) for --hardware")->capture_default_str();
  bool printRoutes = false;
  app.add_flag("--print-routes", printRoutes, "print the route table (Markdown, as in docs/api.md) and exit");
  CLI11_PARSE(app, argc, argv);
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
    db::Database database(dbPath);
    if (const int n = database.markInterrupted()) std::cerr << "labd: " << n << " interrupted run(s) marked aborted\n";
    // The arm outlives the run manager: its runs hold leases on it.
    std::unique_ptr<hw::HardwareBackend> hardware;
    if (!hardwarePort.empty()) {
      hardware = std::make_unique<hw::HardwareBackend>(hardwarePort, hw::ArmConfig::load(armConfig));
      std::cout << "labd: hardware '" << hardware->config().name << "' on " << hardwarePort << std::endl;
    }
    server::RunManager runs(database);
    server::Api api(lib, runs, database, web, hardware.get());
    server::HttpServer http(api, runs, opt);
    http.listen();
    std::cout << "RobustLab listening on http://" << opt.bind << ":" << http.port() << "/" << std::endl;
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
