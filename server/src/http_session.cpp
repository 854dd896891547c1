// One HTTP connection: (over TLS, the handshake first) read a request, hand it
// to a worker (or answer at once when its route is cheap), write the answer —
// whole or piece by piece —, repeat while keep-alive. WebSocket upgrades are
// checked (Host, Origin; then on a worker the run and the same guard as
// GET /ws/runs/{id}) and handed to a WsSession on the same stream.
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

Request toRequest(const http::request<http::string_body>& req, const tcp::socket& socket, bool tls) {
  Request r;
  r.tls = tls;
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

template <class Stream>
HttpSession<Stream>::HttpSession(Stream&& stream, ServerContext& ctx)
    : stream_(std::move(stream)), ctx_(ctx), conns_(ctx.conns) {}

template <class Stream>
HttpSession<Stream>::~HttpSession() {
  if (registered_) conns_->removeHttp(tracked_);
}

template <class Stream>
void HttpSession<Stream>::start() {
  tracked_ = conns_->addHttp(this->shared_from_this());
  registered_ = true;
  net::dispatch(stream_.get_executor(), [self = this->shared_from_this()] {
    if constexpr (isTls<Stream>) {
      // A client that connects and says nothing holds no slot for long.
      beast::get_lowest_layer(self->stream_).expires_after(std::min<std::chrono::seconds>(self->ctx_.opt.idleTimeout, std::chrono::seconds(10)));
      self->stream_.async_handshake(ssl::stream_base::server,
                                    beast::bind_front_handler(&HttpSession<Stream>::onHandshake, self));
    } else {
      self->doRead();
    }
  });
}

template <class Stream>
void HttpSession<Stream>::onHandshake(beast::error_code ec) {
  if (ec) return closeSocket();  // not TLS, or a failed handshake: nothing to answer
  doRead();
}

template <class Stream>
void HttpSession<Stream>::closeIfIdle() {
  // Not idle once upgraded: the stream then belongs to the WebSocket session.
  if (!idle_) return;
  net::post(stream_.get_executor(), [self = this->shared_from_this()] {
    if (self->idle_) self->doClose();
  });
}

template <class Stream>
void HttpSession<Stream>::doRead() {
  parser_.emplace();
  parser_->header_limit(static_cast<std::uint32_t>(ctx_.opt.headerLimit));
  parser_->body_limit(ctx_.opt.bodyLimit);
  beast::get_lowest_layer(stream_).expires_after(ctx_.opt.idleTimeout);
  idle_ = true;
  http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession<Stream>::onRead, this->shared_from_this()));
}

