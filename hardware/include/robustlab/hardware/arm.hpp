// The real-arm backend: an rl::sim::Plant over a Dynamixel bus (the COOL arm's
// 1R/4R/7R on RX-28s by default), with its safety supervision.
//
// Lifecycle of a run on the arm:
//   ArmPlant(bus, config)  torque off on every servo, read back (a servo not
//                          confirmed off is named in the HardwareError);
//                          models checked; the servos' angle limits, max
//                          torque and return delay written only where they
//                          differ (EEPROM wears out), torque limit, compliance
//                          and moving speed written (RAM); goal = present.
//   beginApproach(q0)      torque on (read back), then approachStep() once per
//   approachStep() …       20 ms moves the arm smoothly (minimum-jerk, peak
//                          speed approach_speed) to the preset's q(0) and
//                          reports progress; cancellable between steps.
//   start()                time 0 of the run (the arm is at q(0), torque on).
//   step(command) …        one control period each (below).
//   finishRun()            closes open saturation/overrun episodes.
//   ~ArmPlant()            torque off, read back.
// reset(q0, qd0) does beginApproach + approachStep until done + start in one
// blocking call (for direct users; labd drives the phases itself).
//
// Each step(command) (one control period Ts):
//  1. goal per joint: the command itself (CommandKind::position, the built-in
//     P baseline) or (5.4) q_cmd = τ_c / k_p + q[k] (CommandKind::torque) with
//     τ_c = τ clipped to the joint's torque limit;
//  2. limits SATURATE, never refuse: the goal is clamped to [min, max]; a
//     position goal is slew-limited to max_speed · Ts; a torque that would
//     accelerate a joint already at max_speed is cut to 0. Every saturation
//     episode of a joint is one event with its start, duration and what
//     saturated; the run statistics count saturated steps per joint;
//  3. one SYNC_WRITE of all goals; in the idle part of the period one servo
//     in turn is asked for its load, voltage and temperature (or its torque
//     state when that is unknown);
//  4. wait for the end of the period (real clock, or an injected pacer);
//  5. one READ of position and speed per servo (RX has no BULK_READ);
//  6. measured-state supervision: a position beyond [min − margin, max +
//     margin] or a speed beyond max_speed + margin → hold and stop the run;
//     temperature ≥ temperature_stop, voltage out of range, overload or
//     overheating error bits → torque off and stop the run; temperature ≥
//     temperature_warn → an event; no valid reading for comm_timeout →
//     torque off and stop the run. Each with an event.
// A cycle whose read starts more than 20 % of Ts late, or whose bus time
// exceeds Ts, is an overrun (episodes are events, counted per run).
//
// Torque off (stop(), faults, destructor) writes TORQUE_ENABLE = 0 and reads
// it back from every servo (3 rounds); torqueIsOff() is true only when every
// servo read back 0, and torqueStates() says on/off/unknown per servo.
//
// Disconnect handling (SafetySupervisor): clientDisconnected() → the arm holds
// its present position within holdDeadline (0.1 s) and switches torque off
// after torqueOffDeadline (2 s) unless clientReconnected() comes first. A
// Watchdog thread polls the supervisor every 10 ms so this also holds when no
// run is stepping the plant. emergencyStop() switches torque off at once.
//
// step() never allocates, throws or blocks on locks: the bus is owned through
// an atomic flag shared with the watchdog, and released while the step sleeps.
// While a run is stepping, the watchdog only raises requests that the next
// step carries out (hold: goal = last reading; torque off); when no step has
// run for two periods the watchdog acts on the bus itself.
#pragma once

#include "robustlab/hardware/arm_config.hpp"
#include "robustlab/hardware/bus.hpp"
#include "robustlab/hardware/safety.hpp"
#include "robustlab/hardware/torque.hpp"
#include "robustlab/sim/plant.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

