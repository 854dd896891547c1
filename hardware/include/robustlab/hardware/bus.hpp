// The Dynamixel Protocol 1.0 bus master: PING, READ, WRITE, REG_WRITE,
// ACTION, RESET and SYNC_WRITE over a ByteStream, with reply timeouts,
// bounded retries and resynchronisation after garbage.
//
// Every transaction: drop stale input, send the instruction, skip our own
// bytes when the adapter echoes them (detectEcho()), then (when the servo is
// expected to answer) collect bytes until a status packet from the addressed
// ID with the expected length arrives or the reply timeout passes. A reply is
// accepted only if its checksum is valid, its ID is the addressed one and its
// length is the expected one; a checksum error anywhere in the attempt fails
// the attempt (nothing read from a corrupted exchange is ever returned).
// Failed attempts are retried up to `retries` times.
//
// Reply timeout (automatic): the wire time of request and reply at the line
// rate (so 9,615 bps waits 12.5 ms for a ping, 1 Mbps 0.12 ms), the servo's
// return delay, the adapter's USB latency allowance (its latency timer: FTDI
// default 16 ms, 1 ms once lowered) and an OS scheduling margin, plus the
// bytes of earlier reply-less writes still on the wire.
//
// Late replies: a servo that timed out may still answer after its timeout (a
// latency above the allowance). Such a reply would pass for the answer to the
// next request to the same servo, so after a timeout that servo is
// quarantined: the next transaction to it first waits out `lateWindow` and
// drops (and counts, BusStats::lateReplies) whatever arrives meanwhile.
//
// Per-transaction calls never allocate, lock or throw; results are status
// values. scan() (diagnostics) may allocate.
#pragma once

#include "robustlab/hardware/control_table.hpp"
#include "robustlab/hardware/protocol.hpp"
#include "robustlab/hardware/transport.hpp"

#include <array>
#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace rl::hw {

enum class BusStatus : std::uint8_t {
  ok,                // reply received (servo error bits, if any, are in Reply::error)
  timeout,           // no valid reply within the timeout, after all retries
  checksum_error,    // only corrupted replies, after all retries
  bad_reply,         // replies from the wrong ID or of the wrong length
  io_error,          // the transport failed
  invalid_argument,  // id, address, length or sizes not encodable
};
const char* toString(BusStatus s);

struct Reply {
  BusStatus status = BusStatus::ok;
  std::uint8_t error = 0;  // the servo's status error bits (proto::err)
  bool ok() const { return status == BusStatus::ok; }
};

struct BusConfig {
  // Fixed reply timeout; 0 = automatic (see above).
  std::chrono::microseconds replyTimeout{0};
  std::chrono::microseconds latencyMargin{5000};  // OS scheduling allowance
  std::chrono::microseconds usbLatency{0};        // the adapter's latency timer (FTDI default 16 ms)
  std::chrono::microseconds lateWindow{0};        // quarantine after a timeout; 0 = 2 × usbLatency + latencyMargin
  double returnDelay = 500e-6;                    // s, the servos' return delay setting
  int retries = 2;                                // extra attempts after the first
  std::uint8_t statusReturnLevel = 2;             // 0: ping only, 1: +read, 2: all
  bool echo = false;                              // the adapter echoes what we send (detectEcho())
  // Low latency: sleep through most of an exchange, then watch the line without sleeping from
  // spinWait before the reply's expected end (to 4 × spinWait after it), so that no OS wake-up
  // delays the next request. Costs CPU for that window; 0 = always sleep. defaultSpinWait(bps).
  std::chrono::microseconds spinWait{0};
};

// What labd uses at a line rate: 60 µs at 500 kbps and above (where wake-ups are a
// large part of a cycle), 0 below (where the bytes are).
std::chrono::microseconds defaultSpinWait(double bps) noexcept;

struct BusStats {
  std::uint64_t transactions = 0;
  std::uint64_t attempts = 0;
  std::uint64_t retries = 0;
  std::uint64_t timeouts = 0;        // attempts that timed out
  std::uint64_t checksumErrors = 0;  // corrupted frames seen
  std::uint64_t badReplies = 0;      // wrong ID / length / unexpected packets
  std::uint64_t ioErrors = 0;
  std::uint64_t failures = 0;        // transactions that failed after all retries
  std::uint64_t servoErrors = 0;     // replies carrying error bits
  std::uint64_t garbageBytes = 0;    // bytes skipped while resynchronising
  std::uint64_t echoBytes = 0;       // our own bytes skipped (echoing adapter)
  std::uint64_t lateReplies = 0;     // replies that came after their timeout (dropped)
};

