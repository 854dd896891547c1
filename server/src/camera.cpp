#include "robustlab/server/camera.hpp"

#include "robustlab/db/sessions.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <stdexcept>
#include <sys/socket.h>

namespace rl::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using nlohmann::json;

CameraRelay::CameraRelay(const std::string& url) : url_(url) {
  const std::string scheme = "http://";
  if (url.rfind(scheme, 0) != 0)
    throw std::invalid_argument("--camera '" + url + "': expected an http:// URL of an MJPEG stream (e.g. http://127.0.0.1:8080/stream)");
  const std::string rest = url.substr(scheme.size());
  const auto slash = rest.find('/');
  const std::string hostport = rest.substr(0, slash);
  target_ = slash == std::string::npos ? "/" : rest.substr(slash);
  const auto colon = hostport.rfind(':');
  host_ = colon == std::string::npos ? hostport : hostport.substr(0, colon);
  port_ = colon == std::string::npos ? "80" : hostport.substr(colon + 1);
  if (host_.empty() || port_.empty() || port_.find_first_not_of("0123456789") != std::string::npos)
    throw std::invalid_argument("--camera '" + url + "': expected http://HOST[:PORT]/PATH");
}

CameraRelay::~CameraRelay() { stop(); }

void CameraRelay::start() {
  thread_ = std::thread([this] { loop(); });
}

void CameraRelay::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (const int fd = fd_.load(); fd >= 0) ::shutdown(fd, SHUT_RDWR);  // wakes a blocking read
  if (thread_.joinable()) thread_.join();
}

std::optional<CameraRelay::Frame> CameraRelay::latest(double maxAge) const {
  std::lock_guard lock(mutex_);
  if (!frame_.jpeg || db::unixNow() - frame_.receivedAt > maxAge) return std::nullopt;
  return frame_;
}

json CameraRelay::status() const {
  std::lock_guard lock(mutex_);
  return {{"url", url_},
          {"connected", connected_},
          {"frames", frames_},
          {"error", error_.empty() ? json() : json(error_)},
          {"last_frame_age_s", frame_.jpeg ? json(db::unixNow() - frame_.receivedAt) : json()}};
}

void CameraRelay::loop() {
  for (;;) {
    try {
      session();
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      error_ = e.what();
    }
    std::unique_lock lock(mutex_);
    connected_ = false;
    if (cv_.wait_for(lock, std::chrono::seconds(2), [this] { return stop_; })) return;
  }
}

void CameraRelay::session() {
  net::io_context ioc;
  tcp::resolver resolver(ioc);
  tcp::socket socket(ioc);
  net::connect(socket, resolver.resolve(host_, port_));
  fd_ = socket.native_handle();
  struct Forget {
    std::atomic<int>& fd;
    ~Forget() { fd = -1; }
  } forget{fd_};
  {
    std::lock_guard lock(mutex_);
    if (stop_) return;
  }
  http::request<http::empty_body> req{http::verb::get, target_, 11};
  req.set(http::field::host, host_ + ":" + port_);
  req.set(http::field::user_agent, "labd camera relay");
  http::write(socket, req);
  beast::flat_buffer buf;
  http::response_parser<http::empty_body> head;
  http::read_header(socket, buf, head);
  const auto& res = head.get();
  if (res.result() != http::status::ok)
    throw std::runtime_error("the camera answered HTTP " + std::to_string(res.result_int()));
  const std::string type(res[http::field::content_type]);
  const auto b = type.find("boundary=");
  if (type.find("multipart/") == std::string::npos || b == std::string::npos)
    throw std::runtime_error("the camera's answer is not an MJPEG stream (Content-Type '" + type + "')");
  std::string boundary = type.substr(b + 9);
  if (!boundary.empty() && boundary.front() == '"') boundary = boundary.substr(1, boundary.find('"', 1) - 1);
  if (boundary.rfind("--", 0) == 0) boundary = boundary.substr(2);  // some cameras repeat the dashes
  Parser parser(boundary);
  {
    std::lock_guard lock(mutex_);
    connected_ = true;
    error_.clear();
  }
  auto onFrame = [this](std::string jpeg) {
    std::lock_guard lock(mutex_);
    frame_.jpeg = std::make_shared<const std::string>(std::move(jpeg));
    frame_.seq = ++frames_;
    frame_.receivedAt = db::unixNow();
  };
  // What the header read already took from the body, then the socket.
  const auto pending = buf.data();
  parser.feed(static_cast<const char*>(pending.data()), pending.size(), onFrame);
  char chunk[65536];
  for (;;) {
    {
      std::lock_guard lock(mutex_);
      if (stop_) break;
    }
    beast::error_code ec;
    const std::size_t n = socket.read_some(net::buffer(chunk), ec);
    if (ec) throw std::runtime_error(ec == net::error::eof ? std::string("the camera closed the stream") : ec.message());
    parser.feed(chunk, n, onFrame);
  }
}

}  // namespace rl::server
