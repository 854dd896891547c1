#include "robustlab/hardware/transport.hpp"

#include "robustlab/hardware/port_lock.hpp"

#include <fcntl.h>
#include <linux/serial.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <fstream>

namespace rl::hw {

namespace {
std::string errnoText(int e) { return std::string(std::strerror(e)); }

int pollFor(int fd, short events, std::chrono::microseconds timeout) noexcept {
  struct pollfd p {fd, events, 0};
  // ppoll for sub-millisecond precision.
  struct timespec ts {};
  const auto us = timeout.count() < 0 ? 0 : timeout.count();
  ts.tv_sec = static_cast<time_t>(us / 1'000'000);
  ts.tv_nsec = static_cast<long>((us % 1'000'000) * 1000);
  for (;;) {
    const int r = ppoll(&p, 1, &ts, nullptr);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return -errno;
    if (r > 0 && (p.revents & (POLLERR | POLLNVAL))) return -EIO;
    if (r > 0 && (p.revents & POLLHUP) && !(p.revents & POLLIN)) return -EIO;  // the other end is gone
    return r;
  }
}

struct LowLatency {
  std::string applied;
  int timerMs = -1;
  std::string device;
};

// Best effort: ASYNC_LOW_LATENCY, and the FTDI latency timer in sysfs
// (/sys/bus/usb-serial/devices/ttyUSB0/latency_timer, default 16 ms): set to
// 1 ms, then read back — writing it needs root or a udev rule.
LowLatency applyLowLatency(int fd, const std::string& path, const std::string& sysfsRoot) {
  LowLatency out;
  struct serial_struct ss {};
  if (ioctl(fd, TIOCGSERIAL, &ss) == 0) {
    ss.flags |= ASYNC_LOW_LATENCY;
    if (ioctl(fd, TIOCSSERIAL, &ss) == 0) out.applied = "ASYNC_LOW_LATENCY";
  }
  char resolved[PATH_MAX];
  if (realpath(path.c_str(), resolved)) {
    std::string dev = resolved;
    const auto slash = dev.rfind('/');
    if (slash != std::string::npos) dev = dev.substr(slash + 1);
    out.device = dev;
    const std::string sys = sysfsRoot + "/bus/usb-serial/devices/" + dev + "/latency_timer";
    {
      std::ofstream f(sys);
      if (f) {
        f << "1";
        f.flush();
      }
    }
    std::ifstream r(sys);
    int ms = -1;
    if (r && (r >> ms)) {
      out.timerMs = ms;
      if (ms <= 1) out.applied += out.applied.empty() ? "latency_timer=1" : ", latency_timer=1";
    }
  }
  if (out.applied.empty()) out.applied = "none (not supported by this device)";
  return out;
}
}  // namespace

const char* ftdiUdevRule() {
  return "ACTION==\"add\", SUBSYSTEM==\"usb-serial\", DRIVER==\"ftdi_sio\", ATTR{latency_timer}=\"1\"";
}

SerialPort::SerialPort(const std::string& path, double bps, SerialOptions options) : path_(path) {
  if (options.exclusive) lock_ = std::make_unique<PortLock>(path, options.owner.empty() ? PortLock::defaultLabel() : options.owner);
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    const int e = errno;
    if (e == EBUSY)
      throw TransportError("serial port '" + path + "' is in use by another program (it holds the tty exclusively)");
    throw TransportError("cannot open serial port '" + path + "': " + errnoText(e));
  }
  if (options.exclusive && ioctl(fd_, TIOCEXCL) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw TransportError("cannot make serial port '" + path + "' exclusive (TIOCEXCL): " + errnoText(e));
  }
  if (!isatty(fd_)) {
    ::close(fd_);
    fd_ = -1;
    throw TransportError("'" + path + "' is not a serial port (tty)");
  }
  const int r = configureRawTty(fd_, bps);
  if (r != 0) {
    ::close(fd_);
    fd_ = -1;
    throw TransportError("cannot set '" + path + "' to raw 8N1 at " + std::to_string(bps) +
                         " bps: " + errnoText(-r));
  }
  baud_ = bps;
  const LowLatency ll = applyLowLatency(fd_, path, options.sysfsRoot);
  lowLatency_ = ll.applied;
  latencyTimerMs_ = ll.timerMs;
  if (ll.timerMs > 1) {
    latencyWarning_ = "the USB adapter's latency timer is " + std::to_string(ll.timerMs) +
                      " ms (the FTDI default is 16 ms) and could not be lowered to 1 ms: servo replies arrive up to " +
                      std::to_string(ll.timerMs) +
                      " ms late, which slows every bus cycle and can make short timeouts miss replies. Fix it for "
                      "good with a udev rule (then replug the adapter):\n  echo '" + std::string(ftdiUdevRule()) +
                      "' | sudo tee /etc/udev/rules.d/99-robustlab-ftdi.rules\nor until the next replug:\n  echo 1 | "
                      "sudo tee /sys/bus/usb-serial/devices/" + ll.device + "/latency_timer";
  }
  tcflush(fd_, TCIOFLUSH);
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) {
    ioctl(fd_, TIOCNXCL);
    ::close(fd_);
  }
}

