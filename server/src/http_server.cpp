#include "robustlab/server/http_server.hpp"

#include <boost/asio/signal_set.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <algorithm>
#include <cctype>
#include <deque>
#include <iostream>
#include <thread>

namespace rl::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

constexpr const char* kServerName = "labd/0.1.0";

http::response<http::string_body> toBeast(Response r, unsigned version, bool keepAlive) {
  http::response<http::string_body> res{static_cast<http::status>(r.status), version};
  res.set(http::field::server, kServerName);
  if (!r.contentType.empty()) res.set(http::field::content_type, r.contentType);
  for (auto& [k, v] : r.headers) res.set(k, v);
  res.keep_alive(keepAlive);
  res.body() = std::move(r.body);
  res.prepare_payload();
  return res;
}

std::string errorBody(const std::string& code, const std::string& detail) {
  return nlohmann::json{{"error", code}, {"detail", detail}}.dump();
}

// One WebSocket client of a run stream.
class WsSession : public Subscriber, public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket&& socket, RunManager& runs, long long runId)
      : ws_(std::move(socket)), runs_(runs), runId_(runId) {}

  void start(http::request<http::string_body> req) {
    beast::get_lowest_layer(ws_).expires_never();
    auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
    timeouts.idle_timeout = std::chrono::seconds(60);
    timeouts.keep_alive_pings = true;
    ws_.set_option(timeouts);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, kServerName); }));
    ws_.read_message_max(4096);
    ws_.async_accept(req, beast::bind_front_handler(&WsSession::onAccept, shared_from_this()));
  }

  void send(std::shared_ptr<const std::string> frame) override {
    net::post(ws_.get_executor(), [self = shared_from_this(), frame = std::move(frame)]() mutable {
      if (self->gone_) {
        self->pending.fetch_sub(1);
        return;
      }
      self->queue_.push_back(std::move(frame));
      if (!self->writing_) self->doWrite();
    });
  }

  void finish() override {
    net::post(ws_.get_executor(), [self = shared_from_this()] {
      self->finishing_ = true;
      if (!self->writing_ && self->queue_.empty()) self->doClose();
    });
  }

  bool gone() const override { return gone_.load(); }

 private:
  void onAccept(beast::error_code ec) {
    if (ec) {
      gone_ = true;
      return;
    }
    if (!runs_.subscribe(runId_, shared_from_this())) {
      gone_ = true;
      ws_.async_close(websocket::close_reason(websocket::close_code::policy_error, "no such run"),
                      [self = shared_from_this()](beast::error_code) {});
      return;
    }
    doRead();
  }

  // Client messages are not part of the protocol; read them to see pings and the close.
  void doRead() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        self->gone_ = true;
        return;
      }
      self->buffer_.consume(self->buffer_.size());
      self->doRead();
    });
  }

  void doWrite() {
    writing_ = true;
    ws_.text(true);
    ws_.async_write(net::buffer(*queue_.front()), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->queue_.pop_front();
      self->pending.fetch_sub(1);
      if (ec) {
        self->gone_ = true;
        self->pending.fetch_sub(static_cast<int>(self->queue_.size()));
        self->queue_.clear();
        self->writing_ = false;
        return;
      }
      if (!self->queue_.empty()) {
        self->doWrite();
        return;
      }
      self->writing_ = false;
      if (self->finishing_) self->doClose();
    });
  }

  void doClose() {
    if (closing_) return;
    closing_ = true;
    ws_.async_close(websocket::close_code::normal, [self = shared_from_this()](beast::error_code) { self->gone_ = true; });
  }

  websocket::stream<beast::tcp_stream> ws_;
  RunManager& runs_;
  long long runId_;
  beast::flat_buffer buffer_;
  std::deque<std::shared_ptr<const std::string>> queue_;
  bool writing_ = false, finishing_ = false, closing_ = false;
  std::atomic<bool> gone_{false};
};

