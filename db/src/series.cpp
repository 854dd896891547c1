#include "robustlab/db/series.hpp"

#include "robustlab/db/sqlite.hpp"

#include <zstd.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <map>

namespace rl::db {

static_assert(std::endian::native == std::endian::little, "series blobs hold little-endian float64 bit patterns");

namespace {

constexpr unsigned char kFormat = 1;
constexpr int kLevel = 3;
// Transforms 0–3 (format 1 as first written): none, delta, xor with the previous value, second-order
// delta, the residuals kept in two's complement. 16 + p: the p-th order difference (p = 0…kMaxOrder)
// with the residuals zigzag-coded (small negative ones have zero high bytes, like small positive ones).
// 32: a relation to other channels of the same rows (encodeChunkGroup), 7 bytes in all.
enum Transform : unsigned char { none = 0, delta = 1, xorPrev = 2, delta2 = 3, zigzag0 = 16, relation = 32, stored = 255 };
constexpr std::size_t kRelationBytes = 7;
constexpr int kMaxOrder = 6;

bool isZigzag(unsigned t) { return t >= zigzag0 && t <= zigzag0 + kMaxOrder; }

std::uint64_t zigzag(std::uint64_t v) { return (v << 1) ^ (0 - (v >> 63)); }
std::uint64_t unzigzag(std::uint64_t v) { return (v >> 1) ^ (0 - (v & 1)); }

// w ← its first difference (w[-1] taken as 0), in place, wrapping.
void differenceInPlace(std::vector<std::uint64_t>& w) {
  std::uint64_t prev = 0;
  for (auto& x : w) {
    const std::uint64_t cur = x;
    x = cur - prev;
    prev = cur;
  }
}

// w ← its running sum: the inverse of differenceInPlace.
void prefixSumInPlace(std::vector<std::uint64_t>& w) {
  std::uint64_t acc = 0;
  for (auto& x : w) x = acc += x;
}

// The cost estimate of residuals: their significant bits once zigzag-coded.
std::uint64_t significantBits(const std::vector<std::uint64_t>& w) {
  std::uint64_t bits = 0;
  for (auto x : w) bits += static_cast<std::uint64_t>(std::bit_width(zigzag(x)));
  return bits;
}

struct Contexts {
  ZSTD_CCtx* c = ZSTD_createCCtx();
  ZSTD_DCtx* d = ZSTD_createDCtx();
  ~Contexts() {
    ZSTD_freeCCtx(c);
    ZSTD_freeDCtx(d);
  }
};
Contexts& contexts() {
  thread_local Contexts ctx;
  return ctx;
}

// The residuals of transform t (xorPrev or zigzag0 + p) of the bit patterns u.
void forward(const std::vector<std::uint64_t>& u, unsigned t, std::vector<std::uint64_t>& w) {
  w = u;
  if (t == xorPrev) {
    for (std::size_t i = w.size(); i-- > 1;) w[i] ^= u[i - 1];
    return;
  }
  for (unsigned p = 0; p < t - zigzag0; ++p) differenceInPlace(w);
  for (auto& x : w) x = zigzag(x);
}

// Undoes any transform, the first written ones (0–3) included.
void inverse(std::vector<std::uint64_t>& w, unsigned t) {
  const std::size_t n = w.size();
  if (isZigzag(t)) {
    for (auto& x : w) x = unzigzag(x);
    for (unsigned p = 0; p < t - zigzag0; ++p) prefixSumInPlace(w);
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t p1 = i >= 1 ? w[i - 1] : 0, p2 = i >= 2 ? w[i - 2] : 0;
    switch (t) {
      case delta: w[i] = w[i] + p1; break;
      case xorPrev: w[i] = w[i] ^ p1; break;
      case delta2: w[i] = w[i] + (2 * p1 - p2); break;
      default: break;
    }
  }
}

// The orders of difference worth a trial compression: the two whose residuals
// have the fewest significant bits.
std::pair<unsigned, unsigned> likelyOrders(const std::vector<std::uint64_t>& u) {
  std::vector<std::uint64_t> w = u;
  std::uint64_t bestBits = ~0ULL, secondBits = ~0ULL;
  unsigned best = 1, second = 0;
  for (unsigned p = 0; p <= kMaxOrder; ++p) {
    if (p) differenceInPlace(w);
    const auto bits = significantBits(w);
    if (bits < bestBits) {
      second = best, secondBits = bestBits;
      best = p, bestBits = bits;
    } else if (bits < secondBits) {
      second = p, secondBits = bits;
    }
  }
  return {best, second};
}

// Byte b of value i goes to b·n + i.
void shuffle(const std::vector<std::uint64_t>& w, std::string& out) {
  const std::size_t n = w.size();
  out.resize(n * 8);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t b = 0; b < 8; ++b) out[b * n + i] = static_cast<char>((w[i] >> (8 * b)) & 0xff);
}

void unshuffle(const unsigned char* in, std::size_t n, std::vector<std::uint64_t>& w) {
  w.assign(n, 0);
  for (std::size_t b = 0; b < 8; ++b)
    for (std::size_t i = 0; i < n; ++i) w[i] |= static_cast<std::uint64_t>(in[b * n + i]) << (8 * b);
}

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

}  // namespace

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