long SerialPort::fail(int err) noexcept {
  // The device is gone (unplugged adapter, emulator exited): never comes back on this fd.
  if (err == EIO || err == ENXIO || err == ENODEV || err == EBADF || err == EPIPE) broken_ = true;
  return -err;
}

long SerialPort::write(std::span<const std::uint8_t> bytes) noexcept {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      const int p = pollFor(fd_, POLLOUT, std::chrono::milliseconds(100));
      if (p < 0) return fail(-p);
      if (p == 0) return -ETIMEDOUT;
      continue;
    }
    return fail(w < 0 ? errno : EIO);
  }
  return static_cast<long>(done);
}

long SerialPort::read(std::span<std::uint8_t> buf, std::chrono::microseconds timeout) noexcept {
  if (buf.empty()) return 0;
  for (;;) {
    const ssize_t r = ::read(fd_, buf.data(), buf.size());
    if (r > 0) return static_cast<long>(r);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return fail(errno);
    // Nothing available (r == 0 in raw VMIN=0 mode, or EAGAIN).
    if (timeout.count() <= 0) return 0;
    const auto start = Clock::now();
    const int p = pollFor(fd_, POLLIN, timeout);
    if (p < 0) return fail(-p);
    if (p == 0) return 0;
    timeout -= std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - start);
    if (timeout.count() <= 0) timeout = std::chrono::microseconds(0);
  }
}

long SerialPort::readBusy(std::span<std::uint8_t> buf, std::chrono::microseconds timeout) noexcept {
  if (buf.empty()) return 0;
  const auto until = Clock::now() + timeout;
  for (;;) {
    const ssize_t r = ::read(fd_, buf.data(), buf.size());
    if (r > 0) return static_cast<long>(r);
    if (r < 0 && errno != EINTR && errno != EAGAIN && errno != EWOULDBLOCK) return fail(errno);
    if (Clock::now() >= until) return 0;
    std::this_thread::yield();
  }
}

void SerialPort::sleepUntil(Clock::time_point t) noexcept { std::this_thread::sleep_until(t); }

void SerialPort::discardInput() noexcept {
  tcflush(fd_, TCIFLUSH);
  std::uint8_t junk[256];
  while (::read(fd_, junk, sizeof junk) > 0) {
  }
}

bool SerialPort::setBaud(double bps) noexcept {
  if (configureRawTty(fd_, bps) != 0) return false;
  baud_ = bps;
  return true;
}

PtyPair::PtyPair() {
  master_ = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_ < 0) throw TransportError("cannot allocate a pseudo-terminal: " + errnoText(errno));
  if (grantpt(master_) != 0 || unlockpt(master_) != 0) {
    const int e = errno;
    ::close(master_);
    throw TransportError("cannot unlock the pseudo-terminal: " + errnoText(e));
  }
  char name[128];
  if (ptsname_r(master_, name, sizeof name) != 0) {
    const int e = errno;
    ::close(master_);
    throw TransportError("cannot name the pseudo-terminal: " + errnoText(e));
  }
  slavePath_ = name;
  slave_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  if (slave_ < 0) {
    const int e = errno;
    ::close(master_);
    throw TransportError("cannot open '" + slavePath_ + "': " + errnoText(e));
  }
  // Raw from the start so that nothing is echoed or translated before a driver
  // configures the line.
  const int r = configureRawTty(slave_, 1'000'000);
  if (r != 0) {
    ::close(slave_);
    ::close(master_);
    throw TransportError("cannot set the pseudo-terminal raw: " + errnoText(-r));
  }
  const int flags = fcntl(master_, F_GETFL);
  fcntl(master_, F_SETFL, flags | O_NONBLOCK);
}

PtyPair::~PtyPair() {
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
}

}  // namespace rl::hw
