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

bool ArmPlant::readState() noexcept {
  bool allOk = true;
  for (int i = 0; i < n_; ++i) {
    const auto s = static_cast<std::size_t>(i);
    std::uint8_t b[4];
    const auto retriesBefore = bus_.stats().retries;
    const Reply r = bus_.read(ids_[s], addr::present_position, b);
    stats_.joints[s].retries += static_cast<long long>(bus_.stats().retries - retriesBefore);
    if (!r.ok()) {
      allOk = false;
      ++stats_.joints[s].readFailures;
      torque_[s].store(static_cast<std::uint8_t>(TorqueState::unknown));
      log(EventKind::communication_failure, i, static_cast<double>(r.status), 0);
      continue;
    }
    const auto& j = config_.joints[s];
    const int pos = b[0] | (b[1] << 8);
    const std::uint16_t spd = static_cast<std::uint16_t>(b[2] | (b[3] << 8));
    if (pos > units::kMaxTick || spd > 2047) {  // impossible values: not acted on
      allOk = false;
      ++stats_.joints[s].readFailures;
      log(EventKind::communication_failure, i, pos, units::kMaxTick);
      continue;
    }
    q_[i] = config_.tickToJoint(i, pos);
    qd_[i] = j.direction * units::presentSpeedToRadPerSec(spd);
    if (r.error != health_.errorBits[s] && r.error) log(EventKind::servo_error, i, r.error, 0);
    health_.errorBits[s] = r.error;
  }
  return allOk;
}

// One servo per cycle, in the idle part of the period: load, voltage and
// temperature (40..43), or TORQUE_ENABLE when its state is unknown.
void ArmPlant::supervisionRead() noexcept {
  const int i = superviseNext_;
  superviseNext_ = (superviseNext_ + 1) % n_;
  const auto s = static_cast<std::size_t>(i);
  if (torque_[s].load() == static_cast<std::uint8_t>(TorqueState::unknown)) {
    std::uint8_t v = 0;
    if (bus_.read8(ids_[s], addr::torque_enable, v).ok())
      torque_[s].store(static_cast<std::uint8_t>(v ? TorqueState::on : TorqueState::off));
    return;
  }
  std::uint8_t b[4];
  if (!bus_.read(ids_[s], addr::present_load, b).ok()) return;
  const auto& j = config_.joints[s];
  health_.load[s] = j.direction * units::presentLoadToFraction(static_cast<std::uint16_t>(b[0] | (b[1] << 8)));
  health_.voltage[s] = b[2] * 0.1;
  health_.temperature[s] = b[3];
}

const char* ArmPlant::supervise() noexcept {
  for (int i = 0; i < n_; ++i) {
    const auto s = static_cast<std::size_t>(i);
    const auto& j = config_.joints[s];
    if (q_[i] < j.min - config_.positionMargin || q_[i] > j.max + config_.positionMargin) {
      log(EventKind::position_limit, i, q_[i], q_[i] < j.min ? j.min - config_.positionMargin : j.max + config_.positionMargin);
      holdLocked();
      return "a joint went beyond its position limit: holding, run stopped (see the events)";
    }
    if (std::abs(qd_[i]) > j.maxSpeed + config_.speedMargin) {
      log(EventKind::speed_limit, i, qd_[i], j.maxSpeed + config_.speedMargin);
      holdLocked();
      return "a joint moved faster than its speed limit: holding, run stopped (see the events)";
    }
    const double temp = health_.temperature[s], volt = health_.voltage[s];
    if (temp >= config_.temperatureStop) {
      log(EventKind::temperature_stop, i, temp, config_.temperatureStop);
      torqueOffLocked();
      return "a servo is too hot: torque off, run stopped (see the events)";
    }
    if (temp >= config_.temperatureWarn && !tempWarned_[s]) {
      tempWarned_[s] = true;
      log(EventKind::temperature_warning, i, temp, config_.temperatureWarn);
    } else if (temp < config_.temperatureWarn - 2) {
      tempWarned_[s] = false;
    }
    if (volt > 0 && (volt < config_.voltageMin || volt > config_.voltageMax)) {
      log(EventKind::voltage_out_of_range, i, volt, volt < config_.voltageMin ? config_.voltageMin : config_.voltageMax);
      torqueOffLocked();
      return "servo supply voltage out of range: torque off, run stopped (see the events)";
    }
  }
  return nullptr;
}

// --- phases -----------------------------------------------------------------

