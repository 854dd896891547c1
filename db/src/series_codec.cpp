// The value codec of a series chunk (db/series.hpp): an integer transform of
// the float64 bit patterns, a byte shuffle and zstd; bit-exact on any build.
#include "robustlab/db/series.hpp"

#include "robustlab/db/error.hpp"
#include "series_format.hpp"

#include <zstd.h>

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>

namespace rl::db {

static_assert(std::endian::native == std::endian::little, "series blobs hold little-endian float64 bit patterns");

using namespace series_format;

namespace {

constexpr int kLevel = 3;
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

// The significant bits of the zigzag-coded differences of order 0…kMaxOrder of u, in one pass (w[-1] = 0).
std::array<std::uint64_t, kMaxOrder + 1> orderBits(const std::vector<std::uint64_t>& u) {
  std::array<std::uint64_t, kMaxOrder + 1> bits{}, prev{};
  for (const std::uint64_t x : u) {
    std::uint64_t d = x;
    for (unsigned p = 0; p <= kMaxOrder; ++p) {
      bits[p] += static_cast<std::uint64_t>(std::bit_width(zigzag(d)));
      const std::uint64_t next = d - prev[p];
      prev[p] = d;
      d = next;
    }
  }
  return bits;
}

// The order of difference whose zigzag-coded residuals have the fewest significant bits, and that count.
std::pair<unsigned, std::uint64_t> likelyOrder(const std::vector<std::uint64_t>& u) {
  const auto bits = orderBits(u);
  unsigned best = 0;
  for (unsigned p = 1; p <= kMaxOrder; ++p)
    if (bits[p] < bits[best]) best = p;
  return {best, bits[best]};
}

// The transform whose residuals have the fewest significant bits (zigzag-coded for the differences of
// order 0…kMaxOrder, as they are for xor with the previous value), and that count.
std::pair<unsigned, std::uint64_t> likelyTransform(const std::vector<std::uint64_t>& u) {
  auto [order, bestBits] = likelyOrder(u);
  unsigned best = zigzag0 + order;
  std::uint64_t xorBits = u.empty() ? 0 : static_cast<std::uint64_t>(std::bit_width(u[0]));
  for (std::size_t i = 1; i < u.size(); ++i) xorBits += static_cast<std::uint64_t>(std::bit_width(u[i] ^ u[i - 1]));
  if (xorBits < bestBits) best = xorPrev, bestBits = xorBits;
  return {best, bestBits};
}

// Byte b of value i goes to b·n + i.
void shuffle(const std::vector<std::uint64_t>& w, std::string& out) {
  const std::size_t n = w.size();
  out.resize(n * 8);
  for (std::size_t b = 0; b < 8; ++b) {
    auto* plane = reinterpret_cast<unsigned char*>(out.data()) + b * n;
    for (std::size_t i = 0; i < n; ++i) plane[i] = static_cast<unsigned char>(w[i] >> (8 * b));
  }
}

void unshuffle(const unsigned char* in, std::size_t n, std::vector<std::uint64_t>& w) {
  w.assign(n, 0);
  for (std::size_t b = 0; b < 8; ++b)
    for (std::size_t i = 0; i < n; ++i) w[i] |= static_cast<std::uint64_t>(in[b * n + i]) << (8 * b);
}

}  // namespace

namespace series_format {
std::uint64_t valueBits(std::span<const double> values) {
  std::vector<std::uint64_t> u(values.size());
  if (!u.empty()) std::memcpy(u.data(), values.data(), u.size() * 8);
  return likelyTransform(u).second;
}

std::string encodeResiduals(const std::vector<std::uint64_t>& residuals, std::uint64_t* bits) {
  // The order of difference whose zigzag-coded residuals have the fewest significant bits (a smooth
  // prediction error takes a difference or two), then one compression.
  const auto [order, orderBits] = likelyOrder(residuals);
  if (bits) *bits = orderBits;
  std::vector<std::uint64_t> w;
  forward(residuals, zigzag0 + order, w);
  std::string shuffled;
  shuffle(w, shuffled);
  std::string out(2 + ZSTD_compressBound(shuffled.size()), '\0');
  out[0] = static_cast<char>(kFormat);
  out[1] = static_cast<char>(zigzag0 + order);
  const std::size_t size =
      ZSTD_compressCCtx(contexts().c, out.data() + 2, out.size() - 2, shuffled.data(), shuffled.size(), kLevel);
  if (ZSTD_isError(size)) return {};
  out.resize(2 + size);
  return out;
}
}  // namespace series_format

std::string encodeChunk(std::span<const double> values, bool bestOf) {
  const std::size_t n = values.size();
  std::vector<std::uint64_t> u(n), w;
  if (n) std::memcpy(u.data(), values.data(), n * 8);
  std::string shuffled, best;
  // The transform whose residuals have the fewest significant bits, compressed once at kLevel (trial
  // compressions of the two likeliest orders and of xor made the presets' chunks 0.5 % smaller and a
  // store a third slower). A partial chunk (the next flush rewrites it) takes the first difference at
  // zstd's fastest level.
  const unsigned char bestT = static_cast<unsigned char>(bestOf ? likelyTransform(u).first : zigzag0 + 1);
  forward(u, bestT, w);
  shuffle(w, shuffled);
  std::string frame(ZSTD_compressBound(n * 8), '\0');
  const std::size_t size = ZSTD_compressCCtx(contexts().c, frame.data(), frame.size(), shuffled.data(), shuffled.size(),
                                             bestOf ? kLevel : 1);
  if (!ZSTD_isError(size)) best.assign(frame.data(), size);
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
  // Decompressed into the thread's buffer (kept between chunks), then one pass per value.
  thread_local std::vector<unsigned char> shuffled;
  if (shuffled.size() < n * 8) shuffled.resize(n * 8);
  const std::size_t got = ZSTD_decompressDCtx(contexts().d, shuffled.data(), n * 8, p + 2, bytes - 2);
  if (ZSTD_isError(got) || got != n * 8)
    throw DbError(std::string("series chunk: damaged (") + (ZSTD_isError(got) ? ZSTD_getErrorName(got) : "wrong size") + ")");
  if (isZigzag(t) && t - zigzag0 <= 3) {
    // The common transforms in one pass: gather the value's 8 bytes, undo the zigzag, then the running sums.
    const unsigned order = t - zigzag0;
    const unsigned char* b = shuffled.data();
    std::uint64_t s1 = 0, s2 = 0, s3 = 0;
    for (std::size_t i = 0; i < n; ++i) {
      std::uint64_t v = 0;
      for (std::size_t k = 0; k < 8; ++k) v |= static_cast<std::uint64_t>(b[k * n + i]) << (8 * k);
      v = unzigzag(v);
      if (order >= 1) v = s1 += v;
      if (order >= 2) v = s2 += v;
      if (order >= 3) v = s3 += v;
      out[i] = std::bit_cast<double>(v);
    }
    return;
  }
  std::vector<std::uint64_t> w;
  unshuffle(shuffled.data(), n, w);
  inverse(w, t);
  if (n) std::memcpy(out.data(), w.data(), n * 8);
}
}  // namespace rl::db