std::string encodeChunk(std::span<const double> values, bool bestOf) {
  const std::size_t n = values.size();
  std::vector<std::uint64_t> u(n), w;
  if (n) std::memcpy(u.data(), values.data(), n * 8);
  std::string shuffled, best;
  unsigned char bestT = stored;
  std::string frame(ZSTD_compressBound(n * 8), '\0');
  // Candidates: the two orders of difference whose residuals are smallest, and
  // xor with the previous value; compared at zstd's fastest level, the winner
  // of a chunk that stays is then compressed at kLevel. A partial chunk (the
  // next flush rewrites it) takes the first difference at once.
  std::vector<unsigned> candidates;
  if (bestOf) {
    const auto [a, b] = likelyOrders(u);
    candidates = {zigzag0 + a, zigzag0 + b, xorPrev};
  } else {
    candidates = {zigzag0 + 1};
  }
  for (unsigned t : candidates) {
    forward(u, t, w);
    shuffle(w, shuffled);
    const std::size_t size =
        ZSTD_compressCCtx(contexts().c, frame.data(), frame.size(), shuffled.data(), shuffled.size(), 1);
    if (ZSTD_isError(size)) continue;
    if (best.empty() || size < best.size()) {
      best.assign(frame.data(), size);
      bestT = static_cast<unsigned char>(t);
    }
  }
  if (bestOf && !best.empty()) {
    forward(u, bestT, w);
    shuffle(w, shuffled);
    const std::size_t size =
        ZSTD_compressCCtx(contexts().c, frame.data(), frame.size(), shuffled.data(), shuffled.size(), kLevel);
    if (!ZSTD_isError(size) && size < best.size()) best.assign(frame.data(), size);
  }
  std::string out;
  if (best.empty() || best.size() + 2 >= n * 8) {
    // Incompressible: kept as is (still 2 bytes longer than raw, so never taken for format 0).
    out.resize(2 + n * 8);
    out[0] = static_cast<char>(kFormat);
    out[1] = static_cast<char>(stored);
    if (n) std::memcpy(out.data() + 2, values.data(), n * 8);
    return out;
  }
  out.reserve(2 + best.size());
  out += static_cast<char>(kFormat);
  out += static_cast<char>(bestT);
  out += best;
  return out;
}

void decodeChunk(const void* blob, std::size_t bytes, std::span<double> out) {
  const auto* p = static_cast<const unsigned char*>(blob);
  const std::size_t n = out.size();
  if (bytes == n * 8) {  // format 0: raw float64 (databases before compression)
    if (n) std::memcpy(out.data(), p, n * 8);
    return;
  }
  if (bytes < 2 || p[0] != kFormat) throw DbError("series chunk: unknown format");
  const auto t = static_cast<Transform>(p[1]);
  if (t == relation) throw DbError("series chunk: a relation to other channels, decoded with them (readSeries)");
  if (t == stored) {
    if (bytes != 2 + n * 8) throw DbError("series chunk: stored chunk of the wrong size");
    if (n) std::memcpy(out.data(), p + 2, n * 8);
    return;
  }
  if (t != none && t != delta && t != xorPrev && t != delta2 && !isZigzag(t)) throw DbError("series chunk: unknown transform");
  std::string shuffled(n * 8, '\0');
  const std::size_t got = ZSTD_decompressDCtx(contexts().d, shuffled.data(), shuffled.size(), p + 2, bytes - 2);
  if (ZSTD_isError(got) || got != n * 8)
    throw DbError(std::string("series chunk: damaged (") + (ZSTD_isError(got) ? ZSTD_getErrorName(got) : "wrong size") + ")");
  std::vector<std::uint64_t> w;
  unshuffle(reinterpret_cast<const unsigned char*>(shuffled.data()), n, w);
  inverse(w, t);
  if (n) std::memcpy(out.data(), w.data(), n * 8);
}

