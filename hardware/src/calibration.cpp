#include "robustlab/hardware/calibration.hpp"

#include "robustlab/sim/servo.hpp"

#include <Eigen/Dense>

#include <cmath>

namespace rl::hw {

bool fitStepResponse(const std::vector<double>& t, const std::vector<double>& y, double u, double damping,
                     double& kp, double& inertia, double& residualRms) {
  const std::size_t n = t.size();
  if (n < 10 || y.size() != n || !(damping > 0)) return false;
  // Trapezoidal integrals from t = 0, y(0) = 0.
  std::vector<double> Y1(n, 0.0), Y2(n, 0.0);
  for (std::size_t k = 1; k < n; ++k) {
    const double h = t[k] - t[k - 1];
    Y1[k] = Y1[k - 1] + 0.5 * h * (y[k] + y[k - 1]);
    Y2[k] = Y2[k - 1] + 0.5 * h * (Y1[k] + Y1[k - 1]);
  }
  Eigen::MatrixXd A(static_cast<Eigen::Index>(n), 3);
  Eigen::VectorXd rhs(static_cast<Eigen::Index>(n));
  for (std::size_t k = 0; k < n; ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    const double tt = t[k];
    A(r, 0) = y[k];
    A(r, 1) = Y1[k];
    A(r, 2) = 0.5 * tt * tt;
    rhs[r] = 0.5 * u * tt * tt - Y2[k];
  }
  const Eigen::Vector3d x = A.colPivHouseholderQr().solve(rhs);
  const double a = x[0], b = x[1];
  if (!(std::isfinite(a) && std::isfinite(b)) || !(b > 0) || !(a > 0)) return false;
  kp = damping / b;
  inertia = a * kp;
  residualRms = std::sqrt((A * x - rhs).squaredNorm() / static_cast<double>(n));
  return true;
}

std::vector<JointCalibration> calibrate(Bus& bus, const ArmConfig& config, const CalibrationOptions& options,
                                        Pacer* pacer) {
  config.validate();
  if (!(options.step > 0 && options.step <= 0.3))
    throw HardwareError("calibration: step must be in (0, 0.3] rad, got " + std::to_string(options.step));
  if (!(options.duration >= 0.1 && options.duration <= 5))
    throw HardwareError("calibration: duration must be in [0.1, 5] s");
  if (options.repeats < 1 || options.repeats > 10) throw HardwareError("calibration: repeats must be 1..10");
  RealTimePacer real;
  Pacer& clock = pacer ? *pacer : real;
  const int n = config.dof();
  auto fail = [&](const std::string& what) {
    bus.write8(proto::kBroadcastId, addr::torque_enable, 0);
    throw HardwareError("calibration: " + what);
  };
  auto readTick = [&](std::uint8_t id) {
    std::uint16_t p = 0;
    const Reply r = bus.read16(id, addr::present_position, p);
    if (!r.ok()) {
      // Replies that come after their timeout are a USB latency the bus does not allow for.
      const bool late = bus.stats().lateReplies > 0 || r.status == BusStatus::timeout;
      fail("servo ID " + std::to_string(id) + " does not answer (" + toString(r.status) + ")" +
           (late ? std::string(". If the adapter is a USB one (FTDI), its latency timer may be holding the replies: "
                               "lower it to 1 ms (labctl hw scan prints the udev rule) or give the allowance, e.g. "
                               "--usb-latency-ms 16")
                 : std::string()));
    }
    return static_cast<int>(p);
  };
  bus.write8(proto::kBroadcastId, addr::torque_enable, 0);
  const BusStats before = bus.stats();
  // Hold every joint where it is.
  for (int i = 0; i < n; ++i) {
    const auto& j = config.joints[static_cast<std::size_t>(i)];
    const int p = readTick(j.id);
    const std::uint8_t slopes[2] = {static_cast<std::uint8_t>(j.complianceSlope),
                                    static_cast<std::uint8_t>(j.complianceSlope)};
    const std::uint8_t margins[2] = {static_cast<std::uint8_t>(j.complianceMargin),
                                     static_cast<std::uint8_t>(j.complianceMargin)};
    bool ok = bus.write(j.id, addr::cw_compliance_margin, margins).ok();
    ok = ok && bus.write(j.id, addr::cw_compliance_slope, slopes).ok();
    ok = ok && bus.write16(j.id, addr::moving_speed, 0).ok();
    ok = ok && bus.write16(j.id, addr::torque_limit, 1023).ok();
    ok = ok && bus.write16(j.id, addr::goal_position, static_cast<std::uint16_t>(p)).ok();
    ok = ok && bus.write8(j.id, addr::torque_enable, 1).ok();
    if (!ok) fail("cannot configure servo ID " + std::to_string(j.id));
  }
  clock.sleepUntil(clock.now() + 0.3);
  std::vector<JointCalibration> out;
  for (int i = 0; i < n; ++i) {
    const auto& j = config.joints[static_cast<std::size_t>(i)];
    const auto params = j.model == ServoModel::rx28 ? sim::ServoParams::rx28() : sim::ServoParams::rx64();
    JointCalibration c;
    c.joint = j.name;
    c.id = j.id;
    c.damping = params.damping();
    double kpSum = 0, jSum = 0, resSum = 0;
    for (int rep = 0; rep < 2 * options.repeats; ++rep) {
      const double sign = rep % 2 == 0 ? 1.0 : -1.0;
      const int start = readTick(j.id);
      const int goal = start + static_cast<int>(std::lround(sign * options.step / units::kRadPerTick));
      // The step must stay inside the joint's limits.
      const double qGoal = config.tickToJoint(i, goal);
      if (qGoal < j.min || qGoal > j.max || !units::inTickRange(goal))
        fail("joint " + j.name + ": a step of " + std::to_string(options.step) +
             " rad from here leaves the joint limits; move it towards the middle first");
      const double uStep = (goal - start) * units::kRadPerTick;
      std::vector<double> ts, ys;
      const double t0 = clock.now();
      if (!bus.write16(j.id, addr::goal_position, static_cast<std::uint16_t>(goal)).ok())
        fail("cannot write the goal of servo ID " + std::to_string(j.id));
      ts.push_back(0.0);
      ys.push_back(0.0);
      // The servo samples its position when the request has arrived: the
      // request's wire time after sending (not midway through the exchange,
      // which a USB latency timer stretches).
      const double requestWire = 10.0 * 8 / (bus.stream().baud() > 0 ? bus.stream().baud() : 1e6);
      while (clock.now() - t0 < options.duration) {
        std::uint16_t p = 0;
        const double sent = clock.now();
        if (!bus.read16(j.id, addr::present_position, p).ok()) continue;
        ts.push_back(sent + requestWire - t0);
        ys.push_back((p - start) * units::kRadPerTick);
      }
      double kp = 0, inertia = 0, res = 0;
      if (!fitStepResponse(ts, ys, uStep, c.damping, kp, inertia, res))
        fail("joint " + j.name + ": the step response could not be fitted (" + std::to_string(ts.size()) +
             " samples)");
      c.kpPerStep.push_back(kp);
      kpSum += kp;
      jSum += inertia;
      resSum += res;
      c.samples += static_cast<int>(ts.size());
    }
    const double m = static_cast<double>(c.kpPerStep.size());
    c.kp = kpSum / m;
    c.inertia = jSum / m;
    c.residualRms = resSum / m;
    out.push_back(c);
  }
  bus.write8(proto::kBroadcastId, addr::torque_enable, 0);
  for (const auto& j : config.joints) bus.write8(j.id, addr::torque_enable, 0);
  // Replies that come after their timeout: the bus quarantines the servo so
  // that none is taken for the answer to a later request, but more than a
  // stray one (2 %) means a latency the bus does not allow for, and samples
  // whose times cannot be trusted: the fit is refused.
  const BusStats& after = bus.stats();
  const auto late = after.lateReplies - before.lateReplies;
  const auto timeouts = after.timeouts - before.timeouts;
  const auto transactions = after.transactions - before.transactions;
  if (late * 50 > transactions || timeouts * 50 > transactions)
    throw HardwareError("calibration rejected: " + std::to_string(late) + " repl" + (late == 1 ? "y" : "ies") +
                        " arrived after their timeout and " + std::to_string(timeouts) + " of " +
                        std::to_string(transactions) +
                        " exchanges timed out, so readings may belong to earlier requests. The USB adapter's latency "
                        "is above the allowance: lower its latency timer to 1 ms (labctl hw scan prints the udev "
                        "rule) or give the allowance, e.g. --usb-latency-ms 16, then calibrate again");
  return out;
}

void applyCalibration(ArmConfig& config, const std::vector<JointCalibration>& result) {
  for (const auto& r : result)
    for (auto& j : config.joints)
      if (j.id == r.id) j.kp = r.kp;
}

nlohmann::json calibrationJson(const std::vector<JointCalibration>& result) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& r : result)
    j.push_back({{"joint", r.joint}, {"id", r.id}, {"kp", r.kp}, {"kp_per_step", r.kpPerStep},
                 {"inertia", r.inertia}, {"damping", r.damping}, {"residual_rms", r.residualRms},
                 {"samples", r.samples}});
  return j;
}

}  // namespace rl::hw
