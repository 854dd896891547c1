#include "robustlab/hardware/bus.hpp"

#include <algorithm>
#include <array>

namespace rl::hw {

const char* toString(BusStatus s) {
  switch (s) {
    case BusStatus::ok: return "ok";
    case BusStatus::timeout: return "timeout";
    case BusStatus::checksum_error: return "checksum_error";
    case BusStatus::bad_reply: return "bad_reply";
    case BusStatus::io_error: return "io_error";
    case BusStatus::invalid_argument: return "invalid_argument";
  }
  return "?";
}

std::vector<double> standardScanBauds() {
  std::vector<double> out;
  for (int v : {1, 3, 4, 7, 9, 16, 34, 103, 207}) out.push_back(units::baudFromValue(static_cast<std::uint8_t>(v)));
  return out;
}

std::chrono::microseconds defaultSpinWait(double bps) noexcept {
  return bps >= 500'000 ? std::chrono::microseconds(60) : std::chrono::microseconds(0);
}

Bus::Bus(ByteStream& stream, BusConfig config) : stream_(stream), config_(config) {}

bool Bus::replyExpected(std::uint8_t id, proto::Instruction inst) const noexcept {
  if (id == proto::kBroadcastId) return false;
  if (inst == proto::Instruction::ping) return true;
  if (config_.statusReturnLevel >= 2) return true;
  return config_.statusReturnLevel == 1 && inst == proto::Instruction::read;
}

double Bus::transactionTime(std::size_t requestBytes, std::size_t replyBytes) const noexcept {
  const double bps = stream_.baud() > 0 ? stream_.baud() : 57'600.0;
  const double wire = 10.0 * static_cast<double>(requestBytes + replyBytes) / bps;
  const double rd = scanMargin_.count() >= 0 ? scanReturnDelay_ : config_.returnDelay;
  return wire + rd + std::chrono::duration<double>(config_.usbLatency).count();
}

std::chrono::microseconds Bus::timeoutFor(std::size_t requestBytes, std::size_t replyBytes) const noexcept {
  if (scanMargin_.count() < 0 && config_.replyTimeout.count() > 0) return config_.replyTimeout;
  const double t = transactionTime(requestBytes, replyBytes);
  const auto margin = scanMargin_.count() >= 0 ? scanMargin_ : config_.latencyMargin;
  return std::chrono::microseconds(static_cast<long long>(t * 1e6)) + margin;
}

void Bus::waitOutLateReplies(std::uint8_t id) noexcept {
  const auto until = quarantine_[id];
  if (until == Clock::time_point{}) return;
  quarantine_[id] = Clock::time_point{};
  std::array<std::uint8_t, 256> junk{};
  for (;;) {
    const auto left = std::chrono::ceil<std::chrono::microseconds>(until - stream_.now());
    if (left.count() <= 0) break;
    const long r = stream_.read(junk, left);
    if (r < 0) break;
    if (r > 0) ++stats_.lateReplies;
  }
  stream_.discardInput();
}

// Drops the echo of our own request from the first bytes received; returns
// how many bytes of rx[0, r) remain (moved to the front).
long Bus::skipEcho(const proto::Frame& request, std::size_t& echoLeft, std::span<std::uint8_t> rx, long r) noexcept {
  if (echoLeft == 0 || r <= 0) return r;
  const std::size_t offset = request.size - echoLeft;
  std::size_t k = 0;
  while (k < static_cast<std::size_t>(r) && echoLeft > 0 && rx[k] == request.bytes[offset + k]) {
    ++k;
    --echoLeft;
  }
  if (echoLeft > 0 && k < static_cast<std::size_t>(r)) echoLeft = 0;  // not our bytes after all: parse the rest
  stats_.echoBytes += k;
  for (std::size_t i = k; i < static_cast<std::size_t>(r); ++i) rx[i - k] = rx[i];
  return r - static_cast<long>(k);
}

Reply Bus::transact(const proto::Frame& request, std::uint8_t id, bool expectReply,
                    std::size_t replyParams, std::span<std::uint8_t> out) noexcept {
  ++stats_.transactions;
  BusStatus lastFailure = BusStatus::timeout;
  const int attempts = 1 + (config_.retries < 0 ? 0 : config_.retries);
  std::array<std::uint8_t, 512> rx{};
  if (expectReply) waitOutLateReplies(id);
  const auto lateWindow = config_.lateWindow.count() > 0 ? config_.lateWindow
                                                         : 2 * config_.usbLatency + config_.latencyMargin;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    ++stats_.attempts;
    if (attempt > 0) ++stats_.retries;
    // Stale bytes (late replies, noise) must not be taken for this reply.
    stream_.discardInput();
    parser_.clear();
    const long w = stream_.write(request.view());
    if (w < 0 || static_cast<std::size_t>(w) != request.size) {
      ++stats_.ioErrors;
      lastFailure = BusStatus::io_error;
      continue;
    }
    const auto sent = stream_.now();
    const double bps = stream_.baud() > 0 ? stream_.baud() : 57'600.0;
    // Bytes of earlier writes without a reply may still be on the wire.
    const auto backlog = wireFree_ > sent ? wireFree_ - sent : Clock::duration::zero();
    const auto ownWire =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(10.0 * static_cast<double>(request.size) / bps));
    std::size_t echoLeft = config_.echo ? request.size : 0;
    if (!expectReply) {
      wireFree_ = sent + backlog + ownWire;
      // An echoing adapter: take our bytes back now, or they would land in the next reply.
      while (echoLeft > 0) {
        const auto left = std::chrono::duration_cast<std::chrono::microseconds>(
            wireFree_ + std::chrono::duration_cast<Clock::duration>(config_.usbLatency + config_.latencyMargin) - stream_.now());
        if (left.count() <= 0) break;
        const long r = stream_.read({rx.data(), echoLeft}, left);
        if (r <= 0) break;
        skipEcho(request, echoLeft, rx, r);
      }
      return {BusStatus::ok, 0};
    }

