// PtyEmulator: the servo bus emulator behind a pseudo-terminal, in its own
// thread, with byte-timed replies (what `labctl hw emulate` serves).
#include "robustlab/hardware/emulator.hpp"

#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace rl::hw {

PtyEmulator::PtyEmulator(EmulatorConfig config, const std::string& linkPath)
    : linkPath_(linkPath), adapter_(config.adapter), core_(std::move(config)) {
  if (!linkPath_.empty()) {
    struct stat st {};
    if (lstat(linkPath_.c_str(), &st) == 0) {
      if (!S_ISLNK(st.st_mode))
        throw std::invalid_argument("emulator: '" + linkPath_ +
                                    "' exists and is not a symlink; refusing to replace it");
      ::unlink(linkPath_.c_str());
    }
    if (::symlink(pty_.slavePath().c_str(), linkPath_.c_str()) != 0)
      throw TransportError("emulator: cannot create symlink '" + linkPath_ + "': " +
                           std::strerror(errno));
  }
  t0_ = Clock::now();
}

PtyEmulator::~PtyEmulator() {
  stop();
  if (!linkPath_.empty()) {
    char target[256];
    const ssize_t n = readlink(linkPath_.c_str(), target, sizeof target - 1);
    if (n > 0) {
      target[n] = '\0';
      if (pty_.slavePath() == target) ::unlink(linkPath_.c_str());
    }
  }
}

double PtyEmulator::now() const {
  return std::chrono::duration<double>(Clock::now() - t0_).count();
}

void PtyEmulator::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { loop(); });
}

void PtyEmulator::stop() {
  if (!running_.exchange(false)) return;
  if (thread_.joinable()) thread_.join();
}

void PtyEmulator::withCore(const std::function<void(ServoBusEmulator&)>& fn) {
  std::lock_guard<std::mutex> lock(mutex_);
  fn(core_);
}

namespace {
void waitUntil(Clock::time_point due) {
  for (;;) {
    const auto now = Clock::now();
    if (now >= due) return;
    const auto left = due - now;
    if (left > std::chrono::microseconds(150)) {
      std::this_thread::sleep_for(left - std::chrono::microseconds(100));
    } else {
      std::this_thread::yield();
    }
  }
}
}  // namespace

void PtyEmulator::loop() {
  const int fd = pty_.masterFd();
  proto::Parser parser;
  std::vector<std::uint8_t> out;
  out.reserve(2048);
  std::uint8_t buf[512];
  double wireEnd = 0;
  struct Pending {
    double start;
    std::vector<std::uint8_t> bytes;
  };
  std::vector<Pending> pending;
  // A servo's controller answers within microseconds of a request's last byte; a thread woken
  // from poll() takes tens of microseconds. While the bus is busy (within kBusyWindow of the last
  // bytes either way) the next request is looked for without sleeping; an idle bus waits in poll().
  constexpr double kBusyWindow = 300e-6;  // covers the host's turn-around between requests, not the idle rest of a period
  double lastBytes = -1.0;
  while (running_.load()) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      core_.advanceTo(now());
    }
    ssize_t n = 0;
    if (lastBytes >= 0 && now() - lastBytes < kBusyWindow) {
      n = ::read(fd, buf, sizeof buf);
      if (n <= 0) {
        std::this_thread::yield();
        continue;
      }
    } else {
      struct pollfd p {fd, POLLIN, 0};
      const int r = ::poll(&p, 1, 2);
      if (r <= 0 || !(p.revents & POLLIN)) continue;
      n = ::read(fd, buf, sizeof buf);
      if (n <= 0) continue;
    }
    lastBytes = now();
    bytesIn_ += static_cast<std::uint64_t>(n);
    const long lb = ttyBaud(pty_.slaveFd());
    const double lineBaud = lb > 0 ? static_cast<double>(lb) : 1'000'000.0;
    const double byteTime = 10.0 / lineBaud;
    wireEnd = std::max(now(), wireEnd) + static_cast<double>(n) * byteTime;
    pending.clear();
    // An echoing adapter hands the host its own bytes back first.
    if (adapter_.echo) pending.push_back({wireEnd - static_cast<double>(n) * byteTime, std::vector<std::uint8_t>(buf, buf + n)});
    {
      std::lock_guard<std::mutex> lock(mutex_);
      std::size_t off = 0;
      while (off < static_cast<std::size_t>(n)) {
        off += parser.push({buf + off, static_cast<std::size_t>(n) - off});
        for (;;) {
          const auto ev = parser.next();
          if (ev == proto::ParseEvent::none) break;
          out.clear();
          std::uint8_t id = 0;
          bool replied = false;
          if (ev == proto::ParseEvent::checksum_error) {
            id = parser.lastBadId();
            replied = core_.handleChecksumError(id, wireEnd, out, lineBaud);
          } else {
            id = parser.packet().id;
            replied = core_.handle(parser.packet(), wireEnd, out, lineBaud);
          }
          if (replied) {
            const double start = wireEnd + core_.returnDelay(id);
            pending.push_back({start, out});
            wireEnd = start + static_cast<double>(out.size()) * byteTime;
          }
        }
      }
    }
    // Behind a USB adapter with a latency timer, what the adapter received
    // reaches the host in one transfer once the timer expires after the last byte.
    if (adapter_.usbLatency > 0 && !pending.empty()) {
      std::vector<std::uint8_t> all;
      for (const auto& pr : pending) all.insert(all.end(), pr.bytes.begin(), pr.bytes.end());
      const auto& last = pending.back();
      const double due = last.start + static_cast<double>(last.bytes.size()) * byteTime + adapter_.usbLatency;
      waitUntil(t0_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(due)));
      std::size_t off = 0;
      while (off < all.size() && running_.load()) {
        const ssize_t w = ::write(fd, all.data() + off, all.size() - off);
        if (w > 0) off += static_cast<std::size_t>(w);
        else if (w < 0 && errno != EAGAIN && errno != EINTR) break;
      }
      lastBytes = now();
      continue;
    }
    // Byte-timed replies: byte k is written once its last bit would be on the wire.
    for (const auto& pr : pending) {
      std::size_t done = 0;
      const std::size_t total = pr.bytes.size();
      while (done < total && running_.load()) {
        const double t = now();
        std::size_t due = t < pr.start ? 0 : static_cast<std::size_t>((t - pr.start) / byteTime);
        if (due > total) due = total;
        if (due > done) {
          const ssize_t w = ::write(fd, pr.bytes.data() + done, due - done);
          if (w > 0) done += static_cast<std::size_t>(w);
          continue;
        }
        const double next = pr.start + static_cast<double>(done + 1) * byteTime;
        waitUntil(t0_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(next)));
      }
    }
    if (!pending.empty()) lastBytes = now();
  }
}

}  // namespace rl::hw
