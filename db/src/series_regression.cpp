// Kind 5 of the series relations (db/series.hpp): a channel predicted row by
// row from other channels of the same rows and its own earlier rows, a linear
// model fitted per block of rows, with the residuals stored as a value chunk.
// What it captures: a controller's signal that is a linear combination of
// recorded channels (s = ė + λe), a torque that follows such a signal, the true
// position that integrates the true velocity — whatever the sensor's noise
// drives through them is predicted from the channels that carry it.
//
// Compiled without fused multiply-add (db/CMakeLists.txt): the prediction is
// recomputed on read with plain IEEE multiplies and adds, alike on every build;
// the encoder keeps a prediction only when decoding it gives every row back.
#include "robustlab/db/series.hpp"

#include "robustlab/db/error.hpp"
#include "series_format.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace rl::db::series_format {

namespace {

using Feature = ChunkRelation::Feature;

constexpr std::size_t kHeadBytes = 7;       // [format][32][5][a: u16][b: u16], a and b unused
constexpr std::size_t kMaxFeatures = 6;     // per channel
constexpr std::size_t kMinRows = 16;        // shorter ranges are stored as values
constexpr std::size_t kSampleRows = 1024;   // rows of the range the features are chosen on
constexpr std::size_t kBlockRows = 1024;    // rows a block of coefficients
constexpr std::size_t kMaxReads = 8;        // chunks a read of one channel may decode (itself and its referents)
constexpr std::size_t kMaxChannels = 64;    // wider groups are stored without predictions (the choice grows as channels²)

std::uint64_t bitsOf(double x) { return std::bit_cast<std::uint64_t>(x); }

// Feature `kind` of row k ≥ 1 of x.
double featureValue(unsigned kind, const double* x, std::size_t k) {
  switch (kind) {
    case 0: return x[k] - x[k - 1];
    case 1: return x[k - 1];
    default: return k >= 2 ? x[k - 1] - x[k - 2] : 0.0;
  }
}

std::size_t blockCount(std::size_t rows, std::size_t block) {
  if (rows < 2 || block == 0) return 0;
  return std::max<std::size_t>(1, (rows - 1) / block);
}

// The prediction of rows [k0, k1) of y (k0 ≥ 1), one block b: the same operations in the same order on
// encode and decode. First the part that reads other channels, for the whole block (acc), then, row by
// row, the features of y's own earlier rows (listed last) and y[k−1]; `row(k, p)` gets each prediction
// and must make y[k] final before the next row.
template <class Row>
void predictBlock(const ChunkRelation& r, const std::vector<const double*>& x, const double* y, std::size_t b,
                  std::size_t k0, std::size_t k1, std::vector<double>& acc, Row row) {
  const std::size_t nf = r.features.size(), len = k1 - k0;
  const double* beta = r.coef.data() + b * (2 + nf);
  acc.resize(len);
  for (std::size_t i = 0; i < len; ++i) acc[i] = beta[0] + beta[1] * static_cast<double>(i);
  std::size_t f = 0;
  for (; f < nf && r.features[f].ref != ChunkRelation::kSelf; ++f) {
    const double w = beta[2 + f];
    const double* v = x[f];
    switch (r.features[f].kind) {
      case 0:
        for (std::size_t i = 0; i < len; ++i) acc[i] = acc[i] + w * (v[k0 + i] - v[k0 + i - 1]);
        break;
      case 1:
        for (std::size_t i = 0; i < len; ++i) acc[i] = acc[i] + w * v[k0 + i - 1];
        break;
      default:
        for (std::size_t i = 0; i < len; ++i) {
          const std::size_t k = k0 + i;
          acc[i] = acc[i] + w * (k >= 2 ? v[k - 1] - v[k - 2] : 0.0);
        }
        break;
    }
  }
  const std::size_t self = f;
  for (std::size_t i = 0; i < len; ++i) {
    const std::size_t k = k0 + i;
    double a = acc[i];
    for (std::size_t g = self; g < nf; ++g) a = a + beta[2 + g] * featureValue(r.features[g].kind, y, k);
    row(k, y[k - 1] + a);
  }
}

// Every block of rows 1…n−1.
template <class Row>
void predictRows(const ChunkRelation& r, const std::vector<const double*>& x, const double* y, std::size_t n, Row row) {
  const std::size_t blocks = blockCount(n, r.block);
  std::vector<double> acc;
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t k0 = 1 + b * r.block, k1 = b + 1 == blocks ? n : k0 + r.block;
    predictBlock(r, x, y, b, k0, k1, acc, row);
  }
}

