// The arm's control cycle (ArmPlant::step): goals clamped and slew-limited,
// one SYNC_WRITE, the reads at the sampling instant, supervision of what was
// measured, saturation episodes and overruns as events. Real-time safe: no
// allocation, locking or throwing; errors become status values.
#include "robustlab/hardware/arm.hpp"

#include <algorithm>
#include <cmath>

namespace rl::hw {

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
    log(EventKind::overrun, -1, static_cast<double>(overrunCycles_), options_.controlPeriod, saved - overrunStart_,
        overrunWhat_);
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
  const std::uint8_t overrun = static_cast<std::uint8_t>((tRead0 - due > 0.2 * Ts ? overran::late_start : 0) |
                                                         (cycle > Ts ? overran::long_cycle : 0));
  if (overrun) {
    ++health_.overruns;
    ++stats_.overruns;
    if (!overrunActive_) {
      overrunActive_ = true;
      overrunStart_ = t_ - Ts;
      overrunCycles_ = 0;
      overrunWhat_ = 0;
    }
    ++overrunCycles_;
    overrunWhat_ |= overrun;
  } else if (overrunActive_) {
    overrunActive_ = false;
    const double saved = t_;
    t_ = overrunStart_;
    log(EventKind::overrun, -1, static_cast<double>(overrunCycles_), Ts, saved - overrunStart_, overrunWhat_);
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

}  // namespace rl::hw
