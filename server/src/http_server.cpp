// The listener and the I/O threads of labd (after Beast's advanced server
// example): accepts connections up to a cap below the file-descriptor limit
// (closing idle keep-alive connections to make room, backing off when the
// process runs out of descriptors), runs the I/O threads with a last-resort
// catch, and shuts down on SIGINT / SIGTERM. With --tls-cert/--tls-key every
// connection is TLS (tls.cpp: the OpenSSL context). Sessions: http_session.cpp,
// ws_session.cpp.
#include "robustlab/server/http_server.hpp"
#include "robustlab/server/study_manager.hpp"

#include "sessions.hpp"
#include "tls.hpp"

#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include <sys/resource.h>

#include <algorithm>
#include <iostream>
#include <thread>
#include <vector>

namespace rl::server {

std::list<std::weak_ptr<TrackedSession>>::iterator ConnectionTracker::addHttp(const std::shared_ptr<TrackedSession>& s) {
  std::lock_guard lock(mutex_);
  ++count_;
  return http_.insert(http_.end(), s);
}

void ConnectionTracker::removeHttp(std::list<std::weak_ptr<TrackedSession>>::iterator it) {
  std::lock_guard lock(mutex_);
  http_.erase(it);
  --count_;
}

bool ConnectionTracker::evictIdle() {
  std::shared_ptr<TrackedSession> victim;
  // The sessions looked at are released only after the lock: one that ended
  // meanwhile on another thread is destroyed here, and its destructor takes
  // the lock (removeHttp) — under the lock that was a deadlock of the acceptor.
  std::vector<std::shared_ptr<TrackedSession>> seen;
  {
    std::lock_guard lock(mutex_);
    for (auto& w : http_) {
      auto s = w.lock();
      if (!s) continue;
      if (s->idle()) {
        victim = std::move(s);
        break;
      }
      seen.push_back(std::move(s));
    }
  }
  seen.clear();
  if (!victim) return false;
  victim->closeIfIdle();
  return true;
}

namespace {

// The descriptors kept free for the database (file, WAL, shared memory, lock),
// the arm's port, logs and the worker pool's files.
constexpr std::size_t kFdReserve = 64;

std::size_t defaultConnectionCap() {
  rlimit rl{};
  if (getrlimit(RLIMIT_NOFILE, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY) return 4096;
  const auto limit = static_cast<std::size_t>(rl.rlim_cur);
  return limit > 2 * kFdReserve ? std::min<std::size_t>(limit - kFdReserve, 16384) : std::max<std::size_t>(limit / 2, 4);
}

}  // namespace

struct HttpServer::Impl {
  Impl(Api& a, RunManager& r, ServerOptions o)
      : api(a),
        runs(r),
        opt(std::move(o)),
        conns(std::make_shared<ConnectionTracker>(opt.maxConnections ? opt.maxConnections : defaultConnectionCap())),
        pool(opt.workers, opt.workerQueue),
        ctx{api, runs, opt, pool, conns},
        ioc(std::max(1, opt.threads)),
        acceptor(net::make_strand(ioc)),
        backoffTimer(acceptor.get_executor()),
        signals(ioc, SIGINT, SIGTERM) {
    if (!opt.tlsCert.empty() || !opt.tlsKey.empty()) {
      if (opt.tlsCert.empty() || opt.tlsKey.empty())
        throw std::invalid_argument("TLS needs both --tls-cert and --tls-key");
      tls = makeTlsContext(opt.tlsCert, opt.tlsKey);
    }
  }

  void accept() {
    acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
      if (ec) {
        if (ec == net::error::operation_aborted || !acceptor.is_open()) return;
        return backOff(ec);
      }
      backoff = std::chrono::milliseconds(0);
      if (conns->full() && !conns->evictIdle()) {
        refuse(std::move(socket));
      } else {
        try {
          if (tls)
            std::make_shared<HttpSession<TlsStream>>(TlsStream(std::move(socket), *tls), ctx)->start();
          else
            std::make_shared<HttpSession<PlainStream>>(PlainStream(std::move(socket)), ctx)->start();
        } catch (const std::exception& e) {
          logEscaped("accepting a connection", &e);
        }
      }
      accept();
    });
  }