void writeSeries(sqlite3* db, long long id, const lab::Recorder& rec, std::size_t from, std::size_t to, bool final) {
  to = std::min(to, rec.published());
  if (to <= from) return;
  Stmt s(db, "INSERT OR REPLACE INTO series (run_id, channel, chunk, first_row, count, data) VALUES (?,?,?,?,?,?)");
  const std::size_t nc = rec.channelCount();
  std::vector<lab::Derivation> rules;
  for (const auto& ch : rec.channels()) rules.push_back(ch.derivation);
  std::vector<double> buf(kSeriesChunkRows * nc);
  std::vector<std::span<const double>> columns(nc);
  for (std::size_t k = from / kSeriesChunkRows; k * kSeriesChunkRows < to; ++k) {
    const std::size_t a = k * kSeriesChunkRows, b = std::min(to, a + kSeriesChunkRows);
    for (std::size_t c = 0; c < nc; ++c) {
      double* col = buf.data() + c * kSeriesChunkRows;
      for (std::size_t r = a; r < b; ++r) col[r - a] = rec.at(r, c);
      columns[c] = std::span<const double>(col, b - a);
    }
    // A chunk that is full, or the run's last, stays: the best encoding. A partial one
    // is rewritten by the next flush: a quick one.
    const bool stays = final || b - a == kSeriesChunkRows;
    const auto blobs = encodeChunkGroup(columns, stays, rules, a);
    for (std::size_t c = 0; c < nc; ++c) {
      const std::string& blob = blobs[c];
      s.bind(1, id).bind(2, static_cast<long long>(c)).bind(3, static_cast<long long>(k));
      s.bind(4, static_cast<long long>(a)).bind(5, static_cast<long long>(b - a)).bindBlob(6, blob.data(), blob.size());
      s.run();
    }
  }
}