// One HTTP connection: read a request, answer, repeat while keep-alive.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, Api& api, RunManager& runs, const ServerOptions& opt)
      : stream_(std::move(socket)), api_(api), runs_(runs), opt_(opt) {}

  void start() {
    net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::doRead, shared_from_this()));
  }

 private:
  void doRead() {
    parser_.emplace();
    parser_->header_limit(static_cast<std::uint32_t>(opt_.headerLimit));
    parser_->body_limit(opt_.bodyLimit);
    stream_.expires_after(opt_.idleTimeout);
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::onRead, shared_from_this()));
  }

  void onRead(beast::error_code ec, std::size_t) {
    if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == net::error::connection_reset ||
        ec == net::error::eof || ec == net::error::operation_aborted)
      return doClose();
    if (ec == http::error::body_limit)
      return sendError(413, "too_large", "the request body is over the limit of " + std::to_string(opt_.bodyLimit) + " bytes");
    if (ec == http::error::header_limit)
      return sendError(431, "too_large", "the request header is over the limit of " + std::to_string(opt_.headerLimit) + " bytes");
    if (ec) {
      if (ec == http::error::partial_message && buffer_.size() == 0 && !parser_->got_some()) return doClose();
      return sendError(400, "bad_request", "malformed HTTP request: " + ec.message());
    }
    auto req = parser_->release();
    if (websocket::is_upgrade(req)) return upgrade(std::move(req));
    Request r;
    r.method = std::string(req.method_string());
    r.target = std::string(req.target());
    r.body = std::move(req.body());
    for (const auto& field : req) {
      std::string name(field.name_string());
      std::transform(name.begin(), name.end(), name.begin(), [](unsigned char ch) { return std::tolower(ch); });
      r.headers[name] = std::string(field.value());
    }
    beast::error_code peerEc;
    const auto peer = stream_.socket().remote_endpoint(peerEc);
    if (!peerEc) r.remote = peer.address().to_string();
    const bool head = req.method() == http::verb::head;
    if (head) r.method = "GET";
    Response res = api_.handle(r);
    auto msg = toBeast(std::move(res), req.version(), req.keep_alive());
    if (head) {
      http::response<http::empty_body> h{msg.result(), msg.version()};
      for (const auto& f : msg) h.set(f.name_string(), f.value());
      h.keep_alive(msg.keep_alive());
      auto sp = std::make_shared<http::response<http::empty_body>>(std::move(h));
      http::async_write(stream_, *sp, [self = shared_from_this(), sp](beast::error_code e, std::size_t) {
        if (e || !sp->keep_alive()) return self->doClose();
        self->doRead();
      });
      return;
    }
    write(std::move(msg));
  }

  void upgrade(http::request<http::string_body> req) {
    const auto id = api_.streamTarget(std::string(req.target()));
    if (!id) return sendError(404, "not_found", "no such stream " + std::string(req.target()) + "; use /ws/runs/{id} of an existing run");
    const std::string origin(req[http::field::origin]);
    if (!origin.empty() && !originAllowed(origin, std::string(req[http::field::host])))
      return sendError(403, "forbidden", "WebSocket origin '" + origin + "' is not allowed; start labd with --allow-origin " + origin);
    stream_.expires_never();
    std::make_shared<WsSession>(stream_.release_socket(), runs_, *id)->start(std::move(req));
  }

  bool originAllowed(const std::string& origin, const std::string& host) const {
    if (origin == "http://" + host || origin == "https://" + host) return true;
    for (const auto& o : opt_.allowedOrigins)
      if (o == "*" || o == origin) return true;
    return false;
  }

  void sendError(int status, const std::string& code, const std::string& detail) {
    Response r;
    r.status = status;
    r.body = errorBody(code, detail);
    write(toBeast(std::move(r), 11, false));
  }

  void write(http::response<http::string_body> msg) {
    auto sp = std::make_shared<http::response<http::string_body>>(std::move(msg));
    stream_.expires_after(opt_.idleTimeout);
    http::async_write(stream_, *sp, [self = shared_from_this(), sp](beast::error_code ec, std::size_t) {
      if (ec || !sp->keep_alive()) return self->doClose();
      self->doRead();
    });
  }

  void doClose() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    stream_.socket().close(ec);
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  Api& api_;
  RunManager& runs_;
  const ServerOptions& opt_;
};

}  // namespace

struct HttpServer::Impl {
  Impl(Api& a, RunManager& r, ServerOptions o)
      : api(a), runs(r), opt(std::move(o)), ioc(std::max(1, opt.threads)), acceptor(net::make_strand(ioc)),
        signals(ioc, SIGINT, SIGTERM) {}

  void accept() {
    acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
      if (ec) {
        if (ec == net::error::operation_aborted || !acceptor.is_open()) return;
      } else {
        std::make_shared<HttpSession>(std::move(socket), api, runs, opt)->start();
      }
      accept();
    });
  }

  void beginShutdown() {
    net::post(acceptor.get_executor(), [this] {
      beast::error_code ec;
      acceptor.close(ec);
    });
    if (shutdownThread.joinable()) return;
    shutdownThread = std::thread([this] {
      runs.shutdown();
      // Give the sessions a moment to write the final frames.
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      ioc.stop();
    });
  }

  Api& api;
  RunManager& runs;
  ServerOptions opt;
  net::io_context ioc;
  tcp::acceptor acceptor;
  net::signal_set signals;
  std::thread shutdownThread;
  std::mutex shutdownMutex;
};

HttpServer::HttpServer(Api& api, RunManager& runs, ServerOptions options)
    : impl_(std::make_unique<Impl>(api, runs, std::move(options))) {}

HttpServer::~HttpServer() {
  if (impl_->shutdownThread.joinable()) impl_->shutdownThread.join();
}

void HttpServer::listen() {
  beast::error_code ec;
  const auto address = net::ip::make_address(impl_->opt.bind, ec);
  if (ec) throw std::runtime_error("--bind '" + impl_->opt.bind + "' is not an IP address: " + ec.message());
  const tcp::endpoint ep{address, impl_->opt.port};
  auto& a = impl_->acceptor;
  a.open(ep.protocol(), ec);
  if (!ec) a.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) a.bind(ep, ec);
  if (!ec) a.listen(net::socket_base::max_listen_connections, ec);
  if (ec)
    throw std::runtime_error("cannot listen on " + impl_->opt.bind + ":" + std::to_string(impl_->opt.port) + ": " +
                             ec.message());
}

unsigned short HttpServer::port() const { return impl_->acceptor.local_endpoint().port(); }

void HttpServer::run() {
  impl_->signals.async_wait([this](beast::error_code ec, int) {
    if (!ec) {
      std::lock_guard lock(impl_->shutdownMutex);
      impl_->beginShutdown();
    }
  });
  impl_->accept();
  std::vector<std::thread> threads;
  for (int i = 1; i < impl_->opt.threads; ++i) threads.emplace_back([this] { impl_->ioc.run(); });
  impl_->ioc.run();
  for (auto& t : threads) t.join();
  if (impl_->shutdownThread.joinable()) impl_->shutdownThread.join();
}

void HttpServer::stop() {
  std::lock_guard lock(impl_->shutdownMutex);
  impl_->beginShutdown();
}

}  // namespace rl::server