template <class Stream>
void HttpSession<Stream>::onRead(beast::error_code ec, std::size_t) {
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

template <class Stream>
void HttpSession<Stream>::answerInternal() {
  if (!socket().is_open()) return;
  try {
    sendError(500, "internal", "internal error; labd logged it and goes on");
  } catch (...) {
    doClose();
  }
}

template <class Stream>
void HttpSession<Stream>::handleRead(beast::error_code ec) {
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
  Request r = toRequest(*req, socket(), isTls<Stream>);
  if (websocket::is_upgrade(*req)) return upgrade(std::move(req), std::move(r));
  dispatch(std::move(r), req->version(), req->keep_alive(), req->method() == http::verb::head);
}

template <class Stream>
void HttpSession<Stream>::dispatch(Request r, unsigned version, bool keepAlive, bool head) {
  if (ctx_.api.answersInline(r)) return respond(ctx_.api.handle(r), version, keepAlive, head);
  auto self = this->shared_from_this();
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

template <class Stream>
void HttpSession<Stream>::upgrade(std::shared_ptr<http::request<http::string_body>> req, Request r) {
  if (auto refused = checkUpgrade(r, ctx_.api.policy())) return respond(std::move(*refused), req->version(), false, false);
  // Whether the run exists and whether the asker may watch it (the same cookie
  // or token and the same guard as GET /ws/runs/{id}) read the database: on a worker.
  auto self = this->shared_from_this();
  const bool queued = ctx_.pool.submit([self, req, r = std::move(r)]() {
    auto grant = std::make_shared<Api::StreamGrant>(self->ctx_.api.authorizeStream(r));
    net::post(self->stream_.get_executor(), [self, req, grant]() {
      try {
        if (grant->refused) return self->respond(std::move(*grant->refused), req->version(), false, false);
        beast::get_lowest_layer(self->stream_).expires_never();
        self->idle_ = false;
        std::shared_ptr<WsSession<Stream>> ws;
        if constexpr (isTls<Stream>)
          ws = std::make_shared<WsSession<Stream>>(std::move(self->stream_), self->ctx_, grant->target,
                                                   std::move(grant->ticket));
        else
          ws = std::make_shared<WsSession<Stream>>(PlainStream(self->stream_.release_socket()), self->ctx_,
                                                   grant->target, std::move(grant->ticket));
        self->upgraded_ = true;
        ws->start(req);
      } catch (const std::exception& e) {
        logEscaped("a WebSocket upgrade", &e);
        if (!self->upgraded_) self->doClose();
      }
    });
  });
  if (!queued) sendError(503, "busy", "labd is busy; retry in a moment");
}

template <class Stream>
void HttpSession<Stream>::respond(Response res, unsigned version, bool keepAlive, bool head) {
  if (res.stream && !head) return startStream(std::move(res), version, keepAlive);
  res.stream = nullptr;
  auto msg = toBeast(std::move(res), version, keepAlive);
  if (head) {
    http::response<http::empty_body> h{msg.result(), msg.version()};
    for (const auto& f : msg) h.set(f.name_string(), f.value());
    h.keep_alive(msg.keep_alive());
    auto sp = std::make_shared<http::response<http::empty_body>>(std::move(h));
    beast::get_lowest_layer(stream_).expires_after(ctx_.opt.idleTimeout);
    http::async_write(stream_, *sp, [self = this->shared_from_this(), sp](beast::error_code e, std::size_t) {
      if (e || !sp->keep_alive()) return self->doClose();
      self->doRead();
    });
    return;
  }
  write(std::move(msg));
}

template <class Stream>
void HttpSession<Stream>::startStream(Response res, unsigned version, bool keepAlive) {
  auto gen = std::make_shared<std::function<std::optional<std::string>()>>(std::move(res.stream));
  auto hdr = std::make_shared<http::response<http::empty_body>>(static_cast<http::status>(res.status), version);
  hdr->set(http::field::server, kServerName);
  for (const auto& [k, v] : securityHeaders()) hdr->set(k, v);
  if (!res.contentType.empty()) hdr->set(http::field::content_type, res.contentType);
  for (auto& [k, v] : res.headers) hdr->set(k, v);
  hdr->keep_alive(keepAlive);
  hdr->chunked(true);
  auto sr = std::make_shared<http::response_serializer<http::empty_body>>(*hdr);
  beast::get_lowest_layer(stream_).expires_after(ctx_.opt.idleTimeout);
  http::async_write_header(stream_, *sr, [self = this->shared_from_this(), hdr, sr, gen, keepAlive](beast::error_code ec, std::size_t) {
    if (ec) return self->doClose();
    self->nextPiece(gen, keepAlive);
  });
}

// The next piece is made on a worker; one piece in flight per stream, so a
// slow reader holds no worker and no more than one piece of memory.
template <class Stream>
void HttpSession<Stream>::nextPiece(std::shared_ptr<std::function<std::optional<std::string>()>> gen, bool keepAlive) {
  auto self = this->shared_from_this();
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

template <class Stream>
void HttpSession<Stream>::writePiece(std::shared_ptr<std::function<std::optional<std::string>()>> gen, bool keepAlive,
                             std::optional<std::string> piece, bool failed) {
  // A failure cuts the transfer (no last chunk): the client sees it as incomplete.
  if (failed) return doClose();
  beast::get_lowest_layer(stream_).expires_after(ctx_.opt.idleTimeout);
  if (!piece) {
    auto last = std::make_shared<http::chunk_last<http::chunk_crlf>>();
    net::async_write(stream_, *last, [self = this->shared_from_this(), last, keepAlive](beast::error_code ec, std::size_t) {
      if (ec || !keepAlive) return self->doClose();
      self->doRead();
    });
    return;
  }
  auto buf = std::make_shared<std::string>(std::move(*piece));
  auto chunk = std::make_shared<http::chunk_body<net::const_buffer>>(http::make_chunk(net::const_buffer(buf->data(), buf->size())));
  net::async_write(stream_, *chunk, [self = this->shared_from_this(), buf, chunk, gen, keepAlive](beast::error_code ec, std::size_t) {
    if (ec) return self->doClose();
    self->nextPiece(gen, keepAlive);
  });
}

template <class Stream>
void HttpSession<Stream>::sendError(int status, const std::string& code, const std::string& detail, bool keepAlive,
                            unsigned version) {
  Response r;
  r.status = status;
  r.body = errorBody(code, detail);
  if (status == 503) r.headers.emplace_back("Retry-After", "1");
  write(toBeast(std::move(r), version, keepAlive));
}

template <class Stream>
void HttpSession<Stream>::write(http::response<http::string_body> msg) {
  auto sp = std::make_shared<http::response<http::string_body>>(std::move(msg));
  beast::get_lowest_layer(stream_).expires_after(ctx_.opt.idleTimeout);
  http::async_write(stream_, *sp, [self = this->shared_from_this(), sp](beast::error_code ec, std::size_t) {
    if (ec || !sp->keep_alive()) return self->doClose();
    self->doRead();
  });
}

template <class Stream>
void HttpSession<Stream>::doClose() {
  idle_ = false;
  if constexpr (isTls<Stream>) {
    if (shuttingDown_ || !socket().is_open()) return closeSocket();
    shuttingDown_ = true;
    beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(5));
    stream_.async_shutdown([self = this->shared_from_this()](beast::error_code) { self->closeSocket(); });
  } else {
    closeSocket();
  }
}

template <class Stream>
void HttpSession<Stream>::closeSocket() {
  idle_ = false;
  beast::error_code ec;
  socket().shutdown(tcp::socket::shutdown_send, ec);
  socket().close(ec);
}

template class HttpSession<PlainStream>;
template class HttpSession<TlsStream>;

}  // namespace rl::server
