// One WebSocket client of a run stream: the frames the streamer hands over are
// written in order; what the client sends is read only to see pings and the
// close. Subscribing (which may load a stored run) happens on a worker; any
// failure there reaches the client as an error frame, never the process. The
// same code serves WS and WSS (the stream is a template parameter).
#include "sessions.hpp"

#include "robustlab/server/request_policy.hpp"

#include <iostream>

namespace rl::server {

template <class Stream>
WsSession<Stream>::WsSession(Stream&& stream, ServerContext& ctx, StreamTarget target, std::shared_ptr<void> ticket)
    : ws_(std::move(stream)), ctx_(ctx), conns_(ctx.conns), target_(target), ticket_(std::move(ticket)) {
  conns_->addStream();
}

template <class Stream>
WsSession<Stream>::~WsSession() { conns_->removeStream(); }

template <class Stream>
void WsSession<Stream>::start(std::shared_ptr<http::request<http::string_body>> req) {
  auto& sock = beast::get_lowest_layer(ws_).socket();
  beast::error_code ec;
  // A small kernel send queue: a slow reader's lag is then seen by the streamer
  // (pendingBytes) and met with decimation instead of megabytes of backlog.
  if (ctx_.opt.wsSendBuffer > 0)
    sock.set_option(net::socket_base::send_buffer_size(static_cast<int>(ctx_.opt.wsSendBuffer)), ec);
  beast::get_lowest_layer(ws_).expires_never();
  auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
  timeouts.idle_timeout = std::chrono::seconds(60);
  timeouts.keep_alive_pings = true;
  ws_.set_option(timeouts);
  ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
    res.set(http::field::server, kServerName);
    for (const auto& [k, v] : securityHeaders()) res.set(k, v);
  }));
  ws_.read_message_max(4096);
  ws_.async_accept(*req, [self = this->shared_from_this(), req](beast::error_code e) { self->onAccept(e); });
}

template <class Stream>
void WsSession<Stream>::send(std::shared_ptr<const std::string> frame) {
  net::post(ws_.get_executor(), [self = this->shared_from_this(), frame = std::move(frame)]() mutable {
    if (self->gone_) {
      self->written(frame->size());
      return;
    }
    self->queue_.push_back(std::move(frame));
    if (!self->writing_) self->doWrite();
  });
}

template <class Stream>
void WsSession<Stream>::finish() {
  net::post(ws_.get_executor(), [self = this->shared_from_this()] {
    self->finishing_ = true;
    if (!self->writing_ && self->queue_.empty()) self->doClose();
  });
}

template <class Stream>
void WsSession<Stream>::onAccept(beast::error_code ec) {
  if (ec) {
    gone_ = true;
    return;
  }
  // Subscribing may read and load a stored run: on a worker.
  auto self = this->shared_from_this();
  const bool queued = ctx_.pool.submit([self] {
    bool ok = false;
    std::string error;
    try {
      ok = self->ctx_.api.subscribe(self->target_, self);
    } catch (const std::exception& e) {
      error = e.what();
      if (error.empty()) error = "unknown error";
    }
    net::post(self->ws_.get_executor(), [self, ok, error] { self->subscribed(ok, error); });
  });
  if (!queued) failStream("labd is busy; reconnect in a moment", "busy");
}

template <class Stream>
void WsSession<Stream>::subscribed(bool ok, std::string error) {
  if (!error.empty()) {
    // A damaged database, the memory budget…: the client is told, labd goes on.
    std::cerr << "labd: stream of " << target_.describe() << " failed: " << error << std::endl;
    return failStream(error, error.find("memory") != std::string::npos ? "busy" : "internal");
  }
  if (!ok) return failStream("there is no " + target_.describe(), "not_found");
  doRead();
}

template <class Stream>
void WsSession<Stream>::failStream(const std::string& detail, const std::string& code) {
  gone_ = true;
  auto frame = std::make_shared<std::string>(
      nlohmann::json{{"type", "error"}, {"error", code}, {"detail", detail}}.dump(
          -1, ' ', false, nlohmann::json::error_handler_t::replace));
  ws_.text(true);
  ws_.async_write(net::buffer(*frame), [self = this->shared_from_this(), frame](beast::error_code, std::size_t) {
    self->ws_.async_close(websocket::close_reason(websocket::close_code::internal_error, "error"),
                          [self](beast::error_code) {});
  });
}

template <class Stream>
void WsSession<Stream>::doRead() {
  ws_.async_read(buffer_, [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
    if (ec) {
      self->gone_ = true;
      return;
    }
    self->buffer_.consume(self->buffer_.size());
    self->doRead();
  });
}

template <class Stream>
void WsSession<Stream>::doWrite() {
  writing_ = true;
  ws_.text(true);
  const auto started = std::chrono::steady_clock::now();
  ws_.async_write(net::buffer(*queue_.front()), [self = this->shared_from_this(), started](beast::error_code ec, std::size_t n) {
    const std::size_t size = self->queue_.front()->size();
    self->queue_.pop_front();
    self->written(size);
    if (!ec) self->measured(n, std::chrono::steady_clock::now() - started);
    if (ec) {
      self->gone_ = true;
      for (const auto& f : self->queue_) self->written(f->size());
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

template <class Stream>
void WsSession<Stream>::doClose() {
  if (closing_) return;
  closing_ = true;
  ws_.async_close(websocket::close_code::normal, [self = this->shared_from_this()](beast::error_code) { self->gone_ = true; });
}

template class WsSession<PlainStream>;
template class WsSession<TlsStream>;

}  // namespace rl::server
