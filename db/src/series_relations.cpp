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
#include <cmath>
#include <initializer_list>
#include <locale>
#include <random>
#include <sstream>

#include <zstd.h>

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
// chunk's first value (float64); for kind 3 the chunk's first row (u64) and the
// step (float64); for kind 4 the seed (u64), the noise and the quantum
// (float64), the draws a row (u16), the chunk's first row (u64) and the
// generator's state there (u32 length + zstd of its text; none at row 0).
constexpr std::size_t kFilteredBytes = kRelationBytes + 24, kRowTimesBytes = kRelationBytes + 16,
                      kSensorBytes = kRelationBytes + 38;

std::string relationBlob(const ChunkRelation& r) {
  std::string out(kRelationBytes, '\0');
  out[0] = static_cast<char>(kFormat);
  out[1] = static_cast<char>(relation);
  out[2] = static_cast<char>(r.kind);
  out[3] = static_cast<char>(r.a & 0xff);
  out[4] = static_cast<char>((r.a >> 8) & 0xff);
  out[5] = static_cast<char>(r.b & 0xff);
  out[6] = static_cast<char>((r.b >> 8) & 0xff);
  if (r.kind == 2) {
    put(out, r.alpha);
    put(out, r.beta);
    put(out, r.first);
  } else if (r.kind == 3) {
    put(out, static_cast<std::uint64_t>(r.row0));
    put(out, r.alpha);
  } else if (r.kind == 4) {
    put(out, r.seed);
    put(out, r.alpha);
    put(out, r.beta);
    put(out, static_cast<std::uint16_t>(r.draws));
    put(out, static_cast<std::uint64_t>(r.row0));
    std::string z;
    if (!r.state.empty()) {
      z.resize(ZSTD_compressBound(r.state.size()));
      const std::size_t n = ZSTD_compress(z.data(), z.size(), r.state.data(), r.state.size(), 3);
      if (ZSTD_isError(n)) return {};
      z.resize(n);
    }
    put(out, static_cast<std::uint32_t>(z.size()));
    out += z;
  }
  return out;
}

// The rules as the run computes them (lab::Derivation); the encoder checks
// them by decoding, the decoder applies them.
double filtered(double alpha, double beta, double prev, double x, double xPrev) { return alpha * prev + beta * (x - xPrev); }
double rowTime(std::uint64_t row, double step) { return static_cast<double>(row) * step; }

// The measured position as sim::Sensor::measure makes it: the true position
// plus noise·(2u − 1), u the 53-bit uniform of the lane's draw of the row from
// std::mt19937_64, then quantised.
// The draws of one row range, kept per thread for the range's other joints:
// their rules share the generator (same seed, draws a row, first row and state).
struct RangeDraws {
  bool valid = false;
  std::uint64_t seed = 0;
  unsigned draws = 0;
  std::size_t row0 = 0, rows = 0;
  std::string state;
  std::vector<std::uint64_t> values;  // rows · draws, row by row
};

const std::vector<std::uint64_t>& drawsOf(const ChunkRelation& r, std::size_t rows) {
  thread_local RangeDraws cache;
  if (cache.valid && cache.seed == r.seed && cache.draws == r.draws && cache.row0 == r.row0 && cache.rows == rows &&
      cache.state == r.state)
    return cache.values;
  cache.valid = false;
  std::mt19937_64 g;
  if (r.state.empty()) {
    g.seed(r.seed);
  } else {
    std::istringstream in(r.state);
    in.imbue(std::locale::classic());
    in >> g;
    if (!in) throw DbError("series chunk: a damaged generator state");
  }
  cache.values.resize(rows * r.draws);
  for (auto& v : cache.values) v = g();
  cache.seed = r.seed, cache.draws = r.draws, cache.row0 = r.row0, cache.rows = rows, cache.state = r.state;
  cache.valid = true;
  return cache.values;
}

