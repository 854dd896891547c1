// The approach phase: before a run the arm is brought to the preset's q(0) by a
// smooth, speed-limited move (ArmPlant::beginApproach / approachStep), cancellable.
#include "robustlab/hardware/arm.hpp"

#include <algorithm>
#include <cmath>

namespace rl::hw {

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

}  // namespace rl::hw
