// The sessions of labd's transport (after Beast's advanced server example):
// one HttpSession per connection, handing requests to the worker pool and
// writing the answers; a WsSession per run-stream client. Both are templates
// on the stream: plain TCP (beast::tcp_stream) or TLS over TCP
// (beast::ssl_stream, `labd --tls-cert/--tls-key`), instantiated for both in
// http_session.cpp and ws_session.cpp. Private to server/src.
#pragma once

#include "robustlab/server/api.hpp"
#include "robustlab/server/http_server.hpp"
#include "robustlab/server/run_manager.hpp"
#include "robustlab/server/worker_pool.hpp"

#include <boost/asio/ssl.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>

#include <atomic>
#include <chrono>
#include <deque>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <type_traits>

namespace rl::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
namespace ssl = net::ssl;

inline constexpr const char* kServerName = "labd/0.1.0";

// The transport under a session: plain TCP, or TLS over TCP.
using PlainStream = beast::tcp_stream;
using TlsStream = beast::ssl_stream<beast::tcp_stream>;
template <class Stream>
inline constexpr bool isTls = std::is_same_v<Stream, TlsStream>;

// What the connection tracker needs of an HTTP session, whatever its stream.
class TrackedSession {
 public:
  virtual ~TrackedSession() = default;
  virtual bool idle() const = 0;
  // Closes the connection if it is still waiting for a request (from any thread).
  virtual void closeIfIdle() = 0;
};

// The open connections: a cap below the file-descriptor limit, and the idle
// HTTP sessions that may be closed to make room (oldest first).
class ConnectionTracker {
 public:
  explicit ConnectionTracker(std::size_t cap) : cap_(cap) {}
  std::size_t count() const { return count_.load(); }
  std::size_t cap() const { return cap_; }
  bool full() const { return count_.load() >= cap_; }

  std::list<std::weak_ptr<TrackedSession>>::iterator addHttp(const std::shared_ptr<TrackedSession>& s);
  void removeHttp(std::list<std::weak_ptr<TrackedSession>>::iterator it);
  void addStream() { ++count_; }
  void removeStream() { --count_; }
  // Closes the oldest idle HTTP session; false when none is idle.
  bool evictIdle();

 private:
  std::size_t cap_;
  std::atomic<std::size_t> count_{0};
  std::mutex mutex_;
  std::list<std::weak_ptr<TrackedSession>> http_;
};

struct ServerContext {
  Api& api;
  RunManager& runs;
  const ServerOptions& opt;
  WorkerPool& pool;
  // Shared: a WebSocket session held by the run manager may outlive the server.
  std::shared_ptr<ConnectionTracker> conns;
};

// The API's request from Beast's, with lower-case header names, the peer and
// whether it came over TLS.
Request toRequest(const http::request<http::string_body>& req, const tcp::socket& socket, bool tls);
// Beast's response from the API's, with the security headers.
http::response<http::string_body> toBeast(Response r, unsigned version, bool keepAlive);
// {"error": code, "detail": detail}, valid UTF-8 whatever the detail holds.
std::string errorBody(const std::string& code, const std::string& detail);
// The last resort: logs an exception that escaped a handler.
void logEscaped(const char* where, const std::exception* e);

// One HTTP connection. Over TLS the handshake comes first and the close is a
// TLS shutdown.
template <class Stream>
class HttpSession : public TrackedSession, public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  HttpSession(Stream&& stream, ServerContext& ctx);
  ~HttpSession() override;
  void start();
  bool idle() const override { return idle_.load(); }
  void closeIfIdle() override;

 private:
  void onHandshake(beast::error_code ec);
  void doRead();
  void onRead(beast::error_code ec, std::size_t n);
  void handleRead(beast::error_code ec);
  void answerInternal();
  void dispatch(Request r, unsigned version, bool keepAlive, bool head);
  void upgrade(std::shared_ptr<http::request<http::string_body>> req, Request r);
  void respond(Response res, unsigned version, bool keepAlive, bool head);
  void startStream(Response res, unsigned version, bool keepAlive);
  void nextPiece(std::shared_ptr<std::function<std::optional<std::string>()>> gen, bool keepAlive);
  void writePiece(std::shared_ptr<std::function<std::optional<std::string>()>> gen, bool keepAlive,
                  std::optional<std::string> piece, bool failed);
  void sendError(int status, const std::string& code, const std::string& detail, bool keepAlive = false,
                 unsigned version = 11);
  void write(http::response<http::string_body> msg);
  void doClose();
  void closeSocket();
  tcp::socket& socket() { return beast::get_lowest_layer(stream_).socket(); }

  Stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  ServerContext& ctx_;
  std::shared_ptr<ConnectionTracker> conns_;
  std::list<std::weak_ptr<TrackedSession>>::iterator tracked_;
  bool registered_ = false;
  bool upgraded_ = false;      // the stream now belongs to a WsSession
  bool shuttingDown_ = false;  // TLS close_notify under way
  std::atomic<bool> idle_{false};
};

// One WebSocket client of a run stream. Counts the bytes it has been handed
// and not yet written (the streamer keeps that bounded and decimates by it)
// and keeps its kernel send buffer small, so that lag shows up here and not
// in megabytes of socket queue. `ticket` lists the client as a watcher of the
// run (the hardware strip's watchers) while the session lives.
template <class Stream>
class WsSession : public Subscriber, public std::enable_shared_from_this<WsSession<Stream>> {
 public:
  WsSession(Stream&& stream, ServerContext& ctx, StreamTarget target, std::shared_ptr<void> ticket);
  ~WsSession() override;
  void start(std::shared_ptr<http::request<http::string_body>> req);

  void send(std::shared_ptr<const std::string> frame) override;
  void finish() override;
  bool gone() const override { return gone_.load(); }

 private:
  void onAccept(beast::error_code ec);
  void subscribed(bool ok, std::string error);
  void failStream(const std::string& detail, const std::string& code = "internal");
  void doRead();
  void doWrite();
  void doClose();

  websocket::stream<Stream> ws_;
  ServerContext& ctx_;
  std::shared_ptr<ConnectionTracker> conns_;
  StreamTarget target_;
  std::shared_ptr<void> ticket_;
  beast::flat_buffer buffer_;
  std::deque<std::shared_ptr<const std::string>> queue_;
  bool writing_ = false, finishing_ = false, closing_ = false;
  std::atomic<bool> gone_{false};
};

}  // namespace rl::server