void sensorValues(const ChunkRelation& r, std::span<const double> truth, std::span<double> out) {
  const std::size_t n = out.size();
  const std::vector<std::uint64_t>* draws = r.alpha > 0 ? &drawsOf(r, n) : nullptr;
  for (std::size_t i = 0; i < n; ++i) {
    double x = truth[i];
    if (draws) {
      const std::uint64_t v = (*draws)[i * r.draws + r.b];
      const double u = static_cast<double>(v >> 11) * 0x1.0p-53;
      x += r.alpha * (2 * u - 1);
    }
    if (r.beta > 0) x = r.beta * std::round(x / r.beta);
    out[i] = x;
  }
}


}  // namespace

namespace series_format {
// The values of a relation from its referents' values (b used by kind 1 only, a by kinds 0–2 and 4).
void applyRelation(const ChunkRelation& r, std::span<const std::span<const double>> refs, std::span<double> out) {
  if (r.kind == 5) return predictionValues(r, refs, out);
  if (refs.size() != relationReferents(r).size()) throw DbError("series chunk: a relation without its referents");
  const std::span<const double> a = refs.empty() ? std::span<const double>() : refs[0];
  const std::span<const double> b = r.kind == 1 ? refs[1] : std::span<const double>();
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
    case 3:
      for (std::size_t i = 0; i < n; ++i) out[i] = rowTime(r.row0 + i, r.alpha);
      break;
    default: sensorValues(r, a, out); break;
  }
}

std::vector<char> closureOf(const std::vector<std::vector<std::size_t>>& refs, std::size_t x) {
  std::vector<char> seen(refs.size(), 0);
  std::vector<std::size_t> stack = {x};
  while (!stack.empty()) {
    const std::size_t k = stack.back();
    stack.pop_back();
    if (k >= refs.size() || seen[k]) continue;
    seen[k] = 1;
    for (std::size_t r : refs[k]) stack.push_back(r);
  }
  return seen;
}
}  // namespace series_format

std::vector<std::size_t> relationReferents(const ChunkRelation& r) {
  if (r.kind == 3) return {};
  if (r.kind == 1) return {r.a, r.b};
  if (r.kind == 5) return r.refs;
  return {r.a};
}

std::vector<std::size_t> chunksRead(const std::vector<std::string>& blobs) {
  std::vector<std::vector<std::size_t>> refs(blobs.size());
  for (std::size_t c = 0; c < blobs.size(); ++c)
    if (const auto r = chunkRelation(blobs[c].data(), blobs[c].size())) refs[c] = relationReferents(*r);
  std::vector<std::size_t> out(blobs.size());
  for (std::size_t c = 0; c < blobs.size(); ++c) {
    const auto seen = closureOf(refs, c);
    out[c] = static_cast<std::size_t>(std::count(seen.begin(), seen.end(), 1));
  }
  return out;
}

