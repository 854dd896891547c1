// Test helpers: labd as a subprocess on a free port, and small blocking HTTP,
// WebSocket and raw-socket clients (Boost.Beast) with timeouts.
#pragma once

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace labd_test {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using nlohmann::json;

// labd started with --port 0 and the given database; killed at destruction.
class Labd {
 public:
  // The labd under test: LABD_UNDER_TEST overrides the built one (to show that
  // a regression test fails on an older labd).
  static std::string labdPath() {
    const char* env = std::getenv("LABD_UNDER_TEST");
    return env && *env ? env : LABD_PATH;
  }
  // `beforeExec` runs in the child just before exec (resource limits, signals).
  explicit Labd(const std::filesystem::path& db, std::vector<std::string> extra = {},
                std::function<void()> beforeExec = {})
      : beforeExec_(std::move(beforeExec)) {
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      if (beforeExec_) beforeExec_();
      std::vector<std::string> args = {labdPath(), "--port", "0", "--db", db.string(), "--threads", "2"};
      for (auto& a : extra) args.push_back(a);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(args[0].c_str(), argv.data());
      _exit(127);
    }
    close(out[1]);
    out_ = fdopen(out[0], "r");
    // "RobustLab listening on http://127.0.0.1:PORT/"
    char line[512];
    while (std::fgets(line, sizeof line, out_)) {
      const std::string s(line);
      // Only the listening line: others name URLs too (the camera labd relays).
      const auto p = s.rfind("RobustLab listening on ", 0) == 0 ? s.find("://127.0.0.1:") : std::string::npos;  // http or https
      if (p != std::string::npos) {
        port_ = static_cast<unsigned short>(std::stoi(s.substr(p + 13)));
        break;
      }
    }
    if (!port_) {
      kill9();
      throw std::runtime_error("labd did not print its URL");
    }
  }
  ~Labd() {
    if (pid_ > 0) kill9();
    if (out_) std::fclose(out_);
  }
  unsigned short port() const { return port_; }
  pid_t pid() const { return pid_; }
  bool alive() const { return pid_ > 0 && waitpid(pid_, nullptr, WNOHANG) == 0; }
  void kill9() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  // SIGTERM and wait; returns the exit status.
  int terminate() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  std::function<void()> beforeExec_;
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
  unsigned short port_ = 0;
};

struct Reply {
  int status = 0;
  std::string body;
  std::string contentType;
  json j() const { return json::parse(body, nullptr, false); }
};

inline Reply request(unsigned short port, http::verb method, const std::string& target, const std::string& body = "",
                     int seconds = 20) {
  net::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.expires_after(std::chrono::seconds(seconds));
  stream.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
  http::request<http::string_body> req{method, target, 11};
  req.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  if (!body.empty()) {
    req.set(http::field::content_type, "application/json");
    req.body() = body;
  }
  req.prepare_payload();
  http::write(stream, req);
  beast::flat_buffer buf;
  http::response_parser<http::string_body> parser;
  parser.body_limit(1ull << 30);
  http::read(stream, buf, parser);
  auto res = parser.release();
  beast::error_code ec;
  stream.socket().shutdown(tcp::socket::shutdown_both, ec);
  return {static_cast<int>(res.result_int()), res.body(), std::string(res[http::field::content_type])};
}

inline Reply get(unsigned short port, const std::string& target) { return request(port, http::verb::get, target); }
// A GET that may take long (a PDF printed by Chromium on a loaded machine).
inline Reply getWithin(unsigned short port, const std::string& target, int seconds) {
  return request(port, http::verb::get, target, "", seconds);
}
inline Reply post(unsigned short port, const std::string& target, const json& body) {
  return request(port, http::verb::post, target, body.dump());
}

// Sends raw bytes, half-closes, and returns whatever comes back until EOF
// (empty when the server closed without answering).
inline std::string rawExchange(unsigned short port, const std::string& bytes,
                               std::chrono::seconds timeout = std::chrono::seconds(10)) {
  net::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.expires_after(timeout);
  stream.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
  beast::error_code ec;
  net::write(stream, net::buffer(bytes), ec);
  stream.socket().shutdown(tcp::socket::shutdown_send, ec);
  std::string out;
  char buf[4096];
  for (;;) {
    const std::size_t n = stream.read_some(net::buffer(buf), ec);
    out.append(buf, n);
    if (ec) break;
  }
  return out;
}

// A WebSocket client reading JSON frames.
class WsClient {
 public:
  // receiveBuffer > 0: a small SO_RCVBUF, to play a slow client.
  WsClient(unsigned short port, const std::string& target, const std::string& origin = "", int receiveBuffer = 0)
      : ws_(ioc_) {
    beast::get_lowest_layer(ws_).expires_after(std::chrono::seconds(10));
    if (receiveBuffer > 0) {
      auto& sock = beast::get_lowest_layer(ws_).socket();
      sock.open(tcp::v4());
      sock.set_option(net::socket_base::receive_buffer_size(receiveBuffer));
    }
    beast::get_lowest_layer(ws_).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    if (!origin.empty())
      ws_.set_option(websocket::stream_base::decorator([origin](websocket::request_type& r) { r.set(http::field::origin, origin); }));
    ws_.handshake("127.0.0.1:" + std::to_string(port), target);
    beast::get_lowest_layer(ws_).expires_never();
  }
  // The next frame, or null once the server closed the stream.
  json next(std::chrono::seconds timeout = std::chrono::seconds(30)) {
    beast::get_lowest_layer(ws_).expires_after(timeout);
    beast::flat_buffer buf;
    beast::error_code ec;
    ws_.read(buf, ec);
    if (ec) return nullptr;
    return json::parse(beast::buffers_to_string(buf.data()), nullptr, false);
  }
  // Reads until the server closes; returns every frame.
  std::vector<json> all(std::chrono::seconds timeout = std::chrono::seconds(60)) {
    std::vector<json> out;
    for (json f = next(timeout); !f.is_null(); f = next(timeout)) out.push_back(std::move(f));
    return out;
  }

 private:
  net::io_context ioc_;
  websocket::stream<beast::tcp_stream> ws_;
};

inline std::filesystem::path tempDb(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("labd-test-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  auto p = dir / (name + ".db");
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(p.string() + ext);
  return p;
}

// Polls GET /api/runs/{id} until the run is no longer running.
inline json waitEnded(unsigned short port, long long id, double seconds = 60) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  json j;
  while (std::chrono::steady_clock::now() < deadline) {
    j = get(port, "/api/runs/" + std::to_string(id)).j();
    if (j.value("status", "") != "running" && j.contains("metrics") && !j["metrics"].is_null()) return j;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return j;
}

}  // namespace labd_test
