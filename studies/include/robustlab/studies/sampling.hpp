// Deterministic sampling of design points. Every number comes from a seeded
// std::mt19937_64 (whose sequence the C++ standard fixes) mapped to [0, 1)
// by its top 53 bits, and from the inverse CDFs below — never from the
// library's distributions, whose output differs between implementations — so
// a study gives the same points on every machine, whatever --jobs or sharding.
#pragma once

#include "robustlab/studies/study.hpp"

#include <cstdint>
#include <random>
#include <vector>

namespace rl::studies {

// Uniform in [0, 1) from the top 53 bits.
inline double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double normalCdf(double x);
// Inverse of the standard normal CDF for p ∈ (0, 1) (Acklam's rational
// approximation refined by one Halley step: |error| < 1e-13).
double normalQuantile(double p);

// `count` points over `dims` (rows of dims.size() values):
//   grid   — every combination of the levels, the first dimension varying slowest (count ignored);
//   random — each value drawn independently;
//   lhs    — Latin hypercube: each dimension's [0, 1) cut into `count` strata, one point per
//            stratum, strata paired by independent random permutations.
std::vector<std::vector<double>> samplePoints(const std::vector<const Dimension*>& dims, Sampling sampling,
                                              long long count, std::uint64_t seed);

}  // namespace rl::studies
