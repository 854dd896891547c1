// Metrics (SPEC 5) on signals with known answers.
#include "robustlab/lab/metrics.hpp"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

using namespace rl::lab;

namespace {

// Second-order unit step response, ζ < 1.
struct SecondOrder {
  double zeta, wn;
  double wd() const { return wn * std::sqrt(1 - zeta * zeta); }
  double operator()(double t) const {
    const double s = zeta / std::sqrt(1 - zeta * zeta);
    return 1 - std::exp(-zeta * wn * t) * (std::cos(wd() * t) + s * std::sin(wd() * t));
  }
};

// First t in [a, b] where f crosses `level` upwards (bisection on a bracket).
double bisect(const std::function<double(double)>& f, double a, double b, double level) {
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    ((f(m) - level) * (f(a) - level) <= 0 ? b : a) = m;
  }
  return 0.5 * (a + b);
}

struct Sampled {
  std::vector<double> t, y, u, ref;
};

Sampled sample(const std::function<double(double)>& f, double T, double Ts) {
  Sampled s;
  for (int k = 0; k * Ts <= T + 1e-12; ++k) {
    s.t.push_back(k * Ts);
    s.y.push_back(f(k * Ts));
    s.u.push_back(0);
    s.ref.push_back(1.0);
  }
  return s;
}

TEST(Metrics, SecondOrderStepResponseHasItsClosedFormFigures) {
  const SecondOrder sys{0.3, 5.0};
  const double Ts = 1e-4;
  auto s = sample(sys, 10.0, Ts);
  MetricsConfig cfg;
  cfg.task = TaskKind::step;
  const auto m = computeMetrics({s.t, s.y, s.u, s.ref, 0.0}, cfg);

  const double Mp = std::exp(-std::numbers::pi * sys.zeta / std::sqrt(1 - sys.zeta * sys.zeta));
  const double tp = std::numbers::pi / sys.wd();
  ASSERT_TRUE(m.overshoot.value && m.peak_time.value);
  EXPECT_NEAR(*m.overshoot.value, Mp, 1e-6);
  EXPECT_NEAR(*m.peak_time.value, tp, Ts);
  // Rise time 10% → 90% by bisection on the continuous response.
  const double t10 = bisect(sys, 0, tp, 0.1), t90 = bisect(sys, 0, tp, 0.9);
  ASSERT_TRUE(m.rise_time.value);
  EXPECT_NEAR(*m.rise_time.value, t90 - t10, 1e-6);
  // Settling (2%): the last crossing of the band, found on a fine grid then bisected.
  double last = 0;
  for (double t = 0; t < 10; t += 1e-5)
    if (std::abs(sys(t) - 1) > 0.02) last = t;
  const double level = sys(last) > 1 ? 1.02 : 0.98;
  const double ts = bisect(sys, last, last + 1e-5, level);
  ASSERT_TRUE(m.settling_time.value);
  EXPECT_NEAR(*m.settling_time.value, ts, 1e-6);
  // Undershoot: the first trough after the peak, at 2 t_p, of depth Mp².
  ASSERT_TRUE(m.undershoot.value);
  EXPECT_NEAR(*m.undershoot.value, Mp * Mp, 1e-6);
  EXPECT_NEAR(*m.undershoot_time.value, 2 * tp, Ts);
}

TEST(Metrics, UndefinedMetricsAreNullWithAReason) {
  // First-order response: no overshoot, no undershoot.
  auto s = sample([](double t) { return 1 - std::exp(-2 * t); }, 5.0, 1e-3);
  const auto m = computeMetrics({s.t, s.y, s.u, s.ref, 0.0}, MetricsConfig{});
  EXPECT_FALSE(m.overshoot.value);
  EXPECT_FALSE(m.overshoot.reason.empty());
  EXPECT_FALSE(m.peak_time.value);
  EXPECT_TRUE(m.rise_time.value);
  EXPECT_NEAR(*m.rise_time.value, std::log(9.0) / 2, 1e-6);  // τ ln 9
  const auto j = toJson(m);
  EXPECT_TRUE(j.at("overshoot").is_null());
  EXPECT_TRUE(reasonsJson(m).contains("overshoot"));
  // A response that never settles.
  auto r = sample([](double t) { return 1 - std::exp(-0.1 * t); }, 5.0, 1e-3);
  const auto m2 = computeMetrics({r.t, r.y, r.u, r.ref, 0.0}, MetricsConfig{});
  EXPECT_FALSE(m2.settling_time.value);
  EXPECT_FALSE(m2.rise_time.value);
}

TEST(Metrics, SquareWaveTotalVariationAndEffort) {
  std::vector<double> t, y, u, ref;
  for (int k = 0; k < 1000; ++k) {
    t.push_back(k * 1e-3);
    y.push_back(0);
    ref.push_back(0);
    u.push_back(((k / 10) % 2) ? 3.0 : -3.0);  // toggles every 10 samples
  }
  MetricsConfig cfg;
  cfg.task = TaskKind::tracking;
  const auto m = computeMetrics({t, y, u, ref, 0.0}, cfg);
  EXPECT_DOUBLE_EQ(*m.tv.value, 99 * 6.0);  // 99 transitions of height 6
  EXPECT_DOUBLE_EQ(*m.u_max.value, 3.0);
  EXPECT_NEAR(*m.u_norm.value, std::sqrt(1000 * 9.0), 1e-9);
  EXPECT_NEAR(*m.u_rms.value, 3.0, 1e-12);
}