std::vector<const double*> featureColumns(const ChunkRelation& r, std::span<const std::span<const double>> refs,
                                          const double* self) {
  std::vector<const double*> x(r.features.size());
  for (std::size_t f = 0; f < r.features.size(); ++f)
    x[f] = r.features[f].ref == ChunkRelation::kSelf ? self : refs[r.features[f].ref].data();
  return x;
}

}  // namespace

std::string predictionBlob(const ChunkRelation& r) {
  std::string out(kHeadBytes, '\0');
  out[0] = static_cast<char>(kFormat);
  out[1] = static_cast<char>(relation);
  out[2] = 5;
  put(out, static_cast<std::uint16_t>(r.refs.size()));
  for (std::size_t c : r.refs) put(out, static_cast<std::uint16_t>(c));
  put(out, static_cast<std::uint8_t>(r.features.size()));
  for (const auto& f : r.features) {
    put(out, static_cast<std::uint16_t>(f.ref));
    put(out, static_cast<std::uint8_t>(f.kind));
  }
  put(out, static_cast<std::uint32_t>(r.block));
  put(out, static_cast<std::uint32_t>(r.coef.size()));
  for (double c : r.coef) put(out, c);
  put(out, static_cast<std::uint32_t>(r.residual.size()));
  out += r.residual;
  return out;
}

void parsePrediction(const unsigned char* p, std::size_t bytes, ChunkRelation& r) {
  const auto damaged = [] { return DbError("series chunk: a damaged prediction"); };
  std::size_t at = 0;
  const auto need = [&](std::size_t n) {
    if (bytes - at < n) throw damaged();
  };
  need(2);
  const std::size_t nrefs = get<std::uint16_t>(p + at);
  at += 2;
  need(2 * nrefs + 1);
  r.refs.resize(nrefs);
  for (auto& c : r.refs) c = get<std::uint16_t>(p + at), at += 2;
  const std::size_t nf = p[at++];
  need(3 * nf + 8);
  r.features.resize(nf);
  bool sawSelf = false;  // the features of the channel's own rows come last
  for (auto& f : r.features) {
    f.ref = get<std::uint16_t>(p + at);
    f.kind = p[at + 2];
    at += 3;
    const bool self = f.ref == ChunkRelation::kSelf;
    if ((!self && f.ref >= nrefs) || f.kind > 2 || (self && f.kind == 0) || (!self && sawSelf)) throw damaged();
    sawSelf = sawSelf || self;
  }
  r.block = get<std::uint32_t>(p + at);
  const std::size_t ncoef = get<std::uint32_t>(p + at + 4);
  at += 8;
  if (r.block == 0 || ncoef % (2 + nf) != 0 || ncoef > bytes / 8) throw damaged();
  need(8 * ncoef + 4);
  r.coef.resize(ncoef);
  for (auto& c : r.coef) c = get<double>(p + at), at += 8;
  const std::size_t z = get<std::uint32_t>(p + at);
  at += 4;
  if (bytes - at != z) throw damaged();
  r.residual.assign(reinterpret_cast<const char*>(p + at), z);
}

void predictionValues(const ChunkRelation& r, std::span<const std::span<const double>> refs, std::span<double> out) {
  const std::size_t n = out.size();
  for (const auto& x : refs)
    if (x.size() != n) throw DbError("series chunk: a relation to a channel of another length");
  const std::size_t blocks = blockCount(n, r.block);
  if (r.coef.size() != blocks * (2 + r.features.size())) throw DbError("series chunk: a damaged prediction");
  decodeChunk(r.residual.data(), r.residual.size(), out);  // the residuals' bit patterns, in place
  if (n == 0) return;
  double* y = out.data();
  predictRows(r, featureColumns(r, refs, y), y, n,
              [y](std::size_t k, double p) { y[k] = std::bit_cast<double>(bitsOf(p) + bitsOf(y[k])); });
}

