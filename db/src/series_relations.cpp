// Chunks of one row range encoded together (db/series.hpp): channels that
// repeat others (a copy, a difference) and channels computed by a rule the run
// declared (row times, a filtered difference) are stored as that relation.
// Compiled without fused multiply-add (db/CMakeLists.txt): the rules are
// recomputed on read with plain IEEE multiplies and adds, alike on every build.
#include "robustlab/db/series.hpp"

#include "robustlab/db/error.hpp"
#include "series_format.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <initializer_list>

namespace rl::db {

using namespace series_format;

namespace {

constexpr std::size_t kRelationBytes = 7;

bool sameBits(double x, double y) { return std::bit_cast<std::uint64_t>(x) == std::bit_cast<std::uint64_t>(y); }

// c[i] = f(i) for every i, bit for bit; a few rows first, as most candidates fail at once.
template <class F>
bool holds(std::span<const double> c, F f) {
  const std::size_t n = c.size();
  if (n == 0) return false;
  for (std::size_t i : {std::size_t{0}, n / 2, n - 1})
    if (!sameBits(c[i], f(i))) return false;
  for (std::size_t i = 0; i < n; ++i)
    if (!sameBits(c[i], f(i))) return false;
  return true;
}

// Relations: [format][32][kind][a: u16][b: u16], then for kind 2 α, β and the
// chunk's first value (float64), for kind 3 the chunk's first row (u64) and the step (float64).
constexpr std::size_t kFilteredBytes = kRelationBytes + 24, kRowTimesBytes = kRelationBytes + 16;

std::string relationBlob(const ChunkRelation& r) {
  std::string out(r.kind == 2 ? kFilteredBytes : r.kind == 3 ? kRowTimesBytes : kRelationBytes, '\0');
  out[0] = static_cast<char>(kFormat);
  out[1] = static_cast<char>(relation);
  out[2] = static_cast<char>(r.kind);
  out[3] = static_cast<char>(r.a & 0xff);
  out[4] = static_cast<char>((r.a >> 8) & 0xff);
  out[5] = static_cast<char>(r.b & 0xff);
  out[6] = static_cast<char>((r.b >> 8) & 0xff);
  if (r.kind == 2) {
    std::memcpy(out.data() + 7, &r.alpha, 8);
    std::memcpy(out.data() + 15, &r.beta, 8);
    std::memcpy(out.data() + 23, &r.first, 8);
  } else if (r.kind == 3) {
    const std::uint64_t row0 = r.row0;
    std::memcpy(out.data() + 7, &row0, 8);
    std::memcpy(out.data() + 15, &r.alpha, 8);
  }
  return out;
}

// The rule of a filtered difference and of row times, as the run computes them
// (lab::Derivation); the encoder checks them on the values, the decoder applies them.
double filtered(double alpha, double beta, double prev, double x, double xPrev) { return alpha * prev + beta * (x - xPrev); }
double rowTime(std::uint64_t row, double step) { return static_cast<double>(row) * step; }

}  // namespace

namespace series_format {
// The values of a relation from its referents' values (b unused but for kind 1, a for kind 3).
void applyRelation(const ChunkRelation& r, std::span<const double> a, std::span<const double> b, std::span<double> out) {
  if ((r.kind != 3 && a.size() != out.size()) || (r.kind == 1 && b.size() != out.size()))
    throw DbError("series chunk: a relation to a channel of another length");
  const std::size_t n = out.size();
  switch (r.kind) {
    case 0: std::copy(a.begin(), a.end(), out.begin()); break;
    case 1:
      for (std::size_t i = 0; i < n; ++i) out[i] = a[i] - b[i];
      break;
    case 2:
      if (n) out[0] = r.first;
      for (std::size_t i = 1; i < n; ++i) out[i] = filtered(r.alpha, r.beta, out[i - 1], a[i], a[i - 1]);
      break;
    default:
      for (std::size_t i = 0; i < n; ++i) out[i] = rowTime(r.row0 + i, r.alpha);
      break;
  }
}

}  // namespace series_format

std::vector<std::string> encodeChunkGroup(const std::vector<std::span<const double>>& columns, bool best,
                                          std::span<const lab::Derivation> rules, std::size_t firstRow) {
  const std::size_t nc = columns.size();
  std::vector<std::string> out(nc);
  std::vector<std::size_t> direct;  // channels stored as values: the only ones referred to
  std::vector<char> isDirect(nc, 0);
  for (std::size_t c = 0; c < nc; ++c) {
    const auto col = columns[c];
    bool done = false;
    // A rule the run declared for the channel, where it holds on every row.
    if (c < rules.size() && nc <= 0xffff && !col.empty()) {
      const auto& d = rules[c];
      if (d.kind == lab::Derivation::Kind::row_times) {
        if (holds(col, [&](std::size_t i) { return rowTime(firstRow + i, d.a); })) {
          ChunkRelation r;
          r.kind = 3, r.row0 = firstRow, r.alpha = d.a;
          out[c] = relationBlob(r);
          done = true;
        }
      } else if (d.kind == lab::Derivation::Kind::filtered_difference && d.of >= 0 &&
                 static_cast<std::size_t>(d.of) < c && isDirect[static_cast<std::size_t>(d.of)] &&
                 columns[static_cast<std::size_t>(d.of)].size() == col.size()) {
        const auto x = columns[static_cast<std::size_t>(d.of)];
        if (holds(col, [&](std::size_t i) { return i == 0 ? col[0] : filtered(d.a, d.b, col[i - 1], x[i], x[i - 1]); })) {
          ChunkRelation r;
          r.kind = 2, r.a = static_cast<std::size_t>(d.of), r.alpha = d.a, r.beta = d.b, r.first = col[0];
          out[c] = relationBlob(r);
          done = true;
        }
      }
    }
    if (!done && nc <= 0xffff) {
      for (std::size_t a : direct)
        if (columns[a].size() == col.size() && holds(col, [&](std::size_t i) { return columns[a][i]; })) {
          out[c] = relationBlob({0, a, 0});
          done = true;
          break;
        }
      for (std::size_t ia = 0; !done && ia < direct.size(); ++ia)
        for (std::size_t ib = 0; !done && ib < direct.size(); ++ib) {
          const std::size_t a = direct[ia], b = direct[ib];
          if (a == b || columns[a].size() != col.size() || columns[b].size() != col.size()) continue;
          if (holds(col, [&](std::size_t i) { return columns[a][i] - columns[b][i]; })) {
            out[c] = relationBlob({1, a, b});
            done = true;
          }
        }
    }
    if (!done) {
      out[c] = encodeChunk(col, best);
      direct.push_back(c);
      isDirect[c] = 1;
    }
  }
  return out;
}

std::optional<ChunkRelation> chunkRelation(const void* blob, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(blob);
  if (bytes < kRelationBytes || p[0] != kFormat || p[1] != relation) return std::nullopt;
  const unsigned kind = p[2];
  if (kind > 3) throw DbError("series chunk: unknown relation");
  if (bytes != (kind == 2 ? kFilteredBytes : kind == 3 ? kRowTimesBytes : kRelationBytes))
    throw DbError("series chunk: a relation of the wrong size");
  ChunkRelation r{kind, static_cast<std::size_t>(p[3] | (p[4] << 8)), static_cast<std::size_t>(p[5] | (p[6] << 8))};
  if (kind == 2) {
    std::memcpy(&r.alpha, p + 7, 8);
    std::memcpy(&r.beta, p + 15, 8);
    std::memcpy(&r.first, p + 23, 8);
  } else if (kind == 3) {
    std::uint64_t row0 = 0;
    std::memcpy(&row0, p + 7, 8);
    r.row0 = static_cast<std::size_t>(row0);
    std::memcpy(&r.alpha, p + 15, 8);
  }
  return r;
}

void decodeChunkGroup(const std::vector<std::string>& blobs, std::vector<std::span<double>> out) {
  if (out.size() != blobs.size()) throw DbError("series chunk group: " + std::to_string(blobs.size()) + " blobs for " +
                                                std::to_string(out.size()) + " channels");
  std::vector<std::optional<ChunkRelation>> rel(blobs.size());
  for (std::size_t c = 0; c < blobs.size(); ++c) {
    rel[c] = chunkRelation(blobs[c].data(), blobs[c].size());
    if (!rel[c]) decodeChunk(blobs[c].data(), blobs[c].size(), out[c]);
  }
  for (std::size_t c = 0; c < blobs.size(); ++c) {
    if (!rel[c]) continue;
    const auto& r = *rel[c];
    if (r.kind == 3) {
      applyRelation(r, {}, {}, out[c]);
      continue;
    }
    if (r.a >= blobs.size() || r.b >= blobs.size() || rel[r.a] || (r.kind == 1 && rel[r.b]))
      throw DbError("series chunk: a relation to a channel not stored as values");
    applyRelation(r, out[r.a], out[r.b], out[c]);
  }
}
}  // namespace rl::db
