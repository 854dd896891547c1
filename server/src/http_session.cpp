// One HTTP connection: read a request, hand it to a worker (or answer at once
// when its route is cheap), write the answer — whole or piece by piece —,
// repeat while keep-alive. WebSocket upgrades are checked (Host, Origin, the
// run) and handed to a WsSession.
#include "sessions.hpp"

#include "robustlab/server/request_policy.hpp"

#include <algorithm>
#include <cctype>
#include <iostream>

namespace rl::server {

std::string errorBody(const std::string& code, const std::string& detail) {
  return nlohmann::json{{"error", code}, {"detail", detail}}.dump(-1, ' ', false,
                                                                  nlohmann::json::error_handler_t::replace);
}

void logEscaped(const char* where, const std::exception* e) {
  std::cerr << "labd: internal error in " << where << ": " << (e ? e->what() : "unknown exception")
            << " (the connection was closed; labd goes on)" << std::endl;
}

Request toRequest(const http::request<http::string_body>& req, const tcp::socket& socket) {
  Request r;
  r.method = std::string(req.method_string());
  r.target = std::string(req.target());
  r.body = req.body();
  for (const auto& field : req) {
    std::string name(field.name_string());
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char ch) { return std::tolower(ch); });
    r.headers[name] = std::string(field.value());
  }
  beast::error_code ec;
  const auto peer = socket.remote_endpoint(ec);
  if (!ec) r.remote = peer.address().to_string();
  if (req.method() == http::verb::head) r.method = "GET";
  return r;
}

http::response<http::string_body> toBeast(Response r, unsigned version, bool keepAlive) {
  http::response<http::string_body> res{static_cast<http::status>(r.status), version};
  res.set(http::field::server, kServerName);
  for (const auto& [k, v] : securityHeaders()) res.set(k, v);
  if (!r.contentType.empty()) res.set(http::field::content_type, r.contentType);
  for (auto& [k, v] : r.headers) res.set(k, v);
  res.keep_alive(keepAlive);
  res.body() = std::move(r.body);
  res.prepare_payload();
  return res;
}

HttpSession::HttpSession(tcp::socket&& socket, ServerContext& ctx)
    : stream_(std::move(socket)), ctx_(ctx), conns_(ctx.conns) {}

HttpSession::~HttpSession() {
  if (registered_) conns_->removeHttp(tracked_);
}

void HttpSession::start() {
  tracked_ = conns_->addHttp(shared_from_this());
  registered_ = true;
  net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::doRead, shared_from_this()));
}

void HttpSession::closeIfIdle() {
  net::post(stream_.get_executor(), [self = shared_from_this()] {
    if (self->idle_) self->doClose();
  });
}

void HttpSession::doRead() {
  parser_.emplace();
  parser_->header_limit(static_cast<std::uint32_t>(ctx_.opt.headerLimit));
  parser_->body_limit(ctx_.opt.bodyLimit);
  stream_.expires_after(ctx_.opt.idleTimeout);
  idle_ = true;
  http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::onRead, shared_from_this()));
}

void HttpSession::onRead(beast::error_code ec, std::size_t) {
  idle_ = false;
  try {
    handleRead(ec);
  } catch (const std::exception& e) {
    logEscaped("an HTTP session", &e);
    answerInternal();
  } catch (...) {
    logEscaped("an HTTP session", nullptr);
    answerInternal();
  }
}

void HttpSession::answerInternal() {
  if (!stream_.socket().is_open()) return;
  try {
    sendError(500, "internal", "internal error; labd logged it and goes on");
  } catch (...) {
    doClose();
  }
}

