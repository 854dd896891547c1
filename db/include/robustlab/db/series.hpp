// A run's samples in the database: per channel, in chunks of kChunkRows rows
// on a fixed grid (chunk k holds rows [k·R, (k+1)·R)), each chunk compressed
// losslessly (bit-exact).
//
// Chunk encoding: the float64 bit patterns go through one integer transform —
// a difference of order 0–6 with the residuals zigzag-coded, or xor with the
// previous value; per chunk the one whose residuals have the fewest significant
// bits — then a byte shuffle (all first bytes, then all second bytes, …), then
// zstd. Blob = [1:
// format 1][1: transform][zstd frame of n·8 bytes]. Only integer arithmetic,
// so the round trip is exact on any build. Chunks written before the zigzag
// transforms (none, delta, xor, second-order delta) still decode. Transform 32:
// a relation to other channels of the same rows, a rule the run declared for
// the channel, or a prediction from other channels (encodeChunkGroup).
//
// A store of three or more row ranges encodes them in parallel (a worker per
// core, at most 4) and inserts them in order; smaller writes stay on the
// caller's thread.
//
// A running run is flushed incrementally: writeSeries(from, to) writes the
// chunks rows [from, to) touch, the last one possibly partial; the next flush
// rewrites that partial chunk whole (INSERT OR REPLACE), so storage ends with
// one row per (run, channel, chunk) however often it was flushed.
#pragma once

#include "robustlab/lab/recorder.hpp"

#include <sqlite3.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace rl::db {

inline constexpr std::size_t kSeriesChunkRows = 8192;

// Encodes n values, bit-exact with decodeChunk. `best`: the transform whose
// residuals have the fewest significant bits, at zstd level 3 (for chunks that
// stay); otherwise the first difference at level 1 (a partial chunk that the
// next flush rewrites).
std::string encodeChunk(std::span<const double> values, bool best = true);
// Decodes into `out` (its size is the value count); DbError when the blob is
// damaged or does not hold out.size() values. Also reads format 0 (raw float64).
void decodeChunk(const void* blob, std::size_t bytes, std::span<double> out);

// The chunks of one row range, one per channel, encoded together: a channel
// that repeats earlier ones of the same range exactly — a copy of channel a
// (q_true = q without noise, z1 = e) or the difference a − b as the recorder
// computed it (e = q − q_d) — is stored as that relation (7 bytes) instead of
// its values; the others as encodeChunk. Only channels stored as values are
// referred to, so one level of decoding resolves every relation.
//
// `rules` (one per channel, or none): how the run computes a channel
// (lab::Derivation) — t = k·Ts (kind 3: the chunk's first row `firstRow` and the step, 23 bytes), a velocity
// estimate filtered from the measured position (kind 2: α, β and the chunk's first value, 31 bytes), the
// measured position from the true one and the sensor's seeded noise (kind 4: 45 bytes and, after the
// first chunk, the generator's state, about 2.7 KB) — kept as that rule where decoding it gives every
// row of the range back bit for bit. A rule may refer to a rule (the velocity estimate to the measured
// position); copies and differences refer to channels stored as values or as rules.
// Then, for a chunk that stays (`best`), a channel left to be stored as values is stored as a linear
// prediction from other channels of the range and its own earlier rows, with the residuals (kind 5),
// where that is smaller and decodes to every row; no channel's references lead back to it.
std::vector<std::string> encodeChunkGroup(const std::vector<std::span<const double>>& columns, bool best = true,
                                          std::span<const lab::Derivation> rules = {}, std::size_t firstRow = 0);
// The relation a blob holds, if it is one: kind 0 copy of `a`, 1 the difference a − b,
// 2 c[0] = first, c[k] = alpha·c[k−1] + beta·(a[k] − a[k−1]), 3 c[k] = (row0 + k)·alpha,
// 4 a measured position: a[k] + alpha·(2u − 1) quantised to beta, u from the b-th of the `draws`
// draws of row k of std::mt19937_64(seed) (its state at row0 in `state`, as text; none at row 0),
// 5 a linear prediction from other channels of the same rows and its own earlier rows, with the
// residuals (below).
struct ChunkRelation {
  unsigned kind = 0;
  std::size_t a = 0, b = 0;
  double alpha = 0, beta = 0, first = 0;
  std::size_t row0 = 0;
  std::uint64_t seed = 0;
  unsigned draws = 0;
  std::string state{};
  // Kind 5, a linear prediction: c[0] from the residuals alone; for k ≥ 1,
  // c[k] = c[k−1] + (β₀ + β₁·τ + Σ β_f·x_f) in float64, τ = k − (the block's first row), x_f a feature of
  // row k (RegressionFeature), β the block's coefficients (`block` rows a block, from row 1); the bit
  // pattern of c[k] is that of the prediction plus residual[k] (64-bit, wrapping), the residuals kept
  // as a value chunk (encodeChunk of their bit patterns).
  std::vector<std::size_t> refs{};  // the channels the features read
  struct Feature {
    unsigned ref = 0;   // index into refs; kSelf: the channel itself (its earlier rows)
    unsigned kind = 0;  // 0: x[k] − x[k−1]; 1: x[k−1]; 2: x[k−1] − x[k−2] (0 at k = 1)
  };
  static constexpr unsigned kSelf = 0xffff;
  std::vector<Feature> features{};
  std::size_t block = 0;
  std::vector<double> coef{};  // per block: β₀, β₁, then one per feature
  std::string residual{};      // an encodeChunk blob of the residuals' bit patterns
};
std::optional<ChunkRelation> chunkRelation(const void* blob, std::size_t bytes);
// The channels a relation refers to: {a, b} for a difference, none for row times, the features'
// channels for a prediction, else {a}.
std::vector<std::size_t> relationReferents(const ChunkRelation& r);
// Per channel of a group written by encodeChunkGroup: the chunks a read of that channel alone decodes
// (itself and what it refers to, transitively).
std::vector<std::size_t> chunksRead(const std::vector<std::string>& blobs);
// Decodes a group written by encodeChunkGroup (all channels of one row range).
void decodeChunkGroup(const std::vector<std::string>& blobs, std::vector<std::span<double>> out);

// Writes rows [from, to) of `rec` for run `id` (inside the caller's
// transaction): every chunk those rows touch, whole from its first row.
// `final`: `to` is the run's last row (its partial last chunk stays as written).
void writeSeries(sqlite3* db, long long id, const lab::Recorder& rec, std::size_t from, std::size_t to,
                 bool final = true);

// Rows [first, first + count) of run `id`'s channels `channels` (indices into
// `layout`), as a recorder whose row 0 is `first`; `layout` is the run's full
// channel list. Throws DbError on a missing or damaged chunk.
std::unique_ptr<lab::Recorder> readSeries(sqlite3* db, long long id, const std::vector<lab::Channel>& layout,
                                          std::size_t first, std::size_t count,
                                          const std::vector<std::size_t>& channels);

// The migration step converting raw float64 chunks (format 0) to encoded ones.
void convertRawSeries(sqlite3* db);

}  // namespace rl::db