namespace rl::hw {

inline constexpr int kMaxJoints = 8;

enum class EventKind : std::uint8_t {
  saturation,               // a joint's commands saturated (one event per episode, with its duration)
  command_refused_invalid,  // non-finite command: the joint kept its goal
  servo_error,              // a status carried error bits
  communication_failure,    // a read failed after all retries
  communication_timeout,    // no valid reading for commTimeout → torque off
  shutdown_overload,        // overload/overheating error bits → torque off
  overrun,                  // cycles that missed their period (one event per episode)
  position_limit,           // measured position beyond limit + margin → hold, run stopped
  speed_limit,              // measured speed beyond max_speed + margin → hold, run stopped
  temperature_warning,      // temperature ≥ temperature_warn
  temperature_stop,         // temperature ≥ temperature_stop → torque off
  voltage_out_of_range,     // input voltage outside [voltage_min, voltage_max] → torque off
  hold,                     // holding position (client gone, supervision)
  resume,                   // client back
  torque_off,               // every servo read back torque off
  torque_off_unconfirmed,   // a servo did not read back torque off (joint named)
  emergency_stop,
  host_lost,                // the driver lost labd: hold, then torque off
  approach_started,         // moving to the run's start position q(0)
  approach_done,
  approach_failed,          // a joint did not reach q(0) in time (value: its distance, rad)
};
const char* toString(EventKind k);
// Safety events (limits, faults, stops) as opposed to plain plant news.
bool isSafetyEvent(EventKind k);

// What saturated in a step (bit mask).
namespace saturated {
inline constexpr std::uint8_t torque = 1, position = 2, speed = 4;
}
// "torque", "position, speed", …: static text.
const char* saturationText(std::uint8_t mask);
// Why cycles overran (ArmEvent::what of an overrun episode): the reads started
// more than 0.2·Ts after their instant (the operating system woke the driver
// late), or the bus time of the cycle passed Ts (slow or late replies).
namespace overran {
inline constexpr std::uint8_t late_start = 1, long_cycle = 2;
}
// "started late", "bus cycle longer than the period", both: static text.
const char* overrunText(std::uint8_t mask);

// The fault causes a step can return (static texts), indexed so that the
// driver process can send them to labd: faultCause(faultCauseIndex(c)) == c.
int faultCauseIndex(const char* cause) noexcept;
const char* faultCause(int index) noexcept;

struct ArmEvent {
  double t = 0;   // plant time, s (an episode: its start)
  EventKind kind = EventKind::torque_off;
  int joint = -1;
  double value = 0;     // the offending value (rad, rad/s, °C, V, error bits; saturation: steps)
  double limit = 0;     // the limit it broke
  double duration = 0;  // episodes: s
  std::uint8_t what = 0;  // saturation: mask of saturated::*; overrun: mask of overran::*
};

// The event as the run loop collects it (sim::PlantEvent; static texts, no allocation).
sim::PlantEvent toPlantEvent(const ArmEvent& e) noexcept;

struct BusHealth {
  double lastCycle = 0, meanCycle = 0, maxCycle = 0;  // s, write (incl. its wire time) + reads
  long long cycles = 0, overruns = 0;
  BusStats bus;
  std::array<std::uint8_t, kMaxJoints> errorBits{};  // last status error bits per joint
  std::array<double, kMaxJoints> voltage{}, temperature{}, load{};  // last supervision readings (V, °C, fraction)
};

// A run's statistics on the arm.
struct JointRunStats {
  long long saturated = 0;        // steps in which the joint's command saturated
  long long torqueClipped = 0, positionClamped = 0, speedLimited = 0, invalid = 0;
  long long readFailures = 0, retries = 0;
};
struct RunStats {
  long long steps = 0, overruns = 0;
  int dof = 0;
  std::array<JointRunStats, kMaxJoints> joints{};
};
// Whether a run counts as degraded (a joint saturated in more than
// saturation_share of its steps, or overruns above overrun_share).
struct Verdict {
  bool degraded = false;
  std::string reason;
};
Verdict verdictOf(const RunStats& s, const ArmConfig& c);
nlohmann::json toJson(const RunStats& s, const ArmConfig& c);

struct ApproachStatus {
  bool done = false, failed = false;
  double progress = 0;   // 0..1 of the planned move
  double distance = 0;   // rad, largest |q − q(0)|
  int joint = -1;        // the joint furthest away
};

enum class ArmPhase : std::uint8_t { idle, approaching, running, holding, stopped };
const char* toString(ArmPhase p);

struct ArmPlantOptions {
  sim::CommandKind command = sim::CommandKind::torque;
  double controlPeriod = 0.048;
  bool configureServos = true;  // write limits, return delay, compliance, moving speed at start
  double approachPeriod = 0.02; // s per approach step
};

class ArmPlant final : public sim::Plant {
 public:
  ArmPlant(Bus& bus, ArmConfig config, ArmPlantOptions options = {}, Pacer* pacer = nullptr);
  ~ArmPlant() override;
  ArmPlant(const ArmPlant&) = delete;
  ArmPlant& operator=(const ArmPlant&) = delete;