struct ScanEntry {
  double baud = 0;
  std::uint8_t baudValue = 0;
  std::uint8_t id = 0;
  std::uint16_t modelNumber = 0;
  std::uint8_t firmware = 0;
  std::uint8_t error = 0;
};

class Bus {
 public:
  explicit Bus(ByteStream& stream, BusConfig config = {});

  Reply ping(std::uint8_t id) noexcept;
  // Reads out.size() bytes starting at `address`.
  Reply read(std::uint8_t id, std::uint8_t address, std::span<std::uint8_t> out) noexcept;
  Reply read8(std::uint8_t id, std::uint8_t address, std::uint8_t& value) noexcept;
  Reply read16(std::uint8_t id, std::uint8_t address, std::uint16_t& value) noexcept;
  Reply write(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data) noexcept;
  Reply write8(std::uint8_t id, std::uint8_t address, std::uint8_t value) noexcept;
  Reply write16(std::uint8_t id, std::uint8_t address, std::uint16_t value) noexcept;
  Reply regWrite(std::uint8_t id, std::uint8_t address, std::span<const std::uint8_t> data) noexcept;
  Reply action(std::uint8_t id = proto::kBroadcastId) noexcept;
  Reply reset(std::uint8_t id) noexcept;
  // One broadcast packet writing `lengthPerServo` bytes at `address` on every
  // listed servo (data: servo after servo). No reply.
  Reply syncWrite(std::uint8_t address, std::uint8_t lengthPerServo,
                  std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data) noexcept;

  // Pings IDs first..last at each rate, then reads the model number and
  // firmware of each servo found. Each ping waits its wire time at that rate,
  // the longest return delay (508 µs), the USB latency allowance and
  // `margin`. Restores the original rate afterwards.
  std::vector<ScanEntry> scan(const std::vector<double>& bauds, std::uint8_t first = 0,
                              std::uint8_t last = proto::kMaxId,
                              std::chrono::microseconds margin = std::chrono::microseconds(3000));

  // Sends a PING to `probeId` and looks at what comes back: our own request
  // (an echoing adapter) or not. Sets config().echo and returns it. Call
  // with no traffic on the bus.
  bool detectEcho(std::uint8_t probeId = proto::kMaxId) noexcept;

  const BusStats& stats() const noexcept { return stats_; }
  void resetStats() noexcept { stats_ = {}; }
  BusConfig& config() noexcept { return config_; }
  ByteStream& stream() noexcept { return stream_; }
  // When the bytes of the last reply-less write (SYNC_WRITE) are off the wire.
  Clock::time_point wireFreeAt() const noexcept { return wireFree_; }
  // Expected duration of one exchange (s): wire time of both packets at the
  // line rate + return delay + USB latency allowance (no OS margin).
  double transactionTime(std::size_t requestBytes, std::size_t replyBytes) const noexcept;
  std::chrono::microseconds timeoutFor(std::size_t requestBytes, std::size_t replyBytes) const noexcept;

 private:
  Reply transact(const proto::Frame& request, std::uint8_t id, bool expectReply,
                 std::size_t replyParams, std::span<std::uint8_t> out) noexcept;
  bool replyExpected(std::uint8_t id, proto::Instruction inst) const noexcept;
  void waitOutLateReplies(std::uint8_t id) noexcept;
  long skipEcho(const proto::Frame& request, std::size_t& echoLeft, std::span<std::uint8_t> rx, long r) noexcept;

  ByteStream& stream_;
  BusConfig config_;
  proto::Parser parser_;
  proto::Frame frame_;
  BusStats stats_;
  std::uint64_t garbageSeen_ = 0;
  std::chrono::microseconds scanMargin_{-1};
  double scanReturnDelay_ = 0;
  Clock::time_point wireFree_{};  // when the bytes of the last reply-less write are off the wire
  std::array<Clock::time_point, 256> quarantine_{};  // per ID: late replies possible until then
};

// The standard Dynamixel rates tried by a scan: 1 Mbps, 500k, 400k, 250k,
// 200k, 117,647 (≈115,200), 57,142 (≈57,600), 19,231, 9,615 bps.
std::vector<double> standardScanBauds();

}  // namespace rl::hw
