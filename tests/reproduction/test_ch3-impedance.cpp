// Claim of thesis Section 3.3.3 (Fig. 3.4): with the variable c2 of (3.96) the
// peak z contact force on impact is about half the constant-c2 peak (26 N vs
// 52 N), with about the same free-motion tracking. Our claim test asks for at
// most 0.75× (the reconstruction gives 0.74×: 41.9 N vs 56.5 N, see docs/reproduction/ch3-impedance.md).
#include "robustlab/lab/run.hpp"
#include "robustlab/lab/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace {

struct ImpedanceRun {
  double peakFz = 0;
  double rmsEy = 0;   // y has no wall: free-motion tracking
  double rmsEx = 0;
  rl::lab::RunStatus status{};
};

ImpedanceRun runImpedance(const std::string& variant) {
  rl::lab::ScenarioLibrary lib;
  rl::lab::RunOptions opt;
  opt.variant = variant;
  rl::lab::Run run(rl::lab::buildExperiment(lib.get("ch3-impedance"), opt));
  run.runToEnd();
  ImpedanceRun out;
  out.status = run.end().status;
  const auto& rec = run.recorder();
  // The task-space channels: f3 = F_e,z, ex2 = e_y, ex1 = e_x.
  const auto fz = rec.column(static_cast<std::size_t>(rec.channelIndex("f3")));
  const auto ey = rec.column(static_cast<std::size_t>(rec.channelIndex("ex2")));
  const auto ex = rec.column(static_cast<std::size_t>(rec.channelIndex("ex1")));
  for (double f : fz) out.peakFz = std::max(out.peakFz, std::abs(f));
  for (std::size_t i = 0; i < ey.size(); ++i) {
    out.rmsEy += ey[i] * ey[i];
    out.rmsEx += ex[i] * ex[i];
  }
  out.rmsEy = std::sqrt(out.rmsEy / static_cast<double>(ey.size()));
  out.rmsEx = std::sqrt(out.rmsEx / static_cast<double>(ex.size()));
  return out;
}

TEST(ReproCh3Impedance, VariableC2LowersPeakContactForce) {
  const ImpedanceRun variable = runImpedance("variable_c2");
  const ImpedanceRun constant = runImpedance("constant_c2");
  ASSERT_EQ(variable.status, rl::lab::RunStatus::completed);
  ASSERT_EQ(constant.status, rl::lab::RunStatus::completed);
  ASSERT_GT(constant.peakFz, 10.0) << "the tool must hit the z wall";
  EXPECT_LE(variable.peakFz, 0.75 * constant.peakFz)
      << "variable c2 peak " << variable.peakFz << " N, constant c2 peak " << constant.peakFz << " N";
  // Free-motion tracking comparable: RMS task errors within 20% of each other.
  EXPECT_NEAR(variable.rmsEy, constant.rmsEy, 0.2 * constant.rmsEy);
  EXPECT_NEAR(variable.rmsEx, constant.rmsEx, 0.2 * constant.rmsEx);
}

}  // namespace