    const auto deadline = sent + backlog + timeoutFor(request.size, replyParams + 6) +
                          (config_.echo ? ownWire : Clock::duration::zero());
    // Low latency: asleep until shortly before the reply should be complete, then watching the line.
    const bool spin = config_.spinWait.count() > 0 && scanMargin_.count() < 0;
    const auto expectedEnd =
        sent + backlog + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(transactionTime(request.size, replyParams + 6)));
    const auto spinEnd = expectedEnd + 4 * config_.spinWait;
    if (spin) stream_.sleepUntil(expectedEnd - config_.spinWait);
    bool corrupted = false;
    bool done = false;
    Reply result{BusStatus::timeout, 0};
    while (!done) {
      const auto now = stream_.now();
      const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - now);
      const bool expired = left.count() <= 0;
      if (!expired) {
        long r = spin && now < spinEnd
                     ? stream_.readBusy(rx, std::min(left, std::chrono::ceil<std::chrono::microseconds>(spinEnd - now)))
                     : stream_.read(rx, left);
        if (r < 0) {
          ++stats_.ioErrors;
          result.status = BusStatus::io_error;
          break;
        }
        r = skipEcho(request, echoLeft, rx, r);
        std::size_t off = 0;
        while (off < static_cast<std::size_t>(r)) {
          off += parser_.push({rx.data() + off, static_cast<std::size_t>(r) - off});
          // Drain events so the buffer has room.
          for (;;) {
            const auto ev = parser_.next();
            if (ev == proto::ParseEvent::none) break;
            if (ev == proto::ParseEvent::checksum_error) {
              ++stats_.checksumErrors;
              corrupted = true;
              continue;
            }
            const auto& p = parser_.packet();
            if (p.id != id || p.paramCount != replyParams) {
              ++stats_.badReplies;
              result.status = BusStatus::bad_reply;
              continue;
            }
            if (corrupted) continue;  // never act on anything from a corrupted exchange
            for (std::size_t i = 0; i < replyParams && i < out.size(); ++i) out[i] = p.params[i];
            result = {BusStatus::ok, p.code};
            done = true;
            break;
          }
          if (done) break;
        }
        if (corrupted) break;
        continue;
      }
      // Timed out: a false header claiming a long frame may hide the reply.
      for (;;) {
        const auto ev = parser_.next(true);
        if (ev == proto::ParseEvent::none) break;
        if (ev == proto::ParseEvent::checksum_error) {
          ++stats_.checksumErrors;
          corrupted = true;
          break;
        }
        const auto& p = parser_.packet();
        if (p.id == id && p.paramCount == replyParams && !corrupted) {
          for (std::size_t i = 0; i < replyParams && i < out.size(); ++i) out[i] = p.params[i];
          result = {BusStatus::ok, p.code};
          done = true;
          break;
        }
        ++stats_.badReplies;
        result.status = BusStatus::bad_reply;
      }
      break;
    }
    const auto g = parser_.garbageBytes();
    stats_.garbageBytes += g - garbageSeen_;
    garbageSeen_ = g;
    if (done) {
      if (result.error) ++stats_.servoErrors;
      return result;
    }
    if (corrupted) {
      lastFailure = BusStatus::checksum_error;
    } else if (result.status == BusStatus::io_error) {
      lastFailure = BusStatus::io_error;
    } else if (result.status == BusStatus::bad_reply) {
      lastFailure = BusStatus::bad_reply;
    } else {
      ++stats_.timeouts;
      lastFailure = BusStatus::timeout;
      // Its answer may still come: do not let it pass for the next one.
      if (scanMargin_.count() < 0) {
        quarantine_[id] = stream_.now() + std::chrono::duration_cast<Clock::duration>(lateWindow);
        waitOutLateReplies(id);
      }
    }
    if (lastFailure == BusStatus::io_error) break;  // the device is gone: retrying cannot help
  }
  ++stats_.failures;
  return {lastFailure, 0};
}

