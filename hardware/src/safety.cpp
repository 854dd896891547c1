#include "robustlab/hardware/safety.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <thread>

namespace rl::hw {

void SafetySupervisor::clientDisconnected(double t) noexcept {
  if (disconnected_) return;
  disconnected_ = true;
  tDisconnect_ = t;
}

void SafetySupervisor::clientReconnected(double) noexcept {
  if (!disconnected_) return;
  disconnected_ = false;
  if (holding_ && !torquedOff_) resumePending_ = true;
  holding_ = false;
}

SafetyAction SafetySupervisor::poll(double t) noexcept {
  if (resumePending_) {
    resumePending_ = false;
    return SafetyAction::resume;
  }
  if (!disconnected_ || torquedOff_) return SafetyAction::none;
  if (t - tDisconnect_ >= c_.torqueOffDeadline) {
    torquedOff_ = true;
    holding_ = false;
    return SafetyAction::torque_off;
  }
  if (!holding_) {
    holding_ = true;
    return SafetyAction::hold;
  }
  return SafetyAction::none;
}

double RealTimePacer::now() noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void RealTimePacer::sleepUntil(double t) noexcept {
  using Clock = std::chrono::steady_clock;
  const auto due = Clock::time_point(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t)));
  std::this_thread::sleep_until(due);
}

namespace {
constexpr int kSlots = 8;
std::atomic<int> gSignalFds[kSlots] = {-1, -1, -1, -1, -1, -1, -1, -1};
// Broadcast WRITE torque_enable (24) = 0: FF FF FE 04 03 18 00 CHK.
constexpr std::uint8_t kTorqueOffPacket[8] = {0xFF, 0xFF, 0xFE, 0x04, 0x03, 0x18, 0x00,
                                              static_cast<std::uint8_t>(~(0xFE + 0x04 + 0x03 + 0x18) & 0xFF)};
void torqueOffAllFds() noexcept {
  for (auto& s : gSignalFds) {
    const int fd = s.load();
    if (fd >= 0) {
      for (int k = 0; k < 2; ++k) {
        [[maybe_unused]] auto w = ::write(fd, kTorqueOffPacket, sizeof kTorqueOffPacket);
      }
    }
  }
}
extern "C" void torqueOffSignalHandler(int sig) {
  torqueOffAllFds();
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}
extern "C" void torqueOffAtExit() { torqueOffAllFds(); }
}  // namespace

int registerSignalTorqueOff(int fd) noexcept {
  if (fd < 0) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = -1;
    if (gSignalFds[i].compare_exchange_strong(expected, fd)) return i;
  }
  return -1;
}

void unregisterSignalTorqueOff(int slot) noexcept {
  if (slot >= 0 && slot < kSlots) gSignalFds[slot].store(-1);
}

void installSignalTorqueOff() noexcept {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) {
    struct sigaction sa {};
    sa.sa_handler = torqueOffSignalHandler;
    sigemptyset(&sa.sa_mask);
    sigaction(sig, &sa, nullptr);
  }
  std::atexit(torqueOffAtExit);
}

}  // namespace rl::hw
