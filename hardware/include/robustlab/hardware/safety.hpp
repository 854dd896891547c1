// Safety building blocks of the arm backend: the disconnect supervisor (pure
// logic with an injectable clock), the pacing clock, and torque-off from
// signal handlers and exit().
#pragma once

#include <cstdint>

namespace rl::hw {

// Pure safety logic with an injectable clock (seconds on any monotonic base).
struct SafetyConfig {
  double holdDeadline = 0.1;
  double torqueOffDeadline = 2.0;
};
enum class SafetyAction : std::uint8_t { none, hold, resume, torque_off };
class SafetySupervisor {
 public:
  explicit SafetySupervisor(SafetyConfig c = {}) : c_(c) {}
  void clientDisconnected(double t) noexcept;
  void clientReconnected(double t) noexcept;
  // What must happen now; each action is returned once.
  SafetyAction poll(double t) noexcept;
  bool holding() const noexcept { return holding_; }
  bool torquedOff() const noexcept { return torquedOff_; }
  void rearm() noexcept { torquedOff_ = false; }

 private:
  SafetyConfig c_;
  bool disconnected_ = false, holding_ = false, torquedOff_ = false, resumePending_ = false;
  double tDisconnect_ = 0;
};

// Paces the control loop (real time by default).
class Pacer {
 public:
  virtual ~Pacer() = default;
  virtual double now() noexcept = 0;              // s, monotonic
  virtual void sleepUntil(double t) noexcept = 0;
};
class RealTimePacer final : public Pacer {
 public:
  double now() noexcept override;
  void sleepUntil(double t) noexcept override;
};

// Registers an fd for torque-off from SIGINT/SIGTERM/SIGHUP/SIGQUIT handlers
// and at exit; returns a slot (or −1 when full). The handler writes a
// broadcast torque-off packet to every registered fd, then re-raises. (A
// last resort: it cannot read the state back. SIGKILL and a crash of the
// process that holds the port cannot be caught at all — the driver process
// exists for the crashes of labd; see docs/hardware_safety.md.)
int registerSignalTorqueOff(int fd) noexcept;
void unregisterSignalTorqueOff(int slot) noexcept;
void installSignalTorqueOff() noexcept;

}  // namespace rl::hw