std::vector<std::string> encodeChunkGroup(const std::vector<std::span<const double>>& columns, bool best,
                                          std::span<const lab::Derivation> rules, std::size_t firstRow) {
  using K = lab::Derivation::Kind;
  const std::size_t nc = columns.size();
  std::vector<std::string> out(nc);
  if (nc > 0xffff) {
    for (std::size_t c = 0; c < nc; ++c) out[c] = encodeChunk(columns[c], best);
    return out;
  }
  // 1. The rules the run declared, where they hold: checked by decoding the rule
  //    from the referent's values and comparing every row bit for bit.
  std::vector<long> ref(nc, -1);  // a ruled channel's referent (−1: none)
  std::vector<char> ruled(nc, 0);
  for (std::size_t c = 0; c < nc && c < rules.size(); ++c) {
    const auto& d = rules[c];
    const auto col = columns[c];
    if (d.kind == K::none || col.empty()) continue;
    ChunkRelation r;
    std::span<const double> x;
    if (d.kind == K::row_times) {
      r.kind = 3, r.row0 = firstRow, r.alpha = d.a;
    } else {
      if (d.of < 0 || static_cast<std::size_t>(d.of) >= nc || static_cast<std::size_t>(d.of) == c) continue;
      x = columns[static_cast<std::size_t>(d.of)];
      if (x.size() != col.size()) continue;
      r.a = static_cast<std::size_t>(d.of);
      if (d.kind == K::filtered_difference) {
        r.kind = 2, r.alpha = d.a, r.beta = d.b, r.first = col[0];
      } else if (d.kind == K::sensor && d.draws > 0 && d.lane >= 0 && d.lane < d.draws && d.draws <= 0xffff) {
        r.kind = 4, r.b = static_cast<std::size_t>(d.lane), r.seed = d.seed, r.alpha = d.a, r.beta = d.b;
        r.draws = static_cast<unsigned>(d.draws), r.row0 = firstRow;
        if (firstRow > 0 && d.a > 0) {
          std::mt19937_64 g(d.seed);
          g.discard(static_cast<unsigned long long>(firstRow) * static_cast<unsigned long long>(d.draws));
          std::ostringstream os;
          os.imbue(std::locale::classic());
          os << g;
          r.state = os.str();
        }
      } else {
        continue;
      }
    }
    std::string blob = relationBlob(r);
    if (blob.empty()) continue;
    const auto back = chunkRelation(blob.data(), blob.size());
    std::vector<double> v(col.size());
    const std::span<const double> xs[1] = {x};
    applyRelation(*back, std::span<const std::span<const double>>(xs, r.kind == 3 ? 0 : 1), v);
    if (!holds(col, [&](std::size_t i) { return v[i]; })) continue;
    out[c] = std::move(blob);
    ruled[c] = 1;
    ref[c] = r.kind == 3 ? -1 : static_cast<long>(r.a);
  }
  // No rule may end in a loop of rules (each chain ends at a channel stored as values).
  for (std::size_t c = 0; c < nc; ++c) {
    long k = ref[c];
    std::size_t steps = 0;
    while (k >= 0 && ruled[static_cast<std::size_t>(k)] && steps++ <= nc) k = ref[static_cast<std::size_t>(k)];
    if (steps > nc) ruled[c] = 0, ref[c] = -1, out[c].clear();
  }
  // 2. What a rule refers to is stored as values or is a rule itself, never a copy
  //    or difference; copies and differences refer to channels stored as values or ruled.
  std::vector<char> pinned(nc, 0);
  for (std::size_t c = 0; c < nc; ++c)
    if (ruled[c] && ref[c] >= 0) pinned[static_cast<std::size_t>(ref[c])] = 1;
  std::vector<std::size_t> referable;
  for (std::size_t c = 0; c < nc; ++c)
    if (ruled[c]) referable.push_back(c);
  for (std::size_t c = 0; c < nc; ++c) {
    if (ruled[c]) continue;
    const auto col = columns[c];
    bool done = false;
    if (!pinned[c]) {
      for (std::size_t a : referable)
        if (columns[a].size() == col.size() && holds(col, [&](std::size_t i) { return columns[a][i]; })) {
          out[c] = relationBlob({0, a, 0});
          done = true;
          break;
        }
      for (std::size_t ia = 0; !done && ia < referable.size(); ++ia)
        for (std::size_t ib = 0; !done && ib < referable.size(); ++ib) {
          const std::size_t a = referable[ia], b = referable[ib];
          if (a == b || columns[a].size() != col.size() || columns[b].size() != col.size()) continue;
          if (holds(col, [&](std::size_t i) { return columns[a][i] - columns[b][i]; })) {
            out[c] = relationBlob({1, a, b});
            done = true;
          }
        }
    }
    if (!done) referable.push_back(c);  // stored as values (encoded below) or as a prediction
  }
  // 3. Channels a linear prediction from the others stores in fewer bytes than their values
  //    (series_regression.cpp), for chunks that stay; the rest as values.
  std::vector<char> values(nc, 0);
  std::vector<std::vector<std::size_t>> refs(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    if (out[c].empty()) values[c] = 1;
    else if (const auto r = chunkRelation(out[c].data(), out[c].size())) refs[c] = relationReferents(*r);
  }
  if (best) predictChannels(columns, out, values, refs);
  for (std::size_t c = 0; c < nc; ++c)
    if (out[c].empty()) out[c] = encodeChunk(columns[c], best);
  return out;
}

