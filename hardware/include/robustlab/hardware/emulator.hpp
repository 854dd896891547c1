// Protocol 1.0 servo-bus emulator: RX-28 / RX-64 servos with the RX
// control-table semantics driving simulated joints (rl::sim::ServoJoints:
// independent joints with a load inertia, or a coupled rigid-body arm model
// such as the COOL 3-DoF arm, pluggable through rl::sim::RigidBodyModel).
//
// Semantics emulated per servo: every control-table entry (defaults, ranges,
// read-only entries refused with the range error), torque enable, goal
// position checked against the CW/CCW angle limits (angle-limit error, goal
// kept), moving speed, torque limit (initialised from max torque), compliance
// margins and slopes → the P loop (sim::complianceSlopeToKp), status return
// level, return delay, REG_WRITE/ACTION, SYNC_WRITE, RESET (factory defaults),
// error bits (input voltage, angle limit, overheating, range, checksum,
// overload, instruction) and alarm shutdown (an error in the alarm-shutdown
// mask sets the torque limit to 0, as the real servo does). Overload: the
// servo pushes at its torque limit while stalled (|q̇| < 0.05 rad/s) for
// 0.5 s; the bit stays set until the torque limit or torque enable is written. Overheating and voltage errors follow the present temperature and
// voltage, which tests set (setTemperature/setVoltage).
//
// Timing (PtyEmulator): request bytes are taken to arrive at 10 bits per byte
// at the servo's baud rate; the reply starts after the return delay and is
// written byte by byte at the baud rate. A servo whose baud register does not
// match the line rate the driver set on the pty (within 3 %) does not
// understand the request and stays silent (so a baud-rate scan works).
//
// Fault injection (seeded): dropped replies (timeouts), checksum errors,
// corrupted bytes, garbage before replies, and forced error bits per servo.
#pragma once