bool Bus::detectEcho(std::uint8_t probeId) noexcept {
  proto::Frame f;
  if (!proto::encodePing(probeId, f)) return config_.echo;
  stream_.discardInput();
  if (stream_.write(f.view()) != static_cast<long>(f.size)) return config_.echo;
  std::array<std::uint8_t, 64> rx{};
  std::size_t got = 0;
  const auto deadline = stream_.now() + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(transactionTime(f.size, 6)) +
                                            config_.latencyMargin);
  while (got < f.size) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - stream_.now());
    if (left.count() <= 0) break;
    const long r = stream_.read({rx.data() + got, rx.size() - got}, left);
    if (r <= 0) break;
    got += static_cast<std::size_t>(r);
  }
  bool echo = got >= f.size;
  for (std::size_t i = 0; echo && i < f.size; ++i) echo = rx[i] == f.bytes[i];
  config_.echo = echo;
  // A servo with the probe ID may answer after the echo: let it, then drop it.
  const auto settle = stream_.now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(transactionTime(f.size, 6)));
  for (;;) {
    const auto left = std::chrono::ceil<std::chrono::microseconds>(settle - stream_.now());
    if (left.count() <= 0) break;
    if (stream_.read(rx, left) < 0) break;
  }
  stream_.discardInput();
  return echo;
}

Reply Bus::ping(std::uint8_t id) noexcept {
  if (id > proto::kMaxId || !proto::encodePing(id, frame_)) return {BusStatus::invalid_argument, 0};
  return transact(frame_, id, true, 0, {});
}

Reply Bus::read(std::uint8_t id, std::uint8_t address, std::span<std::uint8_t> out) noexcept {
  if (id > proto::kMaxId || out.empty() || out.size() > proto::kMaxParams)
    return {BusStatus::invalid_argument, 0};
  if (!proto::encodeRead(id, address, static_cast<std::uint8_t>(out.size()), frame_))
    return {BusStatus::invalid_argument, 0};
  return transact(frame_, id, replyExpected(id, proto::Instruction::read), out.size(), out);
}

