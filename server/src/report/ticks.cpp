#include "ticks.hpp"

#include "text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace rl::server::report {

namespace {

// The smallest nice step ≥ rough.
double niceStep(double rough) {
  const double mag = std::pow(10.0, std::floor(std::log10(rough)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * mag >= rough * (1 - 1e-9)) return m * mag;
  return 10 * mag;
}

double nextNice(double step) {
  const double mag = std::pow(10.0, std::floor(std::log10(step) + 1e-9));
  const double m = step / mag;
  if (m < 1.5) return 2 * mag;
  if (m < 2.25) return 2.5 * mag;
  if (m < 3.5) return 5 * mag;
  return 10 * mag;
}

}  // namespace

Axis niceAxis(double lo, double hi, int maxTicks, bool snap) {
  maxTicks = std::max(2, maxTicks);
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;
  if (hi < lo) std::swap(lo, hi);
  if (hi - lo <= std::max(std::abs(lo), std::abs(hi)) * 1e-12) {
    const double d = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= d;
    hi += d;
  }
  Axis a;
  double step = niceStep((hi - lo) / (maxTicks - 1));
  for (int guard = 0; guard < 20; ++guard) {
    const double kLo = snap ? std::floor(lo / step + 1e-9) : std::ceil(lo / step - 1e-6);
    const double kHi = snap ? std::ceil(hi / step - 1e-9) : std::floor(hi / step + 1e-6);
    if (kHi - kLo + 1 <= maxTicks) {
      a.step = step;
      a.lo = snap ? kLo * step : lo;
      a.hi = snap ? kHi * step : hi;
      for (double k = kLo; k <= kHi + 0.5; k += 1) {
        double v = k * step;
        if (std::abs(v) < step * 1e-9) v = 0;
        a.ticks.push_back(v);
      }
      break;
    }
    step = nextNice(step);
  }
  // A common power of ten (a multiple of 3) when the labels would be tiny or huge.
  const double big = std::max(std::abs(a.lo), std::abs(a.hi));
  if (big > 0 && (big < 1e-2 || big >= 1e4)) {
    const int e10 = static_cast<int>(std::floor(std::log10(big)));
    a.exponent = 3 * static_cast<int>(std::floor((e10 + 1) / 3.0));
  }
  const double scaled = a.step / std::pow(10.0, a.exponent);
  a.decimals = 0;
  while (a.decimals < 10) {
    const double x = scaled * std::pow(10.0, a.decimals);
    if (std::abs(x - std::round(x)) < 1e-6 * std::max(1.0, std::abs(x))) break;
    ++a.decimals;
  }
  return a;
}

std::string Axis::label(double v) const {
  char buf[64];
  double x = v / std::pow(10.0, exponent);
  if (std::abs(x) < std::pow(10.0, -decimals) * 0.5) x = 0;  // no "−0.0"
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  std::string s = buf;
  if (s.front() == '-') s.replace(0, 1, "−");
  return s;
}

std::string Axis::unitWithFactor(const std::string& unit) const {
  if (exponent == 0) return unit;
  return "10" + superscript(exponent) + (unit.empty() ? "" : " " + unit);
}

}  // namespace rl::server::report
