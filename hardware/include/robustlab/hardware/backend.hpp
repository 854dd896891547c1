// The hardware backend as the server uses it (`labd --hardware PATH`): one
// serial port (a real adapter, or an emulator's link), one arm, and at most
// one run owning it at a time.
//
//   auto plant = hw.lease(runId, controllerCommandKind, Ts);  // HardwareBusy if taken
//   plant->beginApproach(q0); while (!plant->approachStep().done) …;  // phase "moving_to_start"
//   plant->start();                                            // time 0 of the run
//   plant->step(command) …                                     // the run
//   plant->finishRun(); plant->stats();                        // saturation, overruns
//   hw.clientDisconnected() / clientReconnected()              // WebSocket client of the run
//   hw.emergencyStop(who)                                      // endpoint and dashboard button
//   hw.status()                                                // JSON for the dashboard
//
// Two implementations: LocalHardwareBackend drives the bus in this process
// (local_backend.hpp); DriverHardwareBackend (driver.hpp) runs it in a
// separate driver process that labd starts and talks to over a local socket,
// so that the arm is brought to a safe state when labd dies by any signal.
#pragma once

#include "robustlab/hardware/arm.hpp"

#include <nlohmann/json.hpp>

#include <memory>
#include <string>

namespace rl::hw {

class HardwareBusy : public HardwareError {
 public:
  using HardwareError::HardwareError;
};

// The plant of one run on the arm. reset() is the blocking form of the
// phases (approach q0, then start); labd calls the phases itself.
class HardwarePlant : public sim::Plant {
 public:
  bool measuresItself() const override { return true; }
  // Torque on and the start of the smooth move to q0. Throws HardwareError
  // (q0 outside the limits, torque not confirmed on, the arm not answering).
  virtual void beginApproach(sim::CVecRef q0) = 0;
  // One ~20 ms step of the move; done / failed / progress.
  virtual ApproachStatus approachStep() noexcept = 0;
  // Time 0 of the run. Throws HardwareError when torque is off meanwhile.
  virtual void start() = 0;
  // Closes open saturation/overrun episodes (their events are then polled).
  virtual void finishRun() noexcept = 0;
  virtual RunStats stats() const = 0;
  virtual bool estopped() const = 0;
  // The arm's events from `cursor` on (the driver process forwards them).
  virtual std::size_t eventsFrom(std::size_t& cursor, std::span<ArmEvent> out) const noexcept {
    (void)cursor;
    (void)out;
    return 0;
  }
  void reset(sim::CVecRef q0, sim::CVecRef qd0) override;
};

class HardwareBackend {
 public:
  virtual ~HardwareBackend() = default;
  // The plant for one run. Throws HardwareBusy naming the run that owns the
  // arm, or HardwareError when the arm is not ready (disconnected, a servo
  // not answering, torque not confirmed off).
  virtual std::unique_ptr<HardwarePlant> lease(const std::string& runId, sim::CommandKind command,
                                               double controlPeriod) = 0;
  virtual bool busy() const = 0;
  virtual std::string owner() const = 0;
  // Torque off on every servo at once (and the owning run's plant faults).
  // `who` names the person or client ("127.0.0.1 (local user)").
  virtual void emergencyStop(const std::string& who) noexcept = 0;
  virtual void clientDisconnected() noexcept = 0;
  virtual void clientReconnected() noexcept = 0;
  // {"backend": "hardware", "port", "arm", "state", "owner", "phase",
  //  "torque_off" (every servo read back off), "torque": ["on"|"off"|"unknown"…],
  //  "servos": [...], "holding", "health": {...}, "events": [...last 20...],
  //  "warnings": [...], "hint", "last_estop"}
  virtual nlohmann::json status() const = 0;
  virtual const ArmConfig& config() const = 0;
};

nlohmann::json toJson(const BusHealth& h);

}  // namespace rl::hw