Reply Bus::read8(std::uint8_t id, std::uint8_t address, std::uint8_t& value) noexcept {
  std::uint8_t b[1];
  const Reply r = read(id, address, b);
  if (r.ok()) value = b[0];
  return r;
}

Reply Bus::read16(std::uint8_t id, std::uint8_t address, std::uint16_t& value) noexcept {
  std::uint8_t b[2];
  const Reply r = read(id, address, b);
  if (r.ok()) value = static_cast<std::uint16_t>(b[0] | (b[1] << 8));
  return r;
}

Reply Bus::write(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data) noexcept {
  if (data.empty() || !proto::encodeWrite(id, address, data, frame_))
    return {BusStatus::invalid_argument, 0};
  return transact(frame_, id, replyExpected(id, proto::Instruction::write), 0, {});
}

Reply Bus::write8(std::uint8_t id, std::uint8_t address, std::uint8_t value) noexcept {
  const std::uint8_t b[1] = {value};
  return write(id, address, b);
}

Reply Bus::write16(std::uint8_t id, std::uint8_t address, std::uint16_t value) noexcept {
  const std::uint8_t b[2] = {static_cast<std::uint8_t>(value & 0xFF),
                             static_cast<std::uint8_t>(value >> 8)};
  return write(id, address, b);
}

Reply Bus::regWrite(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data) noexcept {
  if (data.empty() || !proto::encodeRegWrite(id, address, data, frame_))
    return {BusStatus::invalid_argument, 0};
  return transact(frame_, id, replyExpected(id, proto::Instruction::reg_write), 0, {});
}

Reply Bus::action(std::uint8_t id) noexcept {
  if (!proto::encodeAction(id, frame_)) return {BusStatus::invalid_argument, 0};
  return transact(frame_, id, replyExpected(id, proto::Instruction::action), 0, {});
}

Reply Bus::reset(std::uint8_t id) noexcept {
  if (!proto::encodeReset(id, frame_)) return {BusStatus::invalid_argument, 0};
  return transact(frame_, id, replyExpected(id, proto::Instruction::reset), 0, {});
}

Reply Bus::syncWrite(std::uint8_t address, std::uint8_t lengthPerServo,
                     std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data) noexcept {
  if (!proto::encodeSyncWrite(address, lengthPerServo, ids, data, frame_))
    return {BusStatus::invalid_argument, 0};
  return transact(frame_, proto::kBroadcastId, false, 0, {});
}

std::vector<ScanEntry> Bus::scan(const std::vector<double>& bauds, std::uint8_t first,
                                 std::uint8_t last, std::chrono::microseconds margin) {
  std::vector<ScanEntry> found;
  const double original = stream_.baud();
  const int savedRetries = config_.retries;
  config_.retries = 1;  // one retry: a single lost reply must not hide a servo
  // Timeouts scaled to each rate, for any return delay (factory: 500 µs).
  scanMargin_ = margin.count() < 0 ? std::chrono::microseconds(0) : margin;
  scanReturnDelay_ = 254 * units::kSecondsPerReturnDelayUnit;
  for (double b : bauds) {
    if (!stream_.setBaud(b)) continue;
    for (int id = first; id <= last && id <= proto::kMaxId; ++id) {
      const auto uid = static_cast<std::uint8_t>(id);
      const Reply r = ping(uid);
      if (!r.ok()) continue;
      ScanEntry e;
      e.baud = b;
      e.baudValue = units::baudValueFor(b).value_or(0);
      e.id = uid;
      e.error = r.error;
      config_.retries = 2;
      std::uint8_t t[3] = {0, 0, 0};
      if (read(uid, addr::model_number, t).ok()) {
        e.modelNumber = static_cast<std::uint16_t>(t[0] | (t[1] << 8));
        e.firmware = t[2];
      }
      config_.retries = 1;
      found.push_back(e);
    }
  }
  scanMargin_ = std::chrono::microseconds(-1);
  config_.retries = savedRetries;
  stream_.setBaud(original);
  return found;
}

}  // namespace rl::hw
