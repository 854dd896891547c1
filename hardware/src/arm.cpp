#include "robustlab/hardware/arm.hpp"

#include <algorithm>
#include <cmath>

namespace rl::hw {

// --- plant ------------------------------------------------------------------

ArmPlant::ArmPlant(Bus& bus, ArmConfig config, ArmPlantOptions options, Pacer* pacer)
    : bus_(bus), config_(std::move(config)), options_(options), pacer_(pacer ? pacer : &realPacer_),
      supervisor_({config_.holdDeadline, config_.torqueOffDeadline}) {
  config_.validate();
  if (!(options_.controlPeriod > 0)) throw HardwareError("arm: control period must be > 0");
  if (!(options_.approachPeriod > 0)) throw HardwareError("arm: approach period must be > 0");
  n_ = config_.dof();
  q_ = qd_ = applied_ = limit_ = goal_ = kp_ = sim::Vec::Zero(n_);
  stats_.dof = n_;
  for (int i = 0; i < n_; ++i) {
    const auto& j = config_.joints[static_cast<std::size_t>(i)];
    ids_.push_back(j.id);
    kp_[i] = j.kp;
    limit_[i] = j.effectiveTorqueLimit();
    torque_[static_cast<std::size_t>(i)].store(static_cast<std::uint8_t>(TorqueState::unknown));
  }
  // 1. Torque off first: the servos may still hold the goal of a host that
  //    died. Believed only when read back.
  signalSlot_ = registerSignalTorqueOff(bus_.stream().nativeHandle());
  if (!torqueOffLocked()) {
    std::string which;
    const auto st = torqueStates();
    for (int i = 0; i < n_; ++i)
      if (st[static_cast<std::size_t>(i)] != TorqueState::off)
        which += (which.empty() ? "" : ", ") + std::string("servo ID ") + std::to_string(ids_[static_cast<std::size_t>(i)]) +
                 " (joint " + config_.joints[static_cast<std::size_t>(i)].name + ": " +
                 (st[static_cast<std::size_t>(i)] == TorqueState::on ? "still on" : "no answer") + ")";
    unregisterSignalTorqueOff(signalSlot_);
    throw HardwareError("arm: torque off is not confirmed for " + which);
  }
  // 2. Every configured servo answers with the configured model.
  for (int i = 0; i < n_; ++i) {
    const auto& j = config_.joints[static_cast<std::size_t>(i)];
    std::uint16_t model = 0;
    const Reply r = bus_.read16(j.id, addr::model_number, model);
    if (!r.ok() || model != modelNumber(j.model)) {
      unregisterSignalTorqueOff(signalSlot_);
      if (!r.ok())
        throw HardwareError("arm: servo ID " + std::to_string(j.id) + " (joint " + j.name + ") does not answer: " +
                            rl::hw::toString(r.status));
      throw HardwareError("arm: servo ID " + std::to_string(j.id) + " (joint " + j.name + ") is model " +
                          std::to_string(model) + ", the config says " + std::string(rl::hw::toString(j.model)));
    }
  }
  // 3. Configure, 4. goal = present position while the torque is still off,
  //    so that switching it on does not jump to a stale goal.
  try {
    if (options_.configureServos) configure();
    if (!readState()) throw HardwareError("arm: cannot read the servos' positions");
    goal_ = q_;
    if (!writeGoals(goal_)) throw HardwareError("arm: cannot write the hold goals");
  } catch (...) {
    unregisterSignalTorqueOff(signalSlot_);
    throw;
  }
}

void ArmPlant::configure() {
  for (int i = 0; i < n_; ++i) {
    const auto& j = config_.joints[static_cast<std::size_t>(i)];
    const std::string who = "servo ID " + std::to_string(j.id) + " (joint " + j.name + ")";
    // EEPROM (5..15: return delay, CW/CCW angle limits, max torque): read,
    // and write only what differs — EEPROM cells wear out.
    std::uint8_t e[11] = {};
    Reply r = bus_.read(j.id, addr::return_delay, e);
    if (!r.ok()) throw HardwareError("arm: cannot read the settings of " + who + ": " + rl::hw::toString(r.status));
    const auto [cw, ccw] = config_.angleLimitTicks(i);
    const int maxTorque = config_.torqueLimitRegister(i);
    auto get16 = [&](int off) { return e[off] | (e[off + 1] << 8); };
    bool ok = true;
    if (e[0] != config_.returnDelayUs / 2)
      ok = ok && bus_.write8(j.id, addr::return_delay, static_cast<std::uint8_t>(config_.returnDelayUs / 2)).ok();
    if (get16(1) != cw || get16(3) != ccw) {
      const std::uint8_t lim[4] = {static_cast<std::uint8_t>(cw & 0xFF), static_cast<std::uint8_t>(cw >> 8),
                                   static_cast<std::uint8_t>(ccw & 0xFF), static_cast<std::uint8_t>(ccw >> 8)};
      ok = ok && bus_.write(j.id, addr::cw_angle_limit, lim).ok();
    }
    if (get16(9) != maxTorque) ok = ok && bus_.write16(j.id, addr::max_torque, static_cast<std::uint16_t>(maxTorque)).ok();
    // RAM: compliance, moving speed, torque limit.
    const std::uint8_t margins[2] = {static_cast<std::uint8_t>(j.complianceMargin),
                                     static_cast<std::uint8_t>(j.complianceMargin)};
    const std::uint8_t slopes[2] = {static_cast<std::uint8_t>(j.complianceSlope),
                                    static_cast<std::uint8_t>(j.complianceSlope)};
    ok = ok && bus_.write(j.id, addr::cw_compliance_margin, margins).ok();
    ok = ok && bus_.write(j.id, addr::cw_compliance_slope, slopes).ok();
    const std::uint16_t ms =
        config_.speedLimitMode == "servo" ? units::radPerSecToMovingSpeed(j.maxSpeed).value_or(0) : 0;
    ok = ok && bus_.write16(j.id, addr::moving_speed, ms).ok();
    ok = ok && bus_.write16(j.id, addr::torque_limit, static_cast<std::uint16_t>(maxTorque)).ok();
    if (!ok) throw HardwareError("arm: cannot configure " + who);
  }
  bus_.config().returnDelay = config_.returnDelayUs * 1e-6;
}

ArmPlant::~ArmPlant() {
  // Wait for a watchdog pass in progress, then torque off.
  for (int k = 0; k < 1000 && !acquire(); ++k) std::this_thread::sleep_for(std::chrono::microseconds(100));
  closeEpisodesLocked();
  torqueOffLocked();
  release();
  unregisterSignalTorqueOff(signalSlot_);
}

std::vector<std::string> ArmPlant::jointNames() const {
  std::vector<std::string> out;
  for (const auto& j : config_.joints) out.push_back(j.name);
  return out;
}

bool ArmPlant::acquire() noexcept {
  bool expected = false;
  return busy_.compare_exchange_strong(expected, true, std::memory_order_acquire);
}

void ArmPlant::acquireWait() noexcept {
  while (!acquire()) std::this_thread::sleep_for(std::chrono::microseconds(50));
}

void ArmPlant::log(EventKind k, int joint, double value, double limit, double duration, std::uint8_t what) noexcept {
  while (logLock_.test_and_set(std::memory_order_acquire)) {
  }
  const std::size_t n = eventTotal_.load(std::memory_order_relaxed);
  events_[n % kEventCap] = ArmEvent{t_, k, joint, value, limit, duration, what};
  eventTotal_.store(n + 1, std::memory_order_release);
  logLock_.clear(std::memory_order_release);
}

std::vector<ArmEvent> ArmPlant::events() const {
  std::vector<ArmEvent> out;
  out.reserve(kEventCap);
  while (logLock_.test_and_set(std::memory_order_acquire)) {
  }
  const std::size_t n = eventTotal_.load(std::memory_order_acquire);
  const std::size_t first = n > kEventCap ? n - kEventCap : 0;
  for (std::size_t i = first; i < n; ++i) out.push_back(events_[i % kEventCap]);
  logLock_.clear(std::memory_order_release);
  return out;
}

std::size_t ArmPlant::eventsFrom(std::size_t& cursor, std::span<ArmEvent> out) const noexcept {
  while (logLock_.test_and_set(std::memory_order_acquire)) {
  }
  const std::size_t n = eventTotal_.load(std::memory_order_acquire);
  if (n > kEventCap && cursor < n - kEventCap) cursor = n - kEventCap;
  std::size_t k = 0;
  while (cursor < n && k < out.size()) out[k++] = events_[cursor++ % kEventCap];
  logLock_.clear(std::memory_order_release);
  return k;
}

std::size_t ArmPlant::pollEvents(std::span<sim::PlantEvent> out) noexcept {
  while (logLock_.test_and_set(std::memory_order_acquire)) {
  }
  const std::size_t n = eventTotal_.load(std::memory_order_acquire);
  if (n > kEventCap && polled_ < n - kEventCap) polled_ = n - kEventCap;  // overwritten: lost
  std::size_t k = 0;
  while (polled_ < n && k < out.size()) {
    out[k++] = toPlantEvent(events_[polled_ % kEventCap]);
    ++polled_;
  }
  logLock_.clear(std::memory_order_release);
  return k;
}

BusHealth ArmPlant::health() const {
  BusHealth h = health_;
  h.bus = bus_.stats();
  return h;
}

RunStats ArmPlant::stats() const { return stats_; }

bool ArmPlant::torqueIsOff() const noexcept {
  for (int i = 0; i < n_; ++i)
    if (torque_[static_cast<std::size_t>(i)].load() != static_cast<std::uint8_t>(TorqueState::off)) return false;
  return true;
}

std::array<TorqueState, kMaxJoints> ArmPlant::torqueStates() const noexcept {
  std::array<TorqueState, kMaxJoints> out{};
  for (int i = 0; i < n_; ++i) out[static_cast<std::size_t>(i)] = static_cast<TorqueState>(torque_[static_cast<std::size_t>(i)].load());
  return out;
}

bool ArmPlant::torqueOffLocked() noexcept {
  std::array<TorqueState, kMaxJoints> st{};
  const bool all = torqueOffVerified(bus_, ids_, {st.data(), static_cast<std::size_t>(n_)});
  const bool wasEnabled = !disabled_.exchange(true);
  for (int i = 0; i < n_; ++i) {
    const auto s = static_cast<std::size_t>(i);
    torque_[s].store(static_cast<std::uint8_t>(st[s]));
    if (st[s] != TorqueState::off) log(EventKind::torque_off_unconfirmed, i, static_cast<double>(st[s]), 0);
  }
  if (all && wasEnabled) log(EventKind::torque_off, -1, 0, 0);
  holdActive_.store(false);
  if (phase_.load() != ArmPhase::idle) phase_.store(ArmPhase::stopped);
  return all;
}

bool ArmPlant::torqueOff() noexcept {
  for (int k = 0; k < 4000 && !acquire(); ++k) std::this_thread::sleep_for(std::chrono::microseconds(50));
  closeEpisodesLocked();
  const bool ok = torqueOffLocked();
  release();
  return ok;
}

bool ArmPlant::writeGoals(const sim::Vec& goals) noexcept {
  for (int i = 0; i < n_; ++i) {
    const int tick = std::clamp(config_.jointToTick(i, goals[i]), 0, units::kMaxTick);
    syncData_[static_cast<std::size_t>(2 * i)] = static_cast<std::uint8_t>(tick & 0xFF);
    syncData_[static_cast<std::size_t>(2 * i + 1)] = static_cast<std::uint8_t>((tick >> 8) & 0xFF);
  }
  return bus_.syncWrite(addr::goal_position, 2, ids_, {syncData_.data(), static_cast<std::size_t>(2 * n_)}).ok();
}

void ArmPlant::holdLocked() noexcept {
  readState();
  goal_ = q_;
  writeGoals(goal_);
  holdActive_.store(true);
  if (phase_.load() == ArmPhase::running || phase_.load() == ArmPhase::approaching) phase_.store(ArmPhase::holding);
  log(EventKind::hold, -1, 0, 0);
}

void ArmPlant::start() {
  acquireWait();
  if (disabled_.load() || faulted_.load()) {
    release();
    throw HardwareError("arm: cannot start: torque is off");
  }
  // The goal stays where the approach left it (q(0)).
  for (int i = 0; i < n_; ++i) applied_[i] = std::clamp(kp_[i] * (goal_[i] - q_[i]), -limit_[i], limit_[i]);
  stats_ = RunStats{};
  stats_.dof = n_;
  satActive_.fill(false);
  overrunActive_ = false;
  t0_ = pacer_->now();
  lastGoodRead_ = t0_;
  t_ = 0;
  k_ = 0;
  approaching_.store(false);
  phase_.store(holdActive_.load() ? ArmPhase::holding : ArmPhase::running);
  started_.store(true);
  release();
}

void ArmPlant::reset(sim::CVecRef q0, sim::CVecRef) {
  beginApproach(q0);
  for (;;) {
    const ApproachStatus s = approachStep();
    if (s.done) break;
    if (s.failed) {
      torqueOff();
      throw HardwareError("arm: could not reach the start position: joint " +
                          (s.joint >= 0 ? config_.joints[static_cast<std::size_t>(s.joint)].name : std::string("?")) +
                          " is " + std::to_string(s.distance) + " rad away");
    }
  }
  start();
}

void ArmPlant::finishRun() noexcept {
  acquireWait();
  closeEpisodesLocked();
  release();
}

bool ArmPlant::moveTo(sim::CVecRef q, double speed, double timeout) {
  if (q.size() != n_) throw HardwareError("arm: moveTo needs " + std::to_string(n_) + " joint angles");
  if (!(speed > 0 && speed <= 3)) throw HardwareError("arm: moveTo speed must be in (0, 3] rad/s");
  const double saved = config_.approachSpeed, savedTimeout = config_.approachTimeout;
  config_.approachSpeed = speed;
  config_.approachTimeout = std::max(0.1, timeout);
  bool arrived = false;
  try {
    beginApproach(q);
    for (;;) {
      const ApproachStatus s = approachStep();
      if (s.done || s.failed) {
        arrived = s.done;
        break;
      }
    }
  } catch (...) {
    config_.approachSpeed = saved;
    config_.approachTimeout = savedTimeout;
    throw;
  }
  config_.approachSpeed = saved;
  config_.approachTimeout = savedTimeout;
  if (phase_.load() == ArmPhase::approaching) phase_.store(ArmPhase::idle);
  return arrived;
}

void ArmPlant::emergencyStop() noexcept {
  estop_.store(true);
  for (int k = 0; k < 4000 && !acquire(); ++k) std::this_thread::sleep_for(std::chrono::microseconds(50));
  log(EventKind::emergency_stop, -1, 0, 0);
  closeEpisodesLocked();
  torqueOffLocked();
  cause_.store("emergency stop: torque off");
  faulted_.store(true);
  release();
}

bool ArmPlant::hostLost() noexcept {
  for (int k = 0; k < 4000 && !acquire(); ++k) std::this_thread::sleep_for(std::chrono::microseconds(50));
  log(EventKind::host_lost, -1, 0, 0);
  closeEpisodesLocked();
  cause_.store("the driver lost labd: hold, then torque off");
  faulted_.store(true);
  if (!disabled_.load()) holdLocked();
  release();
  pacer_->sleepUntil(pacer_->now() + config_.hostLostHold);
  acquireWait();
  bool off = torqueOffLocked();
  // Keep trying (each round is a few ms) until 2 s after the loss.
  for (int k = 0; !off && k < 20; ++k) off = torqueOffLocked();
  release();
  return off;
}

void ArmPlant::clientDisconnected() noexcept { pendingClient_.store(-1); }
void ArmPlant::clientReconnected() noexcept { pendingClient_.store(+1); }

void ArmPlant::serviceSafety() noexcept {
  const double now = pacer_->now();
  const int pc = pendingClient_.exchange(0);
  if (pc < 0) supervisor_.clientDisconnected(now);
  if (pc > 0) supervisor_.clientReconnected(now);
  const SafetyAction a = supervisor_.poll(now);
  // A run stepping the plant carries the requests out at its next step.
  const bool stepping = now - lastStep_.load() < 2.0 * options_.controlPeriod + 0.02;
  switch (a) {
    case SafetyAction::none:
      return;
    case SafetyAction::hold:
      holdRequest_.store(true);
      if (!stepping && !disabled_.load()) {
        while (!acquire()) std::this_thread::yield();
        if (!holdActive_.load()) holdLocked();
        release();
      }
      return;
    case SafetyAction::resume:
      while (!acquire()) std::this_thread::yield();
      holdRequest_.store(false);
      holdActive_.store(false);
      if (phase_.load() == ArmPhase::holding) phase_.store(approaching_.load() ? ArmPhase::approaching : ArmPhase::running);
      log(EventKind::resume, -1, 0, 0);
      release();
      return;
    case SafetyAction::torque_off:
      torqueOffRequest_.store(true);
      holdRequest_.store(false);
      if (!stepping) {
        while (!acquire()) std::this_thread::yield();
        closeEpisodesLocked();
        torqueOffLocked();
        cause_.store("client disconnected: torque off after the deadline");
        faulted_.store(true);
        release();
      }
      return;
  }
}

Watchdog::Watchdog(ArmPlant& plant, std::chrono::milliseconds period)
    : plant_(plant), period_(period), thread_([this] {
        while (running_.load()) {
          plant_.serviceSafety();
          std::this_thread::sleep_for(period_);
        }
      }) {}

Watchdog::~Watchdog() {
  running_.store(false);
  if (thread_.joinable()) thread_.join();
}

}  // namespace rl::hw