std::optional<ChunkRelation> chunkRelation(const void* blob, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(blob);
  if (bytes < kRelationBytes || p[0] != kFormat || p[1] != relation) return std::nullopt;
  const unsigned kind = p[2];
  if (kind > 5) throw DbError("series chunk: unknown relation");
  if (kind == 5) {
    ChunkRelation r{5};
    parsePrediction(p + kRelationBytes, bytes - kRelationBytes, r);
    return r;
  }
  const std::size_t expected = kind == 2 ? kFilteredBytes : kind == 3 ? kRowTimesBytes : kind == 4 ? kSensorBytes : kRelationBytes;
  if (kind == 4 ? bytes < expected : bytes != expected) throw DbError("series chunk: a relation of the wrong size");
  ChunkRelation r{kind, static_cast<std::size_t>(p[3] | (p[4] << 8)), static_cast<std::size_t>(p[5] | (p[6] << 8))};
  const unsigned char* q = p + kRelationBytes;
  if (kind == 2) {
    r.alpha = get<double>(q);
    r.beta = get<double>(q + 8);
    r.first = get<double>(q + 16);
  } else if (kind == 3) {
    r.row0 = static_cast<std::size_t>(get<std::uint64_t>(q));
    r.alpha = get<double>(q + 8);
  } else if (kind == 4) {
    r.seed = get<std::uint64_t>(q);
    r.alpha = get<double>(q + 8);
    r.beta = get<double>(q + 16);
    r.draws = get<std::uint16_t>(q + 24);
    r.row0 = static_cast<std::size_t>(get<std::uint64_t>(q + 26));
    const std::uint32_t z = get<std::uint32_t>(q + 34);
    if (bytes != expected + z || r.b >= r.draws) throw DbError("series chunk: a relation of the wrong size");
    if (z) {
      const unsigned long long size = ZSTD_getFrameContentSize(q + 38, z);
      if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN || size > (1u << 20))
        throw DbError("series chunk: a damaged generator state");
      r.state.resize(static_cast<std::size_t>(size));
      const std::size_t got = ZSTD_decompress(r.state.data(), r.state.size(), q + 38, z);
      if (ZSTD_isError(got) || got != r.state.size()) throw DbError("series chunk: a damaged generator state");
    }
  }
  return r;
}

void decodeChunkGroup(const std::vector<std::string>& blobs, std::vector<std::span<double>> out) {
  const std::size_t nc = blobs.size();
  if (out.size() != nc)
    throw DbError("series chunk group: " + std::to_string(nc) + " blobs for " + std::to_string(out.size()) + " channels");
  std::vector<std::optional<ChunkRelation>> rel(nc);
  std::vector<char> done(nc, 0);
  for (std::size_t c = 0; c < nc; ++c) {
    rel[c] = chunkRelation(blobs[c].data(), blobs[c].size());
    if (!rel[c]) {
      decodeChunk(blobs[c].data(), blobs[c].size(), out[c]);
      done[c] = 1;
    }
  }
  // Relations in the order of what they refer to (a rule may refer to a rule).
  for (bool progress = true; progress;) {
    progress = false;
    for (std::size_t c = 0; c < nc; ++c) {
      if (done[c]) continue;
      const auto& r = *rel[c];
      const auto refs = relationReferents(r);
      bool ready = true;
      for (std::size_t k : refs) {
        if (k >= nc) throw DbError("series chunk: a relation to a channel the group does not have");
        ready = ready && done[k];
      }
      if (!ready) continue;
      std::vector<std::span<const double>> in;
      for (std::size_t k : refs) in.emplace_back(out[k]);
      applyRelation(r, in, out[c]);
      done[c] = 1;
      progress = true;
    }
  }
  for (std::size_t c = 0; c < nc; ++c)
    if (!done[c]) throw DbError("series chunk: relations that refer to each other");
}

}  // namespace rl::db
