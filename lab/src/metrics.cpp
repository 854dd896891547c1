#include "robustlab/lab/metrics.hpp"
#include "robustlab/lab/recorder.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace rl::lab {

const std::vector<std::string>& metricNames() {
  static const std::vector<std::string> names = {"rise_time", "peak_time",     "overshoot", "undershoot",
                                                 "undershoot_time", "settling_time", "e_ss",  "rmse",
                                                 "rmse_ss",   "masse",         "e_peak",    "u_norm",    "u_rms",
                                                 "u_max",     "tv"};
  return names;
}

namespace {

std::vector<const Metric*> ordered(const JointMetrics& m) {
  return {&m.rise_time, &m.peak_time, &m.overshoot, &m.undershoot, &m.undershoot_time, &m.settling_time, &m.e_ss,
          &m.rmse,      &m.rmse_ss,   &m.masse,     &m.e_peak,     &m.u_norm,          &m.u_rms,         &m.u_max,
          &m.tv};
}

// Linear interpolation of the time at which x crosses `level` between samples i−1 and i.
template <class T, class X>
double crossing(const T& t, const X& x, std::size_t i, double level) {
  if (i == 0) return t[0];
  const double x0 = x(i - 1), x1 = x(i);
  if (x1 == x0) return t[i];
  const double a = (level - x0) / (x1 - x0);
  return t[i - 1] + std::clamp(a, 0.0, 1.0) * (t[i] - t[i - 1]);
}

// Rise, peak/overshoot, undershoot and settling of a normalised signal
// p(t) that goes from 0 towards 1 (the target), starting at index i0.
// `p(i)` gives the normalised signal at sample i (computed on the fly from the
// run's columns: nothing is copied); n samples.
template <class T, class P>
void transient(const T& t, const P& p, std::size_t n, std::size_t i0, double band, double scale, double tStart,
               JointMetrics& m) {
  // Rise time 10% → 90%.
  std::size_t i10 = n, i90 = n;
  for (std::size_t i = i0; i < n; ++i) {
    if (i10 == n && p(i) >= 0.1) i10 = i;
    if (p(i) >= 0.9) {
      i90 = i;
      break;
    }
  }
  if (i90 < n && i10 < n)
    m.rise_time = Metric::of(crossing(t, p, i90, 0.9) - crossing(t, p, i10, 0.1));
  else
    m.rise_time = Metric::none("never reaches 90% of the step");
  // Overshoot: the largest excursion beyond the target.
  std::size_t ipk = i0;
  for (std::size_t i = i0; i < n; ++i)
    if (p(i) > p(ipk)) ipk = i;
  if (p(ipk) > 1.0) {
    m.overshoot = Metric::of((p(ipk) - 1.0) * scale);
    m.peak_time = Metric::of(t[ipk] - tStart);
  } else {
    m.overshoot = Metric::none("no overshoot: the signal never passes the target");
    m.peak_time = Metric::none("no overshoot");
  }
  // Undershoot: after first reaching the target, the largest swing back below it.
  std::size_t ifirst = n;
  for (std::size_t i = i0; i < n; ++i)
    if (p(i) >= 1.0) {
      ifirst = i;
      break;
    }
  if (ifirst < n) {
    std::size_t iu = ifirst;
    for (std::size_t i = ifirst; i < n; ++i)
      if (p(i) < p(iu)) iu = i;
    if (p(iu) < 1.0) {
      m.undershoot = Metric::of((1.0 - p(iu)) * scale);
      m.undershoot_time = Metric::of(t[iu] - tStart);
    } else {
      m.undershoot = Metric::none("no undershoot after the target is reached");
      m.undershoot_time = Metric::none("no undershoot");
    }
  } else {
    m.undershoot = Metric::none("the target is never reached");
    m.undershoot_time = Metric::none("the target is never reached");
  }
  // Settling: the last time the signal is outside the band around the target.
  if (std::abs(p(n - 1) - 1.0) > band) {
    m.settling_time = Metric::none("never settles inside the band");
  } else {
    std::size_t last = n;  // last index outside
    for (std::size_t i = n; i-- > i0;)
      if (std::abs(p(i) - 1.0) > band) {
        last = i;
        break;
      }
    if (last == n) m.settling_time = Metric::of(0.0);
    else {
      const double level = p(last) > 1.0 ? 1.0 + band : 1.0 - band;
      m.settling_time = Metric::of(crossing(t, p, last + 1, level) - tStart);
    }
  }
}

}  // namespace

std::vector<Metric*> errorMetrics(JointMetrics& m) {
  return {&m.rise_time, &m.peak_time, &m.overshoot, &m.undershoot, &m.undershoot_time, &m.settling_time,
          &m.e_ss,      &m.rmse,      &m.rmse_ss,   &m.masse,      &m.e_peak};
}

