// Shared by the series files (not installed): the blob format's bytes.
#pragma once

#include "robustlab/db/series.hpp"

#include <cstddef>
#include <span>
#include <vector>

namespace rl::db::series_format {

constexpr unsigned char kFormat = 1;
// Transforms 0–3 (format 1 as first written): none, delta, xor with the previous value, second-order
// delta, the residuals kept in two's complement. 16 + p: the p-th order difference (p = 0…kMaxOrder)
// with the residuals zigzag-coded (small negative ones have zero high bytes, like small positive ones).
// 32: a relation to other channels of the same rows, or a declared rule (series_relations.cpp).
enum Transform : unsigned char { none = 0, delta = 1, xorPrev = 2, delta2 = 3, zigzag0 = 16, relation = 32, stored = 255 };

// The values of a relation from its referents' values (b used by kind 1 only, a by kinds 0–2).
void applyRelation(const ChunkRelation& r, std::span<const double> a, std::span<const double> b, std::span<double> out);
// The channels a relation refers to: {a, b} for a difference, none for row times, else {a}.
std::vector<std::size_t> relationReferents(const ChunkRelation& r);

}  // namespace rl::db::series_format
