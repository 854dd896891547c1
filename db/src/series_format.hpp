// Shared by the series files (not installed): the blob format's bytes.
#pragma once

#include "robustlab/db/series.hpp"

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

namespace rl::db::series_format {

constexpr unsigned char kFormat = 1;
// Transforms 0–3 (format 1 as first written): none, delta, xor with the previous value, second-order
// delta, the residuals kept in two's complement. 16 + p: the p-th order difference (p = 0…kMaxOrder)
// with the residuals zigzag-coded (small negative ones have zero high bytes, like small positive ones).
// 32: a relation to other channels of the same rows, or a declared rule (series_relations.cpp).
enum Transform : unsigned char { none = 0, delta = 1, xorPrev = 2, delta2 = 3, zigzag0 = 16, relation = 32, stored = 255 };

// The values of a relation from its referents' values, in the order relationReferents lists them.
void applyRelation(const ChunkRelation& r, std::span<const std::span<const double>> refs, std::span<double> out);

// The channels a read of channel x needs, x included (refs[k]: what channel k refers to), marked.
std::vector<char> closureOf(const std::vector<std::vector<std::size_t>>& refs, std::size_t x);

// Little-endian fields of the blobs.
template <class T>
void put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}
template <class T>
T get(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

// The value codec's estimate of a chunk's cost (series_codec.cpp): the significant bits of its
// best difference's zigzag-coded residuals. And a chunk of 64-bit residuals, their best difference
// (decodeChunk gives their bit patterns back), empty if zstd fails; `bits`: that difference's estimate.
std::uint64_t valueBits(std::span<const double> values);
std::string encodeResiduals(const std::vector<std::uint64_t>& residuals, std::uint64_t* bits = nullptr);

// Kind 5 (series_regression.cpp): the blob of a prediction, and the values it gives.
std::string predictionBlob(const ChunkRelation& r);
void predictionValues(const ChunkRelation& r, std::span<const std::span<const double>> refs, std::span<double> out);
// Parses the bytes after a kind-5 relation's first 7; throws DbError when damaged.
void parsePrediction(const unsigned char* p, std::size_t bytes, ChunkRelation& r);
// Step 3 of encodeChunkGroup: of the channels to be stored as values (`values[c]`, out[c] still
// empty), those whose prediction from the others (and their own earlier rows) takes fewer bytes are
// stored as that prediction in out[c]; `refs[c]` lists what channel c's blob refers to (updated, so
// that no channel needs itself to be decoded, through others).
void predictChannels(const std::vector<std::span<const double>>& columns, std::vector<std::string>& out,
                     const std::vector<char>& values, std::vector<std::vector<std::size_t>>& refs);

}  // namespace rl::db::series_format