void ArmPlant::beginApproach(sim::CVecRef q0) {
  if (q0.size() != n_) throw HardwareError("arm: the start position needs " + std::to_string(n_) + " joint angles");
  for (int i = 0; i < n_; ++i) {
    const auto& j = config_.joints[static_cast<std::size_t>(i)];
    if (!(q0[i] >= j.min && q0[i] <= j.max))
      throw HardwareError("arm: the start position " + std::to_string(q0[i]) + " rad of joint " + j.name +
                          " is outside its limits [" + std::to_string(j.min) + ", " + std::to_string(j.max) + "] rad");
  }
  acquireWait();
  started_.store(false);
  faulted_.store(false);
  estop_.store(false);
  holdRequest_.store(false);
  torqueOffRequest_.store(false);
  cause_.store("");
  supervisor_.rearm();
  if (!readState()) {
    release();
    throw HardwareError("arm: cannot read the servos' positions before moving to the start position");
  }
  goal_ = q_;
  writeGoals(goal_);
  std::array<TorqueState, kMaxJoints> st{};
  const bool on = torqueOnVerified(bus_, ids_, {st.data(), static_cast<std::size_t>(n_)});
  for (int i = 0; i < n_; ++i) torque_[static_cast<std::size_t>(i)].store(static_cast<std::uint8_t>(st[static_cast<std::size_t>(i)]));
  if (!on) {
    std::string which;
    for (int i = 0; i < n_; ++i)
      if (st[static_cast<std::size_t>(i)] != TorqueState::on) which += (which.empty() ? "" : ", ") + std::to_string(ids_[static_cast<std::size_t>(i)]);
    torqueOffLocked();
    release();
    throw HardwareError("arm: torque on is not confirmed for servo ID " + which);
  }
  disabled_.store(false);
  holdActive_.store(false);
  approachFrom_ = q_;
  approachTo_ = q0;
  // Minimum-jerk profile: peak speed 1.875 × the mean speed.
  const double dist = (approachTo_ - approachFrom_).cwiseAbs().maxCoeff();
  approachDuration_ = std::max(0.2, 1.875 * dist / config_.approachSpeed);
  approachStart_ = pacer_->now();
  lastGoodRead_ = approachStart_;
  approachK_ = 0;
  approaching_.store(true);
  phase_.store(ArmPhase::approaching);
  log(EventKind::approach_started, -1, dist, approachDuration_);
  release();
}