void predictChannels(const std::vector<std::span<const double>>& columns, std::vector<std::string>& out,
                     const std::vector<char>& values, std::vector<std::vector<std::size_t>>& refs) {
  const std::size_t nc = columns.size();
  if (nc == 0 || nc > kMaxChannels) return;
  const std::size_t n = columns[0].size();
  if (n < kMinRows) return;
  std::vector<char> usable(nc, 0);
  for (std::size_t c = 0; c < nc; ++c) {
    if (columns[c].size() != n) continue;
    usable[c] = std::all_of(columns[c].begin(), columns[c].end(), [](double v) { return std::isfinite(v); });
  }
  // The candidates, on a sample of rows k ≥ 2: 1, k, then per channel x[k] − x[k−1], x[k−1], x[k−1] − x[k−2].
  std::vector<std::size_t> rows;
  const std::size_t stride = std::max<std::size_t>(1, (n - 2) / kSampleRows);
  for (std::size_t k = 2; k < n; k += stride) rows.push_back(k);
  const auto col = [](std::size_t c, unsigned kind) { return static_cast<Eigen::Index>(2 + 3 * c + kind); };
  Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(2 + 3 * nc));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    Z(ii, 0) = 1;
    Z(ii, 1) = static_cast<double>(rows[i]);
    for (std::size_t c = 0; c < nc; ++c)
      if (usable[c])
        for (unsigned kind = 0; kind < 3; ++kind) Z(ii, col(c, kind)) = featureValue(kind, columns[c].data(), rows[i]);
  }
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(Z.cols(), Z.cols());
  G.selfadjointView<Eigen::Lower>().rankUpdate(Z.transpose());
  G = G.selfadjointView<Eigen::Lower>();
  // The residual sum of squares of target column t on columns A (relative to t's own sum).
  const auto rss = [&](const std::vector<Eigen::Index>& A, Eigen::Index t) {
    const auto m = static_cast<Eigen::Index>(A.size());
    Eigen::MatrixXd S(m, m);
    Eigen::VectorXd g(m), d(m);
    for (Eigen::Index i = 0; i < m; ++i) d(i) = G(A[i], A[i]) > 0 ? 1 / std::sqrt(G(A[i], A[i])) : 0;
    for (Eigen::Index i = 0; i < m; ++i) {
      g(i) = G(A[i], t) * d(i);
      for (Eigen::Index j = 0; j < m; ++j) S(i, j) = G(A[i], A[j]) * d(i) * d(j);
      S(i, i) += 1e-14;
    }
    const Eigen::VectorXd beta = S.ldlt().solve(g);
    const double r = G(t, t) - g.dot(beta);
    return std::max(r, 0.0) / std::max(G(t, t), 1e-300);
  };
  // Whether decoding channel j needs channel c (through what j refers to, transitively).
  const auto reaches = [&](std::size_t j, std::size_t c) { return closureOf(refs, j)[c] != 0; };
  // The chunks a read of channel x decodes: x and what it refers to, transitively.
  const auto readWidth = [&](std::size_t x) {
    const auto seen = closureOf(refs, x);
    return static_cast<std::size_t>(std::count(seen.begin(), seen.end(), 1));
  };
  // Whether channel c may refer to `cand`: no read of a channel (c's or one that needs c) decodes more than kMaxReads chunks.
  const auto fits = [&](std::size_t c, const std::vector<std::size_t>& cand) {
    const auto saved = refs[c];
    refs[c] = cand;
    bool ok = true;
    for (std::size_t x = 0; x < nc && ok; ++x)
      if ((x == c || reaches(x, c)) && readWidth(x) > kMaxReads) ok = false;
    refs[c] = saved;
    return ok;
  };
  struct Choice {
    std::vector<Feature> features;  // ref: the channel (or kSelf) until the blob is built
    double gain = 0;                // log of the baseline's residual over the chosen one's
  };
  const auto choose = [&](std::size_t c, bool constrained) {
    Choice ch;
    const Eigen::Index t = col(c, 0);
    std::vector<Eigen::Index> A = {0, 1};
    std::vector<std::size_t> used;  // the other channels chosen
    const double base = rss(A, t);
    double cur = base;
    while (ch.features.size() < kMaxFeatures && cur > 1e-26) {
      double best = cur;
      Eigen::Index bestCol = -1;
      for (std::size_t j = 0; j < nc; ++j) {
        if (!usable[j]) continue;
        if (constrained && j != c && std::find(used.begin(), used.end(), j) == used.end()) {
          auto cand = used;
          cand.push_back(j);
          if (reaches(j, c) || !fits(c, cand)) continue;
        }
        for (unsigned kind = (j == c ? 1u : 0u); kind < 3; ++kind) {
          const Eigen::Index k = col(j, kind);
          if (std::find(A.begin(), A.end(), k) != A.end()) continue;
          A.push_back(k);
          const double r = rss(A, t);
          A.pop_back();
          if (r < best) best = r, bestCol = k;
        }
      }
      if (bestCol < 0 || best > 0.8 * cur) break;
      A.push_back(bestCol);
      const auto j = static_cast<std::size_t>((bestCol - 2) / 3);
      if (j != c && std::find(used.begin(), used.end(), j) == used.end()) used.push_back(j);
      ch.features.push_back({j == c ? ChunkRelation::kSelf : static_cast<unsigned>(j), static_cast<unsigned>((bestCol - 2) % 3)});
      cur = best;
    }
    ch.gain = std::log(std::max(base, 1e-300) / std::max(cur, 1e-300));
    return ch;
  };
  // The channels with most to gain choose first; one channel's choice may rule out another's (no
  // channel may need itself to be decoded), then it chooses again among what is left.
  std::vector<std::pair<double, std::size_t>> order;
  std::vector<Choice> free(nc);
  for (std::size_t c = 0; c < nc; ++c)
    if (values[c] && usable[c]) {
      free[c] = choose(c, false);
      if (free[c].gain > 1) order.emplace_back(-free[c].gain, c);
    }
  std::sort(order.begin(), order.end());
  std::vector<double> y(n);
  std::vector<std::uint64_t> resid(n);
  for (const auto& [negGain, c] : order) {
    Choice ch = std::move(free[c]);
    std::vector<std::size_t> used;
    for (const auto& f : ch.features)
      if (f.ref != ChunkRelation::kSelf && std::find(used.begin(), used.end(), f.ref) == used.end()) used.push_back(f.ref);
    if (std::any_of(used.begin(), used.end(), [&](std::size_t j) { return reaches(j, c); }) || !fits(c, used))
      ch = choose(c, true);
    if (ch.features.empty() || ch.gain <= 1) continue;
    ChunkRelation r;
    r.kind = 5;
    r.block = kBlockRows;
    // The features of the channel's own rows last (predictBlock adds them row by row).
    std::stable_partition(ch.features.begin(), ch.features.end(),
                          [](const Feature& f) { return f.ref != ChunkRelation::kSelf; });
    for (auto& f : ch.features) {
      if (f.ref == ChunkRelation::kSelf) continue;
      const auto it = std::find(r.refs.begin(), r.refs.end(), f.ref);
      const std::size_t index = static_cast<std::size_t>(it - r.refs.begin());
      if (it == r.refs.end()) r.refs.push_back(f.ref);
      f.ref = static_cast<unsigned>(index);
    }
    r.features = ch.features;
    std::vector<std::span<const double>> xr;
    for (std::size_t j : r.refs) xr.push_back(columns[j]);
    const auto yc = columns[c];
    const auto x = featureColumns(r, xr, yc.data());
    // Least squares per block (QR: exact relations like s = ė + λe need their coefficients to the last bit).
    const std::size_t blocks = blockCount(n, r.block), m = 2 + r.features.size();
    r.coef.assign(blocks * m, 0.0);
    for (std::size_t b = 0; b < blocks; ++b) {
      const std::size_t k0 = 1 + b * r.block, k1 = b + 1 == blocks ? n : k0 + r.block;
      Eigen::MatrixXd X(static_cast<Eigen::Index>(k1 - k0), static_cast<Eigen::Index>(m));
      Eigen::VectorXd v(static_cast<Eigen::Index>(k1 - k0));
      for (std::size_t k = k0; k < k1; ++k) {
        const auto i = static_cast<Eigen::Index>(k - k0);
        X(i, 0) = 1;
        X(i, 1) = static_cast<double>(k - k0);
        for (std::size_t f = 0; f < r.features.size(); ++f)
          X(i, static_cast<Eigen::Index>(2 + f)) = featureValue(r.features[f].kind, x[f], k);
        v(i) = yc[k] - yc[k - 1];
      }
      const Eigen::VectorXd beta = X.colPivHouseholderQr().solve(v);
      for (std::size_t i = 0; i < m; ++i) {
        const double bi = beta(static_cast<Eigen::Index>(i));
        r.coef[b * m + i] = std::isfinite(bi) ? bi : 0.0;
      }
    }
    resid[0] = bitsOf(yc[0]);
    predictRows(r, x, yc.data(), n, [&](std::size_t k, double p) { resid[k] = bitsOf(yc[k]) - bitsOf(p); });
    // Kept when clearly smaller than the values' estimate and, unless much smaller, than their chunk.
    std::uint64_t bits = 0;
    r.residual = encodeResiduals(resid, &bits);
    const std::uint64_t plainBits = valueBits(yc);
    if (r.residual.empty() || bits + 64 * r.coef.size() > plainBits * 9 / 10) continue;
    std::string blob = predictionBlob(r);
    if (8 * blob.size() > plainBits / 2 && blob.size() >= encodeChunk(yc, true).size()) continue;
    // Kept only when it decodes to every row, bit for bit.
    ChunkRelation back;
    parsePrediction(reinterpret_cast<const unsigned char*>(blob.data()) + kHeadBytes, blob.size() - kHeadBytes, back);
    back.kind = 5;
    predictionValues(back, xr, y);
    bool same = true;
    for (std::size_t k = 0; k < n && same; ++k) same = bitsOf(y[k]) == bitsOf(yc[k]);
    if (!same) continue;
    out[c] = std::move(blob);
    refs[c] = r.refs;
  }
}

}  // namespace rl::db::series_format
