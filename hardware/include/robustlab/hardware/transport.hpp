// Byte-stream transports for the servo bus.
//
// ByteStream is what the Bus talks to: a serial port, a pseudo-terminal, or an
// in-process loopback to an emulator (tests). Reads and writes never allocate
// and report errors as values (negative errno), never by throwing.
//
// SerialPort opens a tty in raw 8N1 (no parity, one stop bit, no flow control,
// no echo, no line processing), non-blocking, at any rate: the Linux termios2
// BOTHER interface sets arbitrary rates (1,000,000 bps and the Dynamixel rates
// 2e6/(v+1)), falling back to the standard Bnnn constants. Where the driver
// supports it ASYNC_LOW_LATENCY is set and, for FTDI adapters (USB2Dynamixel),
// the USB latency timer is lowered to 1 ms through sysfs; both are best effort
// and reported by lowLatency().
//
// PtyPair creates a pseudo-terminal in raw mode: the master side is an
// emulator's end of the wire, the slave path is what a driver opens.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>

namespace rl::hw {

class ByteStream {
 public:
  virtual ~ByteStream() = default;
  // Writes all bytes (blocking until written or an error). Returns the number
  // written or a negative errno.
  virtual long write(std::span<const std::uint8_t> bytes) noexcept = 0;
  // Waits up to `timeout` for at least one byte, then returns whatever is
  // available (≤ buf.size()); 0 on timeout, negative errno on error.
  virtual long read(std::span<std::uint8_t> buf, std::chrono::microseconds timeout) noexcept = 0;
  // Drops any bytes received and not yet read.
  virtual void discardInput() noexcept = 0;
  // Line rate in bits/s (used for timeouts and timing).
  virtual double baud() const noexcept = 0;
  // Changes the line rate. Returns false (and keeps the old one) when refused.
  virtual bool setBaud(double bps) noexcept = 0;
  // The clock timeouts are measured on: the steady clock, or a virtual clock
  // for in-process wires.
  virtual std::chrono::steady_clock::time_point now() const noexcept {
    return std::chrono::steady_clock::now();
  }
  // The OS file descriptor (for async-signal-safe torque-off), −1 if none.
  virtual int nativeHandle() const noexcept { return -1; }
  // Low-latency waiting (BusConfig::spinWait). sleepUntil: sleeps until `t`
  // without waking for bytes that arrive meanwhile (they are kept for read).
  // readBusy: like read, but watches the device without sleeping, so no OS
  // wake-up stands between a byte's arrival and the caller (costs CPU while it
  // waits). In-process wires: no sleep, and read().
  virtual void sleepUntil(std::chrono::steady_clock::time_point) noexcept {}
  virtual long readBusy(std::span<std::uint8_t> buf, std::chrono::microseconds timeout) noexcept { return read(buf, timeout); }
};

class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Sets raw 8N1 on an open tty fd at `bps` (termios2 BOTHER). Returns 0 or a
// negative errno.
int configureRawTty(int fd, double bps) noexcept;
// The rate a tty is set to (termios2 c_ospeed), or a negative errno.
long ttyBaud(int fd) noexcept;

struct SerialOptions {
  // Own the port exclusively (lock file + TIOCEXCL, port_lock.hpp). Off only
  // for tests that deliberately share a line.
  bool exclusive = true;
  // Who owns it, as other programs are told ("labd (pid 1234)"); empty =
  // this program's name and pid.
  std::string owner;
  // Where sysfs is (tests point it at a fake tree).
  std::string sysfsRoot = "/sys";
};

class PortLock;

class SerialPort final : public ByteStream {
 public:
  // Throws PortInUse naming the owner when another program has the port, or
  // TransportError naming the path and the OS error.
  SerialPort(const std::string& path, double bps, SerialOptions options = {});
  ~SerialPort() override;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  long write(std::span<const std::uint8_t> bytes) noexcept override;
  long read(std::span<std::uint8_t> buf, std::chrono::microseconds timeout) noexcept override;
  long readBusy(std::span<std::uint8_t> buf, std::chrono::microseconds timeout) noexcept override;
  void sleepUntil(std::chrono::steady_clock::time_point t) noexcept override;
  void discardInput() noexcept override;
  double baud() const noexcept override { return baud_; }
  bool setBaud(double bps) noexcept override;
  int nativeHandle() const noexcept override { return fd_; }

  const std::string& path() const { return path_; }
  int fd() const { return fd_; }
  // What low-latency settings were applied ("ASYNC_LOW_LATENCY", "latency_timer=1",
  // or "none (not supported by this device)").
  const std::string& lowLatency() const { return lowLatency_; }
  // The USB adapter's latency timer (ms) as read back from sysfs after trying
  // to lower it to 1 ms; −1 when the device has none (not an FTDI adapter).
  int latencyTimerMs() const { return latencyTimerMs_; }
  // A plain-words warning when the latency timer is above 1 ms (the FTDI
  // default is 16 ms: replies come up to 16 ms late), with the udev rule that
  // fixes it; empty otherwise.
  const std::string& latencyWarning() const { return latencyWarning_; }
  // True once the device has gone (I/O error, hang-up: an unplugged adapter,
  // an emulator that exited). It never comes back: reopen the port.
  bool broken() const noexcept { return broken_; }

 private:
  long fail(int err) noexcept;
  std::string path_;
  int fd_ = -1;
  double baud_ = 0;
  std::string lowLatency_;
  int latencyTimerMs_ = -1;
  std::string latencyWarning_;
  bool broken_ = false;
  std::unique_ptr<PortLock> lock_;
};

// The udev rule that sets every FTDI adapter's latency timer to 1 ms.
const char* ftdiUdevRule();

class PtyPair {
 public:
  // Throws TransportError when no pseudo-terminal can be allocated.
  PtyPair();
  ~PtyPair();
  PtyPair(const PtyPair&) = delete;
  PtyPair& operator=(const PtyPair&) = delete;
  int masterFd() const { return master_; }
  // The slave fd kept open by the pair so that the master never sees EIO
  // while no driver has the port open; its termios is the line's settings.
  int slaveFd() const { return slave_; }
  const std::string& slavePath() const { return slavePath_; }

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slavePath_;
};

// Monotonic clock used by the driver.
using Clock = std::chrono::steady_clock;

}  // namespace rl::hw