ApproachStatus ArmPlant::approachStep() noexcept {
  ApproachStatus st;
  if (!approaching_.load()) {
    st.failed = true;
    return st;
  }
  const double Ta = options_.approachPeriod;
  acquireWait();
  if (disabled_.load() || faulted_.load() || torqueOffRequest_.load()) {
    if (torqueOffRequest_.load()) torqueOffLocked();
    approaching_.store(false);
    release();
    st.failed = true;
    return st;
  }
  if (holdActive_.load() || holdRequest_.load()) {
    // Holding (the last client left): the move waits where it is, its
    // profile paused, until the client is back (resume) or the deadline
    // switches torque off (then it fails above).
    if (!holdActive_.load()) holdLocked();
    release();
    approachStart_ += Ta;
    pacer_->sleepUntil(approachStart_ + static_cast<double>(approachK_) * Ta);
    acquireWait();
    if (readState()) lastGoodRead_ = pacer_->now();
    release();
    st.progress = std::clamp(static_cast<double>(approachK_) * Ta / approachDuration_, 0.0, 1.0);
    return st;
  }
  const double t = static_cast<double>(approachK_ + 1) * Ta;
  const double s = std::clamp(t / approachDuration_, 0.0, 1.0);
  const double p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
  goal_ = approachFrom_ + p * (approachTo_ - approachFrom_);
  writeGoals(goal_);
  release();
  ++approachK_;
  pacer_->sleepUntil(approachStart_ + static_cast<double>(approachK_) * Ta);
  acquireWait();
  const bool read = readState();
  const double now = pacer_->now();
  if (read) lastGoodRead_ = now;
  std::uint8_t severe = 0;
  for (int i = 0; i < n_; ++i)
    severe |= health_.errorBits[static_cast<std::size_t>(i)] & (proto::err::overload | proto::err::overheating);
  st.progress = s;
  for (int i = 0; i < n_; ++i) {
    const double d = std::abs(q_[i] - approachTo_[i]);
    if (d >= st.distance) {
      st.distance = d;
      st.joint = i;
    }
  }
  if (severe || (!read && now - lastGoodRead_ > config_.commTimeout)) {
    log(severe ? EventKind::shutdown_overload : EventKind::communication_timeout, -1, severe, 0);
    torqueOffLocked();
    faulted_.store(true);
    approaching_.store(false);
    st.failed = true;
  } else if (s >= 1.0 && st.distance <= config_.approachTolerance) {
    st.done = true;
    log(EventKind::approach_done, st.joint, st.distance, config_.approachTolerance, t);
  } else if (t > approachDuration_ + config_.approachTimeout) {
    st.failed = true;
    approaching_.store(false);
    log(EventKind::approach_failed, st.joint, st.distance, config_.approachTolerance, t);
    holdLocked();
  }
  release();
  return st;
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

// --- the control step -------------------------------------------------------

void ArmPlant::trackSaturation(int i, std::uint8_t mask) noexcept {
  const auto s = static_cast<std::size_t>(i);
  auto& js = stats_.joints[s];
  if (mask) {
    ++js.saturated;
    if (mask & saturated::torque) ++js.torqueClipped;
    if (mask & saturated::position) ++js.positionClamped;
    if (mask & saturated::speed) ++js.speedLimited;
    if (!satActive_[s]) {
      satActive_[s] = true;
      satStart_[s] = t_;
      satSteps_[s] = 0;
      satMask_[s] = 0;
    }
    ++satSteps_[s];
    satMask_[s] |= mask;
  } else if (satActive_[s]) {
    satActive_[s] = false;
    const double start = satStart_[s];
    const double saved = t_;
    t_ = start;
    log(EventKind::saturation, i, static_cast<double>(satSteps_[s]), 0, saved - start, satMask_[s]);
    t_ = saved;
  }
}

void ArmPlant::closeEpisodesLocked() noexcept {
  const double saved = t_;
  for (int i = 0; i < n_; ++i) {
    const auto s = static_cast<std::size_t>(i);
    if (!satActive_[s]) continue;
    satActive_[s] = false;
    t_ = satStart_[s];
    log(EventKind::saturation, i, static_cast<double>(satSteps_[s]), 0, saved - satStart_[s], satMask_[s]);
  }
  if (overrunActive_) {
    overrunActive_ = false;
    t_ = overrunStart_;
    log(EventKind::overrun, -1, static_cast<double>(overrunCycles_), options_.controlPeriod, saved - overrunStart_);
  }
  t_ = saved;
}

void ArmPlant::computeGoals(sim::CVecRef command) noexcept {
  const double Ts = options_.controlPeriod;
  const bool torqueMode = options_.command == sim::CommandKind::torque;
  for (int i = 0; i < n_; ++i) {
    const auto s = static_cast<std::size_t>(i);
    const auto& j = config_.joints[s];
    std::uint8_t mask = 0;
    double g;
    if (!std::isfinite(command[i])) {
      ++stats_.joints[s].invalid;
      log(EventKind::command_refused_invalid, i, command[i], 0);
      trackSaturation(i, 0);
      continue;  // the joint keeps its goal
    }
    if (torqueMode) {
      double tau = command[i];
      if (tau > limit_[i] || tau < -limit_[i]) {
        tau = std::clamp(tau, -limit_[i], limit_[i]);
        mask |= saturated::torque;
      }
      // At the speed limit, no torque that would accelerate it further.
      if (std::abs(qd_[i]) >= j.maxSpeed && tau * qd_[i] > 0) {
        tau = 0;
        mask |= saturated::speed;
      }
      g = tau / kp_[i] + q_[i];  // (5.4)
    } else {
      g = command[i];
    }
    if (g < j.min || g > j.max) {
      g = std::clamp(g, j.min, j.max);
      mask |= saturated::position;
    }
    if (!torqueMode) {
      const double stepMax = j.maxSpeed * Ts;
      if (g > goal_[i] + stepMax) {
        g = goal_[i] + stepMax;
        mask |= saturated::speed;
      } else if (g < goal_[i] - stepMax) {
        g = goal_[i] - stepMax;
        mask |= saturated::speed;
      }
    }
    goal_[i] = g;
    applied_[i] = std::clamp(kp_[i] * (g - q_[i]), -limit_[i], limit_[i]);
    trackSaturation(i, mask);
  }
}

sim::PlantStepResult ArmPlant::faultResult(const char* cause) noexcept {
  cause_.store(cause);
  faulted_.store(true);
  return {sim::PlantStatus::fault, cause};
}

sim::PlantStepResult ArmPlant::step(sim::CVecRef command) noexcept {
  if (faulted_.load() || estop_.load()) {
    const char* c = cause_.load();
    return {sim::PlantStatus::fault, *c ? c : "hardware stopped"};
  }
  if (!started_.load()) return faultResult("the arm did not reach its start position: the run did not start (see the events)");
  const double Ts = options_.controlPeriod;
  const double tStart = pacer_->now();
  lastStep_.store(tStart);
  // The watchdog may be on the bus (it waits ≤ one bus transaction).
  while (!acquire()) std::this_thread::yield();
  if (torqueOffRequest_.load()) {
    closeEpisodesLocked();
    torqueOffLocked();
    release();
    return faultResult("client disconnected: torque off after the deadline");
  }
  if (disabled_.load()) {
    release();
    return faultResult(estop_.load() ? "emergency stop: torque off" : "torque is off (stop or emergency stop)");
  }
  if (holdRequest_.load() && !holdActive_.load()) {
    goal_ = q_;  // hold the last reading
    holdActive_.store(true);
    phase_.store(ArmPhase::holding);
    log(EventKind::hold, -1, 0, 0);
  }
  if (!holdActive_.load()) computeGoals(command);
  else
    for (int i = 0; i < n_; ++i) applied_[i] = std::clamp(kp_[i] * (goal_[i] - q_[i]), -limit_[i], limit_[i]);
  const bool wrote = writeGoals(goal_);
  // The cycle's bus time includes the SYNC_WRITE's bytes still on the wire.
  const double wireLeft = std::chrono::duration<double>(bus_.wireFreeAt() - bus_.stream().now()).count();
  const double writeTime = (pacer_->now() - tStart) + std::max(0.0, wireLeft);
  ++k_;
  const double due = t0_ + static_cast<double>(k_) * Ts;
  // Idle time in the period: one servo's supervision read, if it fits.
  if (due - pacer_->now() > 2.0 * bus_.transactionTime(8, 10)) supervisionRead();
  release();
  pacer_->sleepUntil(due);
  while (!acquire()) std::this_thread::yield();
  const double tRead0 = pacer_->now();
  const bool read = readState() && wrote;
  const double tEnd = pacer_->now();
  t_ = static_cast<double>(k_) * Ts;
  ++stats_.steps;
  // Bus health: the cycle's bus time (write + its wire time + reads).
  const double cycle = writeTime + (tEnd - tRead0);
  health_.lastCycle = cycle;
  health_.maxCycle = std::max(health_.maxCycle, cycle);
  health_.meanCycle += (cycle - health_.meanCycle) / static_cast<double>(++health_.cycles);
  const bool overrun = tRead0 - due > 0.2 * Ts || cycle > Ts;
  if (overrun) {
    ++health_.overruns;
    ++stats_.overruns;
    if (!overrunActive_) {
      overrunActive_ = true;
      overrunStart_ = t_ - Ts;
      overrunCycles_ = 0;
    }
    ++overrunCycles_;
  } else if (overrunActive_) {
    overrunActive_ = false;
    const double saved = t_;
    t_ = overrunStart_;
    log(EventKind::overrun, -1, static_cast<double>(overrunCycles_), Ts, saved - overrunStart_);
    t_ = saved;
  }
  if (read) lastGoodRead_ = tEnd;
  sim::PlantStepResult result{};
  std::uint8_t severe = 0;
  for (int i = 0; i < n_; ++i)
    severe |= health_.errorBits[static_cast<std::size_t>(i)] & (proto::err::overload | proto::err::overheating);
  if (severe) {
    log(EventKind::shutdown_overload, -1, severe, 0);
    closeEpisodesLocked();
    torqueOffLocked();
    result = faultResult((severe & proto::err::overload) ? "servo overload: torque off" : "servo overheating: torque off");
  } else if (tEnd - lastGoodRead_ > config_.commTimeout) {
    log(EventKind::communication_timeout, -1, tEnd - lastGoodRead_, config_.commTimeout);
    closeEpisodesLocked();
    torqueOffLocked();
    result = faultResult(torqueIsOff() ? "servo bus communication timeout: torque off"
                                       : "servo bus communication timeout: torque off is NOT confirmed (see the events)");
  } else if (read) {
    if (const char* cause = supervise()) {
      closeEpisodesLocked();
      result = faultResult(cause);
    }
  }
  lastStep_.store(pacer_->now());
  release();
  return result;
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