void HttpSession::handleRead(beast::error_code ec) {
  if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == net::error::connection_reset ||
      ec == net::error::eof || ec == net::error::operation_aborted || ec == net::error::bad_descriptor)
    return doClose();
  if (ec == http::error::body_limit)
    return sendError(413, "too_large",
                     "the request body is over the limit of " + std::to_string(ctx_.opt.bodyLimit) + " bytes");
  if (ec == http::error::header_limit)
    return sendError(431, "too_large",
                     "the request header is over the limit of " + std::to_string(ctx_.opt.headerLimit) + " bytes");
  if (ec) {
    if (ec == http::error::partial_message && buffer_.size() == 0 && !parser_->got_some()) return doClose();
    return sendError(400, "bad_request", "malformed HTTP request: " + ec.message());
  }
  auto req = std::make_shared<http::request<http::string_body>>(parser_->release());
  Request r = toRequest(*req, stream_.socket());
  if (websocket::is_upgrade(*req)) return upgrade(std::move(req), std::move(r));
  dispatch(std::move(r), req->version(), req->keep_alive(), req->method() == http::verb::head);
}

void HttpSession::dispatch(Request r, unsigned version, bool keepAlive, bool head) {
  if (ctx_.api.answersInline(r)) return respond(ctx_.api.handle(r), version, keepAlive, head);
  auto self = shared_from_this();
  const bool queued = ctx_.pool.submit([self, r = std::move(r), version, keepAlive, head]() {
    Response res = self->ctx_.api.handle(r);
    net::post(self->stream_.get_executor(), [self, res = std::move(res), version, keepAlive, head]() mutable {
      try {
        self->respond(std::move(res), version, keepAlive, head);
      } catch (const std::exception& e) {
        logEscaped("an HTTP answer", &e);
        self->doClose();
      }
    });
  });
  if (!queued)
    sendError(503, "busy",
              "labd is busy: " + std::to_string(ctx_.pool.queueLimit()) +
                  " requests are waiting for a worker (the limit); retry in a moment",
              keepAlive, version);
}

void HttpSession::upgrade(std::shared_ptr<http::request<http::string_body>> req, Request r) {
  if (auto refused = checkUpgrade(r, ctx_.api.policy())) return respond(std::move(*refused), req->version(), false, false);
  // Whether the run exists reads the database: on a worker.
  auto self = shared_from_this();
  const bool queued = ctx_.pool.submit([self, req, target = r.target]() {
    std::optional<long long> id;
    std::string error;
    try {
      id = self->ctx_.api.streamTarget(target);
    } catch (const std::exception& e) {
      error = e.what();
    }
    net::post(self->stream_.get_executor(), [self, req, id, error, target]() {
      try {
        if (!error.empty()) {
          std::cerr << "labd: stream " << target << " failed: " << error << std::endl;
          return self->sendError(500, "internal", "the run could not be read: " + error);
        }
        if (!id)
          return self->sendError(404, "not_found",
                                 "no such stream " + target + "; use /ws/runs/{id} of an existing run");
        self->stream_.expires_never();
        std::make_shared<WsSession>(self->stream_.release_socket(), self->ctx_, *id)->start(req);
      } catch (const std::exception& e) {
        logEscaped("a WebSocket upgrade", &e);
        self->doClose();
      }
    });
  });
  if (!queued) sendError(503, "busy", "labd is busy; retry in a moment");
}

void HttpSession::respond(Response res, unsigned version, bool keepAlive, bool head) {
  if (res.stream && !head) return startStream(std::move(res), version, keepAlive);
  res.stream = nullptr;
  auto msg = toBeast(std::move(res), version, keepAlive);
  if (head) {
    http::response<http::empty_body> h{msg.result(), msg.version()};
    for (const auto& f : msg) h.set(f.name_string(), f.value());
    h.keep_alive(msg.keep_alive());
    auto sp = std::make_shared<http::response<http::empty_body>>(std::move(h));
    stream_.expires_after(ctx_.opt.idleTimeout);
    http::async_write(stream_, *sp, [self = shared_from_this(), sp](beast::error_code e, std::size_t) {
      if (e || !sp->keep_alive()) return self->doClose();
      self->doRead();
    });
    return;
  }
  write(std::move(msg));
}

