// Axis ticks for print: steps of 1, 2, 2.5 or 5 × 10^k, every label with the
// same number of decimals, a common power of ten in the axis title instead of
// exponents on each tick ("e [10⁻³ rad]" with ticks −0.8 … 0.4, never
// "-8.718e-04").
#pragma once

#include <string>
#include <vector>

namespace rl::server::report {

struct Axis {
  double lo = 0, hi = 1;      // the axis range
  double step = 0.2;
  std::vector<double> ticks;  // multiples of step within [lo, hi]
  int exponent = 0;           // labels show value / 10^exponent
  int decimals = 0;           // digits after the point, the same for every label

  std::string label(double v) const;
  // "10⁻³ rad", "rad", "10³" — the unit with the common factor, for the axis title.
  std::string unitWithFactor(const std::string& unit) const;
};

// At most maxTicks ticks (≥ 2) over [lo, hi]. With snap the range grows to the
// ticks just outside the data, so the first and last ticks are the axis ends;
// without it (time axes) the range stays and only ticks inside are kept.
Axis niceAxis(double lo, double hi, int maxTicks, bool snap);

}  // namespace rl::server::report
