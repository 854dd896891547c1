// The hardware backend that drives the bus in this process (the driver
// process runs one; tests use it directly).
//
// Opening it takes the port exclusively (port_lock.hpp), detects an echoing
// adapter, reads the USB latency timer (a warning when it is above 1 ms),
// switches torque off on every servo and reads it back. When the servos do
// not answer at the configured rate it looks for them at the other standard
// rates and says where they are and what to run (`labctl hw setup`).
//
// A supervisor thread, while no run owns the arm: reads every servo's torque
// state back once a second (status() is never a guess), and after an I/O
// error (an unplugged adapter, an emulator that exited) closes the port, shows
// `disconnected` and reopens it with back-off (0.2 s doubling to 5 s); a
// reopened port gets torque off, read back, before it is `ready` again. A
// lease while disconnected is refused (HardwareError), and every lease
// verifies torque off by read-back before anything moves.
#pragma once

#include "robustlab/hardware/backend.hpp"

#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>

namespace rl::hw {

struct LocalBackendOptions {
  BusConfig bus;
  SerialOptions serial;
  bool supervise = true;          // the idle verification / reconnect thread
  double verifyPeriod = 1.0;      // s between idle torque read-backs
  double reconnectMin = 0.2, reconnectMax = 5.0;  // s, back-off
  // USB latency allowance (ms) when the adapter's latency timer cannot be
  // read; −1 = take it from sysfs (0 when there is none).
  double usbLatencyMs = -1;
};

class LocalHardwareBackend final : public HardwareBackend {
 public:
  // Throws PortInUse naming the owner, or TransportError naming the port.
  LocalHardwareBackend(std::string port, ArmConfig config, LocalBackendOptions options = {});
  ~LocalHardwareBackend() override;

  std::unique_ptr<HardwarePlant> lease(const std::string& runId, sim::CommandKind command,
                                       double controlPeriod) override;
  bool busy() const override;
  std::string owner() const override;
  void emergencyStop(const std::string& who) noexcept override;
  void clientDisconnected() noexcept override;
  void clientReconnected() noexcept override;
  nlohmann::json status() const override;
  const ArmConfig& config() const override { return config_; }

  // labd is gone (driver process): hold, then torque off, read back. True
  // when every servo is confirmed off.
  bool hostLost() noexcept;
  // Torque off on every servo now, read back (idle or leased).
  bool torqueOffNow() noexcept;
  bool connected() const;
  // Where the servos answer when not at the configured rate ("" when they do).
  std::string baudHint() const;

 private:
  friend class LeasedArmPlant;
  void detach(const BusHealth& last, const std::vector<ArmEvent>& events);
  void release();
  void openLocked();       // throws
  void closeLocked() noexcept;
  void verifyIdleLocked() noexcept;
  void findServosLocked();
  void supervisorLoop();
  void note(EventKind k, int joint = -1, double value = 0) noexcept;

  std::string port_;
  ArmConfig config_;
  LocalBackendOptions options_;
  std::vector<std::uint8_t> ids_;
  std::unique_ptr<SerialPort> serial_;
  std::unique_ptr<Bus> bus_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool stopping_ = false;
  std::string owner_;
  ArmPlant* current_ = nullptr;
  BusHealth lastHealth_;
  std::deque<ArmEvent> recent_;   // idle events and the last run's
  std::array<TorqueState, kMaxJoints> idleTorque_{};
  bool connected_ = false;
  std::string lastError_;
  double backoff_ = 0, nextAttempt_ = 0;
  std::string hint_, latencyWarning_;
  bool echo_ = false;
  int latencyTimerMs_ = -1;
  std::string lastEstopBy_, lastEstopAt_;
  int signalSlot_ = -1;
  std::thread supervisor_;
};

// ISO 8601 UTC time now (for status fields).
std::string isoTimeNow();

}  // namespace rl::hw