  // Out of descriptors (EMFILE / ENFILE) or memory: make room by closing an
  // idle connection and wait before accepting again, instead of spinning.
  void backOff(beast::error_code ec) {
    conns->evictIdle();
    backoff = std::clamp(backoff * 2, std::chrono::milliseconds(10), std::chrono::milliseconds(1000));
    const auto now = std::chrono::steady_clock::now();
    if (now - lastWarning > std::chrono::seconds(10)) {
      std::cerr << "labd: cannot accept connections (" << ec.message() << "); " << conns->count()
                << " are open; retrying in " << backoff.count() << " ms" << std::endl;
      lastWarning = now;
    }
    backoffTimer.expires_after(backoff);
    backoffTimer.async_wait([this](beast::error_code e) {
      if (!e && acceptor.is_open()) accept();
    });
  }

  // Over the cap with nobody idle: a short 503 and the close.
  static void refuse(tcp::socket socket) {
    static const std::string answer = [] {
      const std::string body = errorBody("busy", "labd has too many open connections; retry in a moment");
      return "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nConnection: close\r\n"
             "Retry-After: 1\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
    }();
    beast::error_code ec;
    socket.non_blocking(true, ec);
    socket.send(net::buffer(answer), 0, ec);
    socket.shutdown(tcp::socket::shutdown_both, ec);
    socket.close(ec);
  }

  void beginShutdown() {
    net::post(acceptor.get_executor(), [this] {
      beast::error_code ec;
      acceptor.close(ec);
      backoffTimer.cancel();
    });
    if (shutdownThread.joinable()) return;
    shutdownThread = std::thread([this] {
      // Studies first: their runs under way end, what finished is kept, their clients get "end".
      if (api.services().studies) api.services().studies->shutdown();
      runs.shutdown();
      // Give the sessions a moment to write the final frames.
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      pool.stop();
      ioc.stop();
    });
  }

  Api& api;
  RunManager& runs;
  ServerOptions opt;
  // Before the io_context: the sessions it destroys last still use them.
  std::shared_ptr<ConnectionTracker> conns;
  WorkerPool pool;
  ServerContext ctx;
  net::io_context ioc;
  tcp::acceptor acceptor;
  net::steady_timer backoffTimer;
  std::chrono::milliseconds backoff{0};
  std::chrono::steady_clock::time_point lastWarning{};
  net::signal_set signals;
  std::shared_ptr<ssl::context> tls;  // with --tls-cert/--tls-key: every connection is TLS
  std::thread shutdownThread;
  std::mutex shutdownMutex;
};

HttpServer::HttpServer(Api& api, RunManager& runs, ServerOptions options)
    : impl_(std::make_unique<Impl>(api, runs, std::move(options))) {}

HttpServer::~HttpServer() {
  if (impl_->shutdownThread.joinable()) impl_->shutdownThread.join();
  impl_->pool.stop();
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
  RequestPolicy policy;
  policy.enforce = true;
  policy.bind = impl_->opt.bind;
  policy.port = port();
  policy.allowedHosts = impl_->opt.allowedHosts;
  policy.allowedOrigins = impl_->opt.allowedOrigins;
  impl_->api.setPolicy(std::move(policy));
}

unsigned short HttpServer::port() const { return impl_->acceptor.local_endpoint().port(); }

std::string HttpServer::url() const {
  const auto address = impl_->acceptor.local_endpoint().address();
  const std::string host = address.is_v6() ? "[" + address.to_string() + "]" : address.to_string();
  return std::string(impl_->tls ? "https" : "http") + "://" + host + ":" + std::to_string(port()) + "/";
}

std::size_t HttpServer::maxConnections() const { return impl_->conns->cap(); }

void HttpServer::run() {
  impl_->signals.async_wait([this](beast::error_code ec, int) {
    if (!ec) {
      std::lock_guard lock(impl_->shutdownMutex);
      impl_->beginShutdown();
    }
  });
  impl_->accept();
  // An exception that escapes a handler ends up here: logged, and the thread serves on.
  auto serve = [this] {
    for (;;) {
      try {
        impl_->ioc.run();
        return;
      } catch (const std::exception& e) {
        logEscaped("an I/O handler", &e);
      } catch (...) {
        logEscaped("an I/O handler", nullptr);
      }
    }
  };
  std::vector<std::thread> threads;
  for (int i = 1; i < impl_->opt.threads; ++i) threads.emplace_back(serve);
  serve();
  for (auto& t : threads) t.join();
  if (impl_->shutdownThread.joinable()) impl_->shutdownThread.join();
}

void HttpServer::stop() {
  std::lock_guard lock(impl_->shutdownMutex);
  impl_->beginShutdown();
}

}  // namespace rl::server