namespace {

// The metrics on any columns with size() and operator[] (spans, or a recorder's
// channels read in place).
template <class In>
JointMetrics computeMetricsOf(const In& in, const MetricsConfig& cfg) {
  JointMetrics m;
  const std::size_t n = in.t.size();
  if (n < 2 || in.y.size() != n || in.u.size() != n) {
    const auto none = Metric::none("fewer than two samples");
    for (auto* p : {&m.rise_time, &m.peak_time, &m.overshoot, &m.undershoot, &m.undershoot_time, &m.settling_time,
                    &m.e_ss, &m.rmse, &m.rmse_ss, &m.masse, &m.e_peak, &m.u_norm, &m.u_rms, &m.u_max, &m.tv})
      *p = none;
    return m;
  }
  const double tEnd = in.t[n - 1];
  // Error signal: step task e = y − q_d(t); tracking task y is already e.
  const bool step = cfg.task == TaskKind::step;
  const auto e = [&](std::size_t i) { return step ? in.y[i] - in.ref[i] : in.y[i]; };

  if (cfg.task == TaskKind::step) {
    std::size_t i0 = 0;
    while (i0 + 1 < n && in.t[i0] < in.stepTime - 1e-12) ++i0;
    const double target = in.ref[n - 1], y0 = in.y[i0], A = target - y0;
    if (std::abs(A) < 1e-12) {
      for (auto* p : {&m.rise_time, &m.peak_time, &m.overshoot, &m.undershoot, &m.undershoot_time, &m.settling_time})
        *p = Metric::none("no step on this joint");
    } else {
      const auto p = [&](std::size_t i) { return (in.y[i] - y0) / A; };
      const double band = cfg.bandAbsolute ? *cfg.bandAbsolute / std::abs(A) : cfg.bandFraction;
      transient(in.t, p, n, i0, band, std::abs(A), in.t[i0], m);
    }
  } else {
    const double e0 = e(0);
    if (std::abs(e0) < 1e-12) {
      for (auto* p : {&m.rise_time, &m.peak_time, &m.overshoot, &m.undershoot, &m.undershoot_time})
        *p = Metric::none("e(0) = 0: no transient");
      const double band = cfg.bandAbsolute ? *cfg.bandAbsolute : 0.0;
      std::size_t last = n;
      for (std::size_t i = n; i-- > 0;)
        if (std::abs(e(i)) > band) {
          last = i;
          break;
        }
      m.settling_time = last == n ? Metric::of(0.0)
                        : last == n - 1 ? Metric::none("never settles inside the band")
                                        : Metric::of(in.t[last + 1]);
    } else {
      // Normalise so that p goes from 0 (e = e0) to 1 (e = 0).
      const auto p = [&](std::size_t i) { return 1.0 - e(i) / e0; };
      const double band = cfg.bandAbsolute ? *cfg.bandAbsolute / std::abs(e0) : cfg.bandFraction;
      transient(in.t, p, n, 0, band, std::abs(e0), in.t[0], m);
      // SPEC 5: tracking rise time is |e| falling from 90% to 10% of |e(0)|,
      // which is p rising from 10% to 90%: the same computation.
      if (!m.rise_time.value) m.rise_time = Metric::none("|e| never falls to 10% of |e(0)|");
    }
  }

  // e_ss: mean error over the last 1% of the run.
  {
    const double from = in.t[0] + 0.99 * (tEnd - in.t[0]);
    double sum = 0;
    std::size_t cnt = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (in.t[i] >= from - 1e-12) {
        sum += e(i);
        ++cnt;
      }
    m.e_ss = Metric::of(cnt ? sum / static_cast<double>(cnt) : e(n - 1));
  }
  // RMSE over the run; RMSE_ss and MASSE over steady state.
  {
    double s2 = 0;
    for (std::size_t i = 0; i < n; ++i) s2 += e(i) * e(i);
    m.rmse = Metric::of(std::sqrt(s2 / static_cast<double>(n)));
    const double from = cfg.steadyFrom ? *cfg.steadyFrom : in.t[0] + (1.0 - cfg.steadyFraction) * (tEnd - in.t[0]);
    double ss2 = 0, sabs = 0;
    std::size_t cnt = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (in.t[i] >= from - 1e-12) {
        ss2 += e(i) * e(i);
        sabs += std::abs(e(i));
        ++cnt;
      }
    if (cnt) {
      m.rmse_ss = Metric::of(std::sqrt(ss2 / static_cast<double>(cnt)));
      m.masse = Metric::of(sabs / static_cast<double>(cnt));
    } else {
      m.rmse_ss = m.masse = Metric::none("the run ended before steady state");
    }
  }
  // Peak |e| over the run.
  {
    double peak = 0;
    for (std::size_t i = 0; i < n; ++i) peak = std::max(peak, std::abs(e(i)));
    m.e_peak = Metric::of(peak);
  }
  // Control effort and total variation (2.32).
  {
    double s2 = 0, umax = 0, tv = 0;
    for (std::size_t i = 0; i < n; ++i) {
      s2 += in.u[i] * in.u[i];
      umax = std::max(umax, std::abs(in.u[i]));
      if (i + 1 < n) tv += std::abs(in.u[i + 1] - in.u[i]);
    }
    m.u_norm = Metric::of(std::sqrt(s2));
    m.u_rms = Metric::of(std::sqrt(s2 / static_cast<double>(n)));
    m.u_max = Metric::of(umax);
    m.tv = Metric::of(tv);
  }
  return m;
}

}  // namespace

JointMetrics computeMetrics(const MetricInput& in, const MetricsConfig& cfg) { return computeMetricsOf(in, cfg); }

JointMetrics computeMetrics(const RecordedMetricInput& in, const MetricsConfig& cfg) {
  return computeMetricsOf(in, cfg);
}

nlohmann::json toJson(const JointMetrics& m) {
  nlohmann::json j = nlohmann::json::object();
  const auto& names = metricNames();
  const auto vals = ordered(m);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (vals[i]->value && std::isfinite(*vals[i]->value)) j[names[i]] = *vals[i]->value;
    else j[names[i]] = nullptr;
  }
  return j;
}

nlohmann::json reasonsJson(const JointMetrics& m) {
  nlohmann::json j = nlohmann::json::object();
  const auto& names = metricNames();
  const auto vals = ordered(m);
  for (std::size_t i = 0; i < names.size(); ++i)
    if (!vals[i]->value) j[names[i]] = vals[i]->reason;
  return j;
}

}  // namespace rl::lab