void HttpSession::startStream(Response res, unsigned version, bool keepAlive) {
  auto gen = std::make_shared<std::function<std::optional<std::string>()>>(std::move(res.stream));
  auto hdr = std::make_shared<http::response<http::empty_body>>(static_cast<http::status>(res.status), version);
  hdr->set(http::field::server, kServerName);
  for (const auto& [k, v] : securityHeaders()) hdr->set(k, v);
  if (!res.contentType.empty()) hdr->set(http::field::content_type, res.contentType);
  for (auto& [k, v] : res.headers) hdr->set(k, v);
  hdr->keep_alive(keepAlive);
  hdr->chunked(true);
  auto sr = std::make_shared<http::response_serializer<http::empty_body>>(*hdr);
  stream_.expires_after(ctx_.opt.idleTimeout);
  http::async_write_header(stream_, *sr, [self = shared_from_this(), hdr, sr, gen, keepAlive](beast::error_code ec, std::size_t) {
    if (ec) return self->doClose();
    self->nextPiece(gen, keepAlive);
  });
}

// The next piece is made on a worker; one piece in flight per stream, so a
// slow reader holds no worker and no more than one piece of memory.
void HttpSession::nextPiece(std::shared_ptr<std::function<std::optional<std::string>()>> gen, bool keepAlive) {
  auto self = shared_from_this();
  ctx_.pool.submit(
      [self, gen, keepAlive]() {
        std::optional<std::string> piece;
        bool failed = false;
        try {
          do {
            piece = (*gen)();
          } while (piece && piece->empty());
        } catch (const std::exception& e) {
          std::cerr << "labd: a streamed answer failed: " << e.what() << std::endl;
          failed = true;
        }
        net::post(self->stream_.get_executor(), [self, gen, keepAlive, piece = std::move(piece), failed]() mutable {
          self->writePiece(gen, keepAlive, std::move(piece), failed);
        });
      },
      true);
}

void HttpSession::writePiece(std::shared_ptr<std::function<std::optional<std::string>()>> gen, bool keepAlive,
                             std::optional<std::string> piece, bool failed) {
  // A failure cuts the transfer (no last chunk): the client sees it as incomplete.
  if (failed) return doClose();
  stream_.expires_after(ctx_.opt.idleTimeout);
  if (!piece) {
    auto last = std::make_shared<http::chunk_last<http::chunk_crlf>>();
    net::async_write(stream_, *last, [self = shared_from_this(), last, keepAlive](beast::error_code ec, std::size_t) {
      if (ec || !keepAlive) return self->doClose();
      self->doRead();
    });
    return;
  }
  auto buf = std::make_shared<std::string>(std::move(*piece));
  auto chunk = std::make_shared<http::chunk_body<net::const_buffer>>(http::make_chunk(net::const_buffer(buf->data(), buf->size())));
  net::async_write(stream_, *chunk, [self = shared_from_this(), buf, chunk, gen, keepAlive](beast::error_code ec, std::size_t) {
    if (ec) return self->doClose();
    self->nextPiece(gen, keepAlive);
  });
}

void HttpSession::sendError(int status, const std::string& code, const std::string& detail, bool keepAlive,
                            unsigned version) {
  Response r;
  r.status = status;
  r.body = errorBody(code, detail);
  if (status == 503) r.headers.emplace_back("Retry-After", "1");
  write(toBeast(std::move(r), version, keepAlive));
}

void HttpSession::write(http::response<http::string_body> msg) {
  auto sp = std::make_shared<http::response<http::string_body>>(std::move(msg));
  stream_.expires_after(ctx_.opt.idleTimeout);
  http::async_write(stream_, *sp, [self = shared_from_this(), sp](beast::error_code ec, std::size_t) {
    if (ec || !sp->keep_alive()) return self->doClose();
    self->doRead();
  });
}

void HttpSession::doClose() {
  idle_ = false;
  beast::error_code ec;
  stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
  stream_.socket().close(ec);
}

}  // namespace rl::server
