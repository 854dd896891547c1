// The hardware driver process: the bus and the safety supervisor in a process
// of their own, so that the arm is brought to a safe state whatever happens
// to labd.
//
// labd (DriverHardwareBackend) starts the driver — by default its own binary
// again, `/proc/self/exe hw-driver` (`labctl hw driver` does the same) — in a
// new session, with two local sockets (AF_UNIX SOCK_SEQPACKET socketpairs) on
// fds 3 and 4:
//   control (fd 3): open the port, status, emergency stop, client
//     disconnected/reconnected, shutdown — JSON requests and replies;
//   lease (fd 4): the one run that owns the arm — lease, the move to q(0),
//     start, each step (a fixed binary message: the command out; readings,
//     status and new events back), finish, release.
// The driver owns a LocalHardwareBackend (exclusive port, read-back torque
// state, reconnects). When either socket reports end-of-file — labd exited or
// died by any signal, SIGKILL, SIGSEGV and SIGABRT included, since the kernel
// closes a dead process's sockets — the driver holds the arm where it is,
// switches torque off after host_lost_hold (0.3 s; always within 2 s), reads
// it back, and exits. A normal labd shutdown asks it to torque off and exit.
//
// What remains: if the driver itself is killed with SIGKILL (or the machine
// loses power or crashes) nothing in software can switch torque off — RX
// servos have no watchdog and keep their last goal. Users must wire a
// power-cut emergency stop button into the servo supply (docs/hardware.md).
//
// labd notices a driver that died (its sockets close): the run on the arm
// ends failed, status() says "driver_down", and the next lease or status call
// starts a new driver (back-off 1 s doubling to 10 s).
#pragma once

#include "robustlab/hardware/backend.hpp"

#include <sys/types.h>

#include <atomic>
#include <mutex>
#include <string>
#include <vector>

namespace rl::hw {

struct DriverOptions {
  // The program that runs the driver, and its arguments (argv[1..]).
  std::string executable = "/proc/self/exe";
  std::vector<std::string> args = {"hw-driver"};
  // Bus settings the driver uses (see BusConfig).
  double latencyMarginMs = 5;
  double usbLatencyMs = -1;  // −1: from the adapter's latency timer
  int retries = 2;
  // How long labd waits for a control reply / a step reply beyond Ts.
  double replyTimeout = 5.0;
  // Who owns the port, as other programs are told (default "labd (pid N)").
  std::string owner;
};

class DriverHardwareBackend final : public HardwareBackend {
 public:
  // Starts the driver and opens the port through it. Throws HardwareError
  // with the driver's message (the port in use by another program, no such
  // port, the driver not starting).
  DriverHardwareBackend(std::string port, ArmConfig config, DriverOptions options = {});
  ~DriverHardwareBackend() override;
  DriverHardwareBackend(const DriverHardwareBackend&) = delete;
  DriverHardwareBackend& operator=(const DriverHardwareBackend&) = delete;

  std::unique_ptr<HardwarePlant> lease(const std::string& runId, sim::CommandKind command,
                                       double controlPeriod) override;
  bool busy() const override;
  std::string owner() const override;
  void emergencyStop(const std::string& who) noexcept override;
  void clientDisconnected() noexcept override;
  void clientReconnected() noexcept override;
  nlohmann::json status() const override;
  const ArmConfig& config() const override { return config_; }

  pid_t driverPid() const { return pid_.load(); }
  bool driverAlive() const;

 private:
  friend class DriverPlant;
  void spawn() const;   // throws HardwareError
  void reapLocked() const noexcept;
  bool ensureDriverLocked() const;  // respawns with back-off; false while down
  nlohmann::json request(const nlohmann::json& req, double timeout) const;  // control channel; throws HardwareError
  void leaseEnded();

  std::string port_;
  ArmConfig config_;
  DriverOptions options_;
  mutable std::mutex controlMutex_;   // the control socket and the driver's life
  mutable int control_ = -1, step_ = -1;
  mutable std::atomic<pid_t> pid_{-1};
  mutable double nextSpawn_ = 0, spawnBackoff_ = 1.0;
  mutable std::string downReason_;
  mutable std::mutex leaseMutex_;
  std::string owner_;
  bool leased_ = false;
};

// The driver's main loop on the two sockets (fds of `labd hw-driver`).
// Returns the process exit code.
int runDriverProcess(int controlFd, int leaseFd);

}  // namespace rl::hw
