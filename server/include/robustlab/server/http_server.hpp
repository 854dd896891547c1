// The HTTP / WebSocket front of labd (Boost.Beast): a listener, one session
// per connection (keep-alive, header and body limits, idle timeout) and
// WebSocket sessions for /ws/runs/{id} with an Origin check. Requests go to
// Api; WebSocket sessions subscribe to the RunManager.
#pragma once

#include "robustlab/server/api.hpp"
#include "robustlab/server/run_manager.hpp"

#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace rl::server {

struct ServerOptions {
  std::string bind = "127.0.0.1";
  unsigned short port = 8080;  // 0: any free port (see HttpServer::port())
  // Origins allowed to send state-changing requests and open WebSockets besides
  // the server's own (http://<Host>); "*" allows any. Requests without an
  // Origin header (non-browser clients) are allowed (request_policy.hpp).
  std::vector<std::string> allowedOrigins;
  // Host names (besides localhost names and this server's addresses) that
  // reach labd, e.g. through DNS or a reverse proxy: "name" or "name:port".
  std::vector<std::string> allowedHosts;
  std::size_t headerLimit = 8 * 1024;
  std::size_t bodyLimit = 64 * 1024;
  std::chrono::seconds idleTimeout{30};
  int threads = 2;         // I/O threads: parse and write only
  int workers = 3;         // worker threads: handlers that read the database, files, exports
  std::size_t workerQueue = 64;  // requests waiting for a worker before 503 busy
  // Open connections at most (HTTP and WebSocket); 0: the file-descriptor limit
  // less a reserve for the database, the arm and the runs.
  std::size_t maxConnections = 0;
  std::size_t wsSendBuffer = 64 * 1024;  // SO_SNDBUF of WebSocket sockets (bytes; 0: the system's)
};

class HttpServer {
 public:
  HttpServer(Api& api, RunManager& runs, ServerOptions options);
  ~HttpServer();

  // Binds and listens; throws std::runtime_error when the address is unusable.
  void listen();
  unsigned short port() const;
  // "http://127.0.0.1:8080/", "http://[::]:8080/" (IPv6 in brackets).
  std::string url() const;
  // The connection cap in force (after listen()).
  std::size_t maxConnections() const;
  // Serves until SIGINT / SIGTERM (or stop()); then stops the runs, stores them
  // and returns.
  void run();
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rl::server