#include "robustlab/hardware/control_table.hpp"
#include "robustlab/hardware/protocol.hpp"
#include "robustlab/hardware/transport.hpp"
#include "robustlab/sim/servo.hpp"

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace rl::hw {

struct FaultInjection {
  double dropReply = 0.0;       // probability a reply is not sent (timeout)
  double badChecksum = 0.0;     // probability the checksum byte is wrong
  double corruptByte = 0.0;     // probability one random reply byte is flipped
  double garbageBefore = 0.0;   // probability 1..8 random bytes precede a reply
  std::uint64_t seed = 1;
  // Servos that hear nothing and never answer (a loose cable, a dead servo).
  std::vector<std::uint8_t> silentIds;
  // Servos that acknowledge TORQUE_ENABLE = 0 but keep their torque on (what
  // a host that trusts the acknowledgement cannot see).
  std::vector<std::uint8_t> stuckTorqueIds;
};

// What sits between the wire and the host (PtyEmulator only).
struct AdapterModel {
  // The adapter echoes every transmitted byte back to the host (RS-485
  // adapters without receiver blanking; some USB-TTL half-duplex hacks).
  bool echo = false;
  // USB latency (s): received bytes reach the host only when the adapter's
  // latency timer expires after the last byte (FTDI default 16 ms).
  double usbLatency = 0.0;
};

struct EmulatorConfig {
  std::vector<std::uint8_t> ids{1, 2, 3};
  std::vector<ServoModel> models;    // per servo; empty = all `model`
  ServoModel model = ServoModel::rx28;
  std::uint8_t baudValue = 1;        // 1 = 1 Mbps; 34 = 57,600 (factory default)
  std::uint8_t returnDelayValue = 0; // 2 µs units (factory default 250 = 500 µs)
  sim::Vec q0;                       // initial joint angles (rad), default 0
  sim::Vec loadInertia;              // independent joints (kg·m²), default 1e-3 each
  sim::ModelPtr arm;                 // coupled arm dynamics (overrides loadInertia)
  sim::Vec viscous, coulomb;         // joint friction
  FaultInjection faults;
  AdapterModel adapter;
  bool torqueEnabled = false;        // start with torque on (a host died mid-run)
  // Factory-fresh servos: 57,143 bps (baud register 34) and a 500 µs return
  // delay (250), whatever baudValue / returnDelayValue say.
  bool factory = false;
};

// Transport-free core: packets in, status packets out, at explicit times.
class ServoBusEmulator {
 public:
  // Throws std::invalid_argument for duplicate or invalid IDs and size mismatches.
  explicit ServoBusEmulator(EmulatorConfig config);

  // Advances the joint physics to time t (s, monotonic; earlier t is ignored).
  void advanceTo(double t) noexcept;
  double time() const { return joints_.time(); }

  // Handles one complete, checksum-valid packet received at time t. Appends
  // reply bytes (including injected faults) to `out`; returns true if a reply
  // was produced. `lineBaud` is the rate the line is set to (0 = matches).
  bool handle(const proto::Packet& packet, double t, std::vector<std::uint8_t>& out,
              double lineBaud = 0);
  // A frame with a bad checksum addressed to `id` arrived: the servo answers
  // with the checksum error bit.
  bool handleChecksumError(std::uint8_t id, double t, std::vector<std::uint8_t>& out,
                           double lineBaud = 0);

  // Test and fault-injection access.
  int indexOf(std::uint8_t id) const;  // -1 when absent
  std::uint8_t reg8(std::uint8_t id, std::uint8_t address) const;
  std::uint16_t reg16(std::uint8_t id, std::uint8_t address) const;
  void forceErrorBits(std::uint8_t id, std::uint8_t bits);  // OR'ed into every status
  void setTemperature(std::uint8_t id, std::uint8_t celsius);
  void setVoltage(std::uint8_t id, std::uint8_t decivolts);
  FaultInjection& faults() { return faults_; }
  sim::ServoJoints& joints() { return joints_; }
  const sim::ServoJoints& joints() const { return joints_; }
  // The return delay (s) and baud (bps) of the servo answering `id`.
  double returnDelay(std::uint8_t id) const;
  double baud(std::uint8_t id) const;
  // Every servo's current id (changes with WRITE to address 3).
  std::vector<std::uint8_t> ids() const;
  std::uint64_t packetsHandled() const { return packets_; }
  // WRITEs (or SYNC_WRITE parts) that changed an EEPROM entry of a servo.
  std::uint64_t eepromWrites(std::uint8_t id) const;
  std::uint64_t torqueWrites(std::uint8_t id) const;
  // Adds or removes a silent servo / a servo whose torque cannot be switched off.
  void setSilent(std::uint8_t id, bool silent);
  void setStuckTorque(std::uint8_t id, bool stuck);

 private:
  struct Servo {
    std::array<std::uint8_t, kControlTableSize> table{};
    std::optional<std::pair<std::uint8_t, std::vector<std::uint8_t>>> registered;
    std::uint8_t forced = 0;
    std::uint8_t latched = 0;  // overload stays set until torque limit/enable is rewritten
    double stallTime = 0;
    ServoModel model = ServoModel::rx28;
    std::uint64_t eepromWrites = 0, torqueWrites = 0;
    bool silent = false, stuckTorque = false;
  };
  void factoryDefaults(Servo& s, std::uint8_t id);
  std::uint16_t get16(const Servo& s, std::uint8_t a) const;
  void refreshPresent(int i);
  std::uint8_t conditionBits(int i) const;
  std::uint8_t applyWrite(int i, std::uint8_t address, std::span<const std::uint8_t> data);
  void applySettings(int i);
  void reply(int i, std::uint8_t extraError, std::span<const std::uint8_t> params,
             std::vector<std::uint8_t>& out);
  bool understands(int i, double lineBaud) const;

  EmulatorConfig config_;
  std::vector<Servo> servos_;
  sim::ServoJoints joints_;
  FaultInjection faults_;
  std::mt19937_64 rng_;
  std::uint64_t packets_ = 0;
};

// An in-process wire between a Bus and a ServoBusEmulator with a virtual
// clock: the request's wire time, the return delay and the reply's wire time
// advance the clock, as does waiting for a reply that never comes. No threads:
// deterministic for a seed. For tests and benchmarks of the driver logic.
class LoopbackTransport final : public ByteStream {
 public:
  LoopbackTransport(ServoBusEmulator& emulator, double bps);
  long write(std::span<const std::uint8_t> bytes) noexcept override;
  long read(std::span<std::uint8_t> buf, std::chrono::microseconds timeout) noexcept override;
  void discardInput() noexcept override { rx_.clear(); }
  double baud() const noexcept override { return baud_; }
  bool setBaud(double bps) noexcept override { baud_ = bps; return true; }
  Clock::time_point now() const noexcept override {
    return Clock::time_point(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t_)));
  }
  // Lets virtual time pass (the control period's idle part).
  void wait(double seconds) noexcept;
  double seconds() const { return t_; }
  // Extra bytes injected straight into the driver's receive side (noise).
  void injectNoise(std::span<const std::uint8_t> bytes);

 private:
  ServoBusEmulator& emu_;
  double baud_;
  double t_ = 0;
  proto::Parser parser_;
  std::deque<std::uint8_t> rx_;
  std::vector<std::uint8_t> out_;
};

// The emulator serving a pseudo-terminal in real time on its own thread.
class PtyEmulator {
 public:
  // Creates the pty; when `linkPath` is non-empty a symlink to the slave is
  // made there (an existing symlink is replaced; any other file is an error).
  // Throws TransportError / std::invalid_argument.
  PtyEmulator(EmulatorConfig config, const std::string& linkPath = {});
  ~PtyEmulator();
  PtyEmulator(const PtyEmulator&) = delete;
  PtyEmulator& operator=(const PtyEmulator&) = delete;

  void start();
  void stop();
  // The path a driver opens: the symlink if one was made, else the pty slave.
  const std::string& path() const { return linkPath_.empty() ? pty_.slavePath() : linkPath_; }
  const std::string& slavePath() const { return pty_.slavePath(); }
  // Runs fn with the emulator core locked (tests, fault injection).
  void withCore(const std::function<void(ServoBusEmulator&)>& fn);
  std::uint64_t bytesReceived() const { return bytesIn_.load(); }

 private:
  void loop();
  double now() const;
  PtyPair pty_;
  std::string linkPath_;
  AdapterModel adapter_;
  ServoBusEmulator core_;
  std::mutex mutex_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> bytesIn_{0};
  Clock::time_point t0_;
};

// `labctl hw emulate --link PATH [--baud B] [--ids 1,2,3] [--model rx28]
//  [--return-delay US] [--drop P] [--bad-checksum P] [--garbage P] [--seed N]`:
// serves until SIGINT/SIGTERM. Returns the process exit code.
int runEmulatorCommand(int argc, char** argv);

}  // namespace rl::hw