std::unique_ptr<lab::Recorder> readSeries(sqlite3* db, long long id, const std::vector<lab::Channel>& layout,
                                          std::size_t first, std::size_t count,
                                          const std::vector<std::size_t>& channels) {
  std::vector<lab::Channel> picked;
  std::string list;
  std::map<std::size_t, std::size_t> column;  // stored channel → column in the result
  for (std::size_t c : channels) {
    if (c >= layout.size()) throw DbError("run " + std::to_string(id) + ": no channel " + std::to_string(c));
    column[c] = picked.size();
    picked.push_back(layout[c]);
    if (!list.empty()) list += ',';
    list += std::to_string(c);
  }
  auto rec = std::make_unique<lab::Recorder>(std::move(picked), count);
  if (count == 0 || channels.empty()) return rec;
  Stmt s(db, "SELECT channel, first_row, count, data FROM series WHERE run_id=?1 AND channel IN (" + list +
                 ") AND first_row < ?2 AND first_row + count > ?3 ORDER BY first_row, channel");
  s.bind(1, id).bind(2, static_cast<long long>(first + count)).bind(3, static_cast<long long>(first));
  const std::size_t nc = channels.size();
  std::vector<std::vector<double>> cols(nc);
  // Channels stored as a relation to others (encodeChunkGroup): resolved once the
  // group's chunks are read, from the requested channels or, when a referent was
  // not asked for, from its own chunk.
  std::vector<std::optional<ChunkRelation>> rels(nc);
  std::map<std::size_t, std::vector<double>> referents;  // stored channel → its values in this group
  Stmt ref(db, "SELECT count, data FROM series WHERE run_id=?1 AND channel=?2 AND first_row=?3");
  std::size_t next = first;  // next row to fill
  long long groupFirst = -1;
  std::size_t groupCount = 0, groupSeen = 0;
  auto referent = [&](std::size_t channel) -> std::span<const double> {
    if (const auto it = column.find(channel); it != column.end()) {
      if (rels[it->second]) throw DbError("run " + std::to_string(id) + ": series chunk: a relation to a relation");
      return cols[it->second];
    }
    auto& values = referents[channel];
    if (values.empty()) {
      ref.reset();
      ref.bind(1, id).bind(2, static_cast<long long>(channel)).bind(3, groupFirst);
      if (!ref.step())
        throw DbError("run " + std::to_string(id) + ": series chunk at row " + std::to_string(groupFirst) +
                      " refers to channel " + std::to_string(channel) + ", which is missing");
      if (static_cast<std::size_t>(ref.i64(0)) != groupCount)
        throw DbError("run " + std::to_string(id) + ": series chunks of unequal length");
      std::size_t bytes = 0;
      const void* blob = ref.blob(1, &bytes);
      if (chunkRelation(blob, bytes)) throw DbError("run " + std::to_string(id) + ": series chunk: a relation to a relation");
      values.resize(groupCount);
      decodeChunk(blob, bytes, values);
    }
    return values;
  };
  auto flush = [&] {
    if (groupFirst < 0) return;
    if (groupSeen != nc)
      throw DbError("run " + std::to_string(id) + ": series chunk at row " + std::to_string(groupFirst) + " is missing a channel");
    for (std::size_t c = 0; c < nc; ++c)
      if (rels[c]) {
        if (rels[c]->a >= layout.size() || rels[c]->b >= layout.size())
          throw DbError("run " + std::to_string(id) + ": series chunk: a relation to a channel the run does not have");
        if (rels[c]->row0 != static_cast<std::size_t>(groupFirst) && rels[c]->kind == 3)
          throw DbError("run " + std::to_string(id) + ": series chunk at row " + std::to_string(groupFirst) +
                        " says it starts at row " + std::to_string(rels[c]->row0));
        applyRelation(*rels[c], rels[c]->kind == 3 ? std::span<const double>() : referent(rels[c]->a),
                      rels[c]->kind == 1 ? referent(rels[c]->b) : std::span<const double>(), cols[c]);
      }
    referents.clear();
    const auto g = static_cast<std::size_t>(groupFirst);
    if (g > next) throw DbError("run " + std::to_string(id) + ": series rows " + std::to_string(next) + "… are missing");
    const std::size_t end = std::min(g + groupCount, first + count);
    if (end > next && !rec->reserveAhead(end - next)) throw DbError("out of memory loading run " + std::to_string(id));
    for (std::size_t r = next; r < end; ++r) {
      auto row = rec->beginRow();
      if (row.empty()) throw DbError("out of memory loading run " + std::to_string(id));
      for (std::size_t c = 0; c < nc; ++c) row[c] = cols[c][r - g];
      rec->commitRow();
    }
    next = std::max(next, end);
  };
  while (s.step()) {
    const auto c = static_cast<std::size_t>(s.i64(0));
    const long long f = s.i64(1);
    const auto n = static_cast<std::size_t>(s.i64(2));
    if (f != groupFirst) {
      flush();
      groupFirst = f;
      groupCount = n;
      groupSeen = 0;
    }
    if (n != groupCount) throw DbError("run " + std::to_string(id) + ": series chunks of unequal length");
    std::size_t bytes = 0;
    const void* blob = s.blob(3, &bytes);
    const std::size_t k = column.at(c);
    auto& col = cols[k];
    col.resize(n);
    rels[k] = chunkRelation(blob, bytes);
    if (!rels[k]) decodeChunk(blob, bytes, col);
    ++groupSeen;
  }
  flush();
  if (next < first + count)
    throw DbError("run " + std::to_string(id) + ": series rows " + std::to_string(next) + "… are missing");
  return rec;
}

void convertRawSeries(sqlite3* db) {
  // Raw chunks are exactly count·8 bytes; everything else is already encoded.
  std::vector<long long> rowids;
  {
    Stmt s(db, "SELECT rowid FROM series WHERE length(data) = count * 8");
    while (s.step()) rowids.push_back(s.i64(0));
  }
  Stmt get(db, "SELECT count, data FROM series WHERE rowid=?");
  Stmt put(db, "UPDATE series SET data=? WHERE rowid=?");
  std::vector<double> values;
  for (long long rowid : rowids) {
    get.bind(1, rowid);
    if (!get.step()) continue;
    values.resize(static_cast<std::size_t>(get.i64(0)));
    std::size_t bytes = 0;
    const void* blob = get.blob(1, &bytes);
    decodeChunk(blob, bytes, values);
    get.reset();
    const std::string encoded = encodeChunk(values);
    put.bindBlob(1, encoded.data(), encoded.size()).bind(2, rowid);
    put.run();
  }
}

}  // namespace rl::db