TEST(Metrics, TrackingErrorFigures) {
  // e(t) = 0.2 e^(−t/τ): rise (90% → 10% of |e(0)|) τ ln 9; 2% settling τ ln 50.
  const double tau = 0.5, Ts = 1e-4;
  std::vector<double> t, e, u, ref;
  for (int k = 0; k * Ts <= 10.0 + 1e-12; ++k) {
    t.push_back(k * Ts);
    e.push_back(0.2 * std::exp(-k * Ts / tau));
    u.push_back(1.0);
    ref.push_back(0);
  }
  MetricsConfig cfg;
  cfg.task = TaskKind::tracking;
  const auto m = computeMetrics({t, e, u, ref, 0.0}, cfg);
  EXPECT_NEAR(*m.rise_time.value, tau * std::log(9.0), 1e-6);
  EXPECT_NEAR(*m.settling_time.value, tau * std::log(50.0), 1e-6);
  EXPECT_FALSE(m.overshoot.value);
  // MASSE over the last 20% (8 s → 10 s) of a decaying exponential.
  const double masse = 0.2 * tau * (std::exp(-8 / tau) - std::exp(-10 / tau)) / 2.0;
  EXPECT_NEAR(*m.masse.value, masse, 1e-9);
  EXPECT_NEAR(*m.tv.value, 0.0, 1e-15);
}

// Runs' metrics read the recorder in place (runMetrics): the same figures, bit
// for bit, as on copied columns, for a step and a tracking task, across
// several recorder chunks.
TEST(Metrics, ReadInPlaceFromARecorderEqualsCopiedColumns) {
  const SecondOrder sys{0.5, 8.0};
  std::vector<Channel> channels;
  for (const char* name : {"t", "q1", "qd1", "e1", "tau1"}) {
    Channel c;
    c.name = name;
    channels.push_back(c);
  }
  const std::size_t n = 20001;
  Recorder rec(channels, n, 1024);
  for (std::size_t k = 0; k < n; ++k) {
    if (k % 512 == 0) {
      ASSERT_TRUE(rec.reserveAhead());
    }
    auto row = rec.beginRow();
    ASSERT_EQ(row.size(), channels.size());
    const double t = static_cast<double>(k) * 1e-3;
    row[0] = t;
    row[1] = sys(t);
    row[2] = 1.0;
    row[3] = row[1] - row[2];
    row[4] = std::sin(40 * t) + (k % 7 == 0 ? 0.5 : 0.0);
    rec.commitRow();
  }
  for (TaskKind task : {TaskKind::step, TaskKind::tracking}) {
    MetricsConfig cfg;
    cfg.task = task;
    const auto t = rec.column(0), y = rec.column(task == TaskKind::step ? 1 : 3), u = rec.column(4),
               ref = rec.column(2);
    const auto copied = toJson(computeMetrics(MetricInput{t, y, u, ref, 0.0}, cfg));
    RecordedMetricInput in{{&rec, 0, n}, {&rec, task == TaskKind::step ? 1u : 3u, n}, {&rec, 4, n}, {&rec, 2, n}, 0.0};
    const auto inPlace = toJson(computeMetrics(in, cfg));
    EXPECT_EQ(inPlace.dump(), copied.dump());
    EXPECT_FALSE(inPlace["rmse"].is_null());
  }
  // A channel the run does not have: no rows, every metric undefined, as before.
  const auto none = computeMetrics(RecordedMetricInput{{&rec, 0, n}, {&rec, 1, n}, {&rec, 0, 0}, {&rec, 2, n}, 0.0}, {});
  EXPECT_FALSE(none.rmse.value);
  EXPECT_EQ(none.rmse.reason, "fewer than two samples");
}

TEST(Metrics, StepAtALaterTimeIsMeasuredFromItsStepTime) {
  const SecondOrder sys{0.5, 8.0};
  std::vector<double> t, y, u, ref;
  for (int k = 0; k * 1e-4 <= 6.0; ++k) {
    const double tk = k * 1e-4;
    t.push_back(tk);
    y.push_back(tk < 1.0 ? 0.0 : sys(tk - 1.0));
    ref.push_back(tk < 1.0 ? 0.0 : 1.0);
    u.push_back(0);
  }
  const auto m = computeMetrics({t, y, u, ref, 1.0}, MetricsConfig{});
  EXPECT_NEAR(*m.peak_time.value, std::numbers::pi / sys.wd(), 1e-4);
}

}  // namespace

namespace {
// Issue 17 #9: a joint that starts on its reference has no transient metrics
// ("e(0) = 0: no transient"), but its peak |e| is a real value.
TEST(Metrics, PeakErrorIsDefinedWhenTheJointStartsOnItsReference) {
  std::vector<double> t, e, u, ref;
  const double Ts = 1e-3;
  for (int k = 0; k <= 2000; ++k) {
    t.push_back(k * Ts);
    e.push_back(0.03 * std::sin(3.0 * k * Ts) * std::exp(-k * Ts));  // e(0) = 0
    u.push_back(0);
    ref.push_back(0);
  }
  rl::lab::MetricsConfig cfg;
  cfg.task = rl::lab::TaskKind::tracking;
  const auto m = rl::lab::computeMetrics({t, e, u, ref, 0.0}, cfg);
  EXPECT_FALSE(m.rise_time.value);
  ASSERT_TRUE(m.e_peak.value);
  double peak = 0;
  for (double x : e) peak = std::max(peak, std::abs(x));
  EXPECT_DOUBLE_EQ(*m.e_peak.value, peak);
  EXPECT_GT(peak, 0.01);
  EXPECT_EQ(rl::lab::toJson(m).at("e_peak").get<double>(), peak);
}
}  // namespace
