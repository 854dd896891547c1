#include "robustlab/studies/sampling.hpp"

#include <cmath>
#include <numbers>
#include <numeric>

namespace rl::studies {

double normalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

double normalQuantile(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01,  -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double lo = 0.02425, hi = 1 - lo;
  double x;
  if (p < lo) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= hi) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  // One Halley step on Φ(x) − p.
  const double e = normalCdf(x) - p;
  const double u = e * std::sqrt(2 * std::numbers::pi) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

std::vector<std::vector<double>> samplePoints(const std::vector<const Dimension*>& dims, Sampling sampling,
                                              long long count, std::uint64_t seed) {
  const std::size_t nd = dims.size();
  std::vector<std::vector<double>> out;
  if (sampling == Sampling::grid) {
    std::vector<std::vector<double>> levels;
    long long n = 1;
    for (const auto* d : dims) {
      levels.push_back(d->levels());
      n *= static_cast<long long>(levels.back().size());
    }
    out.assign(static_cast<std::size_t>(n), std::vector<double>(nd));
    for (long long i = 0; i < n; ++i) {
      long long rest = i;
      for (std::size_t k = nd; k-- > 0;) {
        const auto m = static_cast<long long>(levels[k].size());
        out[static_cast<std::size_t>(i)][k] = levels[k][static_cast<std::size_t>(rest % m)];
        rest /= m;
      }
    }
    return out;
  }
  std::mt19937_64 rng(seed);
  const auto n = static_cast<std::size_t>(count);
  out.assign(n, std::vector<double>(nd));
  if (sampling == Sampling::random) {
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t k = 0; k < nd; ++k) out[i][k] = dims[k]->at(uniform01(rng));
    return out;
  }
  // Latin hypercube, dimension by dimension.
  std::vector<std::size_t> perm(n);
  for (std::size_t k = 0; k < nd; ++k) {
    std::iota(perm.begin(), perm.end(), std::size_t{0});
    for (std::size_t i = n; i > 1; --i) {  // Fisher–Yates
      const auto jdx = static_cast<std::size_t>(uniform01(rng) * static_cast<double>(i));
      std::swap(perm[i - 1], perm[std::min(jdx, i - 1)]);
    }
    for (std::size_t i = 0; i < n; ++i)
      out[i][k] = dims[k]->at((static_cast<double>(perm[i]) + uniform01(rng)) / static_cast<double>(n));
  }
  return out;
}

}  // namespace rl::studies