  int dof() const override { return n_; }
  std::vector<std::string> jointNames() const override;
  double controlPeriod() const override { return options_.controlPeriod; }
  // Approach q0 and start (blocking). Throws HardwareError when q0 is outside
  // the limits or cannot be reached, or torque cannot be switched on.
  void reset(sim::CVecRef q0, sim::CVecRef qd0) override;
  sim::PlantStepResult step(sim::CVecRef command) noexcept override;
  double time() const override { return t_; }
  const sim::Vec& q() const override { return q_; }
  const sim::Vec& qd() const override { return qd_; }
  // The torque the goals ask the servos for: k_p (goal − q) clipped to the
  // torque limit (= τ_c under (5.4) when nothing else saturated).
  const sim::Vec& appliedTorque() const override { return applied_; }
  const sim::Vec& torqueLimit() const override { return limit_; }
  bool measuresItself() const override { return true; }
  std::size_t pollEvents(std::span<sim::PlantEvent> out) noexcept override;

  // Phases of a run (see the top of the file).
  void beginApproach(sim::CVecRef q0);
  ApproachStatus approachStep() noexcept;
  void start();
  void finishRun() noexcept;
  ArmPhase phase() const noexcept { return phase_.load(); }

  // Moves to q (within limits) at `speed` rad/s peak; true when it arrived.
  // Not real-time.
  bool moveTo(sim::CVecRef q, double speed = 0.5, double timeout = 10.0);
  // Torque off on every servo, read back; true when all are confirmed off.
  // Safe from any thread.
  bool torqueOff() noexcept;
  void stop() noexcept { torqueOff(); }
  void emergencyStop() noexcept;
  void clientDisconnected() noexcept;
  void clientReconnected() noexcept;
  // The host is gone (the driver lost labd): hold now, torque off after
  // host_lost_hold, read back. Returns whether torque is confirmed off.
  bool hostLost() noexcept;
  // Called by the watchdog (or anyone) periodically.
  void serviceSafety() noexcept;
  // Every servo read back torque off.
  bool torqueIsOff() const noexcept;
  std::array<TorqueState, kMaxJoints> torqueStates() const noexcept;
  bool holding() const noexcept { return holdActive_.load(); }
  bool estopped() const noexcept { return estop_.load(); }

  // Events logged so far (the last kEventCap).
  std::vector<ArmEvent> events() const;
  // Events from index `cursor` on (at most out.size()); advances the cursor.
  std::size_t eventsFrom(std::size_t& cursor, std::span<ArmEvent> out) const noexcept;
  std::size_t eventCount() const noexcept { return eventTotal_.load(); }
  BusHealth health() const;
  RunStats stats() const;
  const ArmConfig& config() const { return config_; }
  const sim::Vec& lastGoal() const { return goal_; }
  // Reads the state now (position, speed). Returns false on bus failure.
  bool readState() noexcept;

  static constexpr std::size_t kEventCap = 512;

 private:
  bool acquire() noexcept;
  void acquireWait() noexcept;
  void release() noexcept { busy_.store(false, std::memory_order_release); }
  void log(EventKind k, int joint, double value, double limit, double duration = 0, std::uint8_t what = 0) noexcept;
  bool writeGoals(const sim::Vec& goals) noexcept;
  bool torqueOffLocked() noexcept;
  void holdLocked() noexcept;
  void computeGoals(sim::CVecRef command) noexcept;
  void trackSaturation(int i, std::uint8_t mask) noexcept;
  void closeEpisodesLocked() noexcept;
  void supervisionRead() noexcept;
  const char* supervise() noexcept;  // fault cause or nullptr
  void configure();
  sim::PlantStepResult faultResult(const char* cause) noexcept;

  Bus& bus_;
  ArmConfig config_;
  ArmPlantOptions options_;
  RealTimePacer realPacer_;
  Pacer* pacer_;
  int n_;
  sim::Vec q_, qd_, applied_, limit_, goal_, kp_;
  std::vector<std::uint8_t> ids_;
  std::array<std::uint8_t, 3 * kMaxJoints> syncData_{};
  double t_ = 0, t0_ = 0, lastGoodRead_ = 0;
  long long k_ = 0;
  std::atomic<bool> busy_{false};
  std::atomic<bool> started_{false};  // start() since the last beginApproach()
  std::atomic<bool> approaching_{false};  // between beginApproach() and start() (or the approach's failure)
  std::atomic<bool> disabled_{true};  // torque switched off by us (stop, fault); cleared by start()
  std::atomic<bool> holdActive_{false};
  std::atomic<bool> estop_{false};
  std::atomic<bool> faulted_{false};
  std::atomic<bool> holdRequest_{false};
  std::atomic<bool> torqueOffRequest_{false};
  std::atomic<double> lastStep_{-1e9};  // pacer time of the last step
  std::atomic<ArmPhase> phase_{ArmPhase::idle};
  std::atomic<const char*> cause_{""};
  SafetySupervisor supervisor_;
  std::atomic<int> pendingClient_{0};  // +1 reconnect, −1 disconnect
  std::array<std::atomic<std::uint8_t>, kMaxJoints> torque_{};  // TorqueState per servo
  // Events: a ring written under the bus (busy_) and read under logLock_.
  std::array<ArmEvent, kEventCap> events_{};
  std::atomic<std::size_t> eventTotal_{0};
  mutable std::atomic_flag logLock_ = ATOMIC_FLAG_INIT;
  std::size_t polled_ = 0;  // pollEvents() cursor
  BusHealth health_;
  RunStats stats_;
  // Saturation episodes per joint.
  std::array<bool, kMaxJoints> satActive_{};
  std::array<double, kMaxJoints> satStart_{};
  std::array<long long, kMaxJoints> satSteps_{};
  std::array<std::uint8_t, kMaxJoints> satMask_{};
  // Overrun episode.
  bool overrunActive_ = false;
  double overrunStart_ = 0;
  long long overrunCycles_ = 0;
  std::uint8_t overrunWhat_ = 0;
  // Supervision.
  int superviseNext_ = 0;
  std::array<bool, kMaxJoints> tempWarned_{};
  // Approach.
  sim::Vec approachFrom_, approachTo_;
  double approachT_ = 0, approachDuration_ = 0, approachStart_ = 0;
  long long approachK_ = 0;
  int signalSlot_ = -1;
};

// A thread that calls plant.serviceSafety() every `period` until destroyed.
class Watchdog {
 public:
  explicit Watchdog(ArmPlant& plant, std::chrono::milliseconds period = std::chrono::milliseconds(10));
  ~Watchdog();

 private:
  ArmPlant& plant_;
  std::chrono::milliseconds period_;
  std::atomic<bool> running_{true};
  std::thread thread_;
};

nlohmann::json toJson(const ArmEvent& e, const ArmConfig* config = nullptr);

}  // namespace rl::hw
