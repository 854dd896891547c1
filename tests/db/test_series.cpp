// The series codec (db/series.hpp): bit-exact round trips of every kind of
// value, the first codec's chunks, damaged chunks refused, relations to other
// channels and the rules a run declares; the recorder's chunks.
#include "robustlab/db/database.hpp"
#include "robustlab/db/series.hpp"
#include "robustlab/db/sqlite.hpp"
#include "robustlab/lab/run.hpp"
#include "robustlab/lab/scenario.hpp"

#include "series_support.hpp"

#include <gtest/gtest.h>
#include <zstd.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <tuple>

namespace {

using rl::db::Database;
using rl::test::channelsJson;
using rl::test::expectReadsBack;
using rl::test::sameBits;
using rl::test::TempDir;
using rl::test::channels;
using rl::test::fill;
using rl::test::fillRelated;
using rl::test::relatedChannels;

void expectRoundTrip(const std::vector<double>& v, const char* what) {
  const std::string blob = rl::db::encodeChunk(v);
  std::vector<double> back(v.size());
  rl::db::decodeChunk(blob.data(), blob.size(), back);
  for (std::size_t i = 0; i < v.size(); ++i) ASSERT_TRUE(sameBits(v[i], back[i])) << what << " at " << i;
  EXPECT_NE(blob.size(), v.size() * 8) << "an encoded chunk must never look like a raw one";
}

TEST(SeriesCodec, RoundTripIsBitExactForEveryKindOfValue) {
  std::mt19937_64 rng(18);
  std::vector<double> random(5000), smooth(5000), ramp(5000), constant(5000, 0.1), special;
  for (auto& x : random) x = std::bit_cast<double>(rng());  // NaN payloads, denormals, anything
  for (std::size_t i = 0; i < smooth.size(); ++i) smooth[i] = std::sin(0.001 * static_cast<double>(i)) + 1e-5 * std::normal_distribution<>()(rng);
  for (std::size_t i = 0; i < ramp.size(); ++i) ramp[i] = static_cast<double>(i) * 0.0005;
  special = {0.0, -0.0, std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
             std::numeric_limits<double>::quiet_NaN(), std::bit_cast<double>(0x7ff4000000000001ull),
             std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::max(), 1.0, -1.0};
  expectRoundTrip(random, "random bits");
  expectRoundTrip(smooth, "smooth with noise");
  expectRoundTrip(ramp, "time ramp");
  expectRoundTrip(constant, "constant");
  expectRoundTrip(special, "special values");
  expectRoundTrip({}, "empty");
  expectRoundTrip({42.0}, "one value");
  // Structure compresses: a time ramp and a constant to a small fraction of 8 bytes a value.
  EXPECT_LT(rl::db::encodeChunk(ramp).size(), ramp.size());
  EXPECT_LT(rl::db::encodeChunk(constant).size(), constant.size() / 20);
}

// Smooth signals sampled finely (simulated states without noise) are predicted
// by higher-order differences: well under 2 bytes a value, where first and
// second differences alone left 4–5.
TEST(SeriesCodec, SmoothSignalsTakeUnderTwoBytesAValue) {
  const std::size_t n = rl::db::kSeriesChunkRows;
  std::vector<double> clean(n), damped(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 5e-4 * static_cast<double>(i);
    clean[i] = std::sin(2.0 * t) + 0.3 * std::cos(7.0 * t);
    damped[i] = 1.0 - std::exp(-3.0 * t) * std::cos(10.0 * t);
  }
  expectRoundTrip(clean, "smooth");
  expectRoundTrip(damped, "damped");
  EXPECT_LT(rl::db::encodeChunk(clean).size(), 2 * n);
  EXPECT_LT(rl::db::encodeChunk(damped).size(), 2 * n);
}

// Chunks written by the first codec (transforms none, delta, xor, second-order
// delta on the bit patterns, two's complement residuals) still decode.
TEST(SeriesCodec, ChunksOfTheFirstCodecStillDecode) {
  std::vector<double> v(3000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::cos(0.002 * static_cast<double>(i)) * (i % 7 == 0 ? -1.0 : 1.0);
  const std::size_t n = v.size();
  std::vector<std::uint64_t> u(n);
  std::memcpy(u.data(), v.data(), n * 8);
  for (unsigned char t : {0, 1, 2, 3}) {
    std::vector<std::uint64_t> w(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint64_t p1 = i >= 1 ? u[i - 1] : 0, p2 = i >= 2 ? u[i - 2] : 0;
      w[i] = t == 1 ? u[i] - p1 : t == 2 ? u[i] ^ p1 : t == 3 ? u[i] - (2 * p1 - p2) : u[i];
    }
    std::string shuffled(n * 8, '\0');
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t b = 0; b < 8; ++b) shuffled[b * n + i] = static_cast<char>((w[i] >> (8 * b)) & 0xff);
    std::string frame(ZSTD_compressBound(n * 8), '\0');
    const std::size_t size = ZSTD_compress(frame.data(), frame.size(), shuffled.data(), shuffled.size(), 3);
    ASSERT_FALSE(ZSTD_isError(size));
    const std::string blob = std::string{static_cast<char>(1), static_cast<char>(t)} + frame.substr(0, size);
    std::vector<double> back(n);
    rl::db::decodeChunk(blob.data(), blob.size(), back);
    for (std::size_t i = 0; i < n; ++i) ASSERT_TRUE(sameBits(v[i], back[i])) << "transform " << int(t) << " at " << i;
  }
}

TEST(SeriesCodec, DamagedChunksAreRefusedNotMisread) {
  std::vector<double> v(1000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::cos(0.01 * static_cast<double>(i));
  std::string blob = rl::db::encodeChunk(v);
  std::vector<double> out(v.size());
  std::string cut = blob.substr(0, blob.size() / 2);
  EXPECT_THROW(rl::db::decodeChunk(cut.data(), cut.size(), out), rl::db::DbError);
  std::vector<double> wrongSize(v.size() + 1);
  EXPECT_THROW(rl::db::decodeChunk(blob.data(), blob.size(), wrongSize), rl::db::DbError);
  blob[0] = 7;
  EXPECT_THROW(rl::db::decodeChunk(blob.data(), blob.size(), out), rl::db::DbError);
}

TEST(SeriesCodec, ChannelsRepeatingOthersAreStoredAsRelations) {
  const std::size_t rows = 5000;
  rl::lab::Recorder rec(relatedChannels(), rows);
  fillRelated(rec, rows);
  std::vector<std::vector<double>> cols;
  for (std::size_t c = 0; c < rec.channelCount(); ++c) cols.push_back(rec.column(c));
  std::vector<std::span<const double>> in(cols.begin(), cols.end());
  const auto blobs = rl::db::encodeChunkGroup(in);
  ASSERT_EQ(blobs.size(), cols.size());
  for (std::size_t c : {3u, 4u, 5u}) EXPECT_EQ(blobs[c].size(), 7u) << rec.channels()[c].name;
  for (std::size_t c : {0u, 1u, 2u, 6u, 7u}) EXPECT_GT(blobs[c].size(), 100u) << rec.channels()[c].name;
  const auto e = rl::db::chunkRelation(blobs[3].data(), blobs[3].size());
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, 1u);
  EXPECT_EQ(e->a, 1u);
  EXPECT_EQ(e->b, 2u);
  // z1 repeats e, itself a relation: it refers to the stored values instead (q1 − qd1).
  const auto z = rl::db::chunkRelation(blobs[4].data(), blobs[4].size());
  ASSERT_TRUE(z);
  EXPECT_EQ(z->kind, 1u);
  EXPECT_EQ(z->a, 1u);
  const auto qt = rl::db::chunkRelation(blobs[5].data(), blobs[5].size());
  ASSERT_TRUE(qt);
  EXPECT_EQ(qt->kind, 0u);
  EXPECT_EQ(qt->a, 1u);
  std::vector<std::vector<double>> back(cols.size(), std::vector<double>(rows));
  std::vector<std::span<double>> out(back.begin(), back.end());
  rl::db::decodeChunkGroup(blobs, out);
  for (std::size_t c = 0; c < cols.size(); ++c)
    for (std::size_t r = 0; r < rows; ++r) ASSERT_TRUE(sameBits(back[c][r], cols[c][r])) << c << "," << r;
  // A relation alone cannot be decoded as values: it says so.
  std::vector<double> alone(rows);
  EXPECT_THROW(rl::db::decodeChunk(blobs[3].data(), blobs[3].size(), alone), rl::db::DbError);
}

// Rules the run declares for a channel (lab::Derivation): t = k·Ts and the
// velocity estimate filtered from q are stored as the rule (23 and 31 bytes)
// where it holds on every row, as values where it does not; bit for bit back.
TEST(SeriesCodec, DeclaredRulesAreStoredAsRulesWhereTheyHold) {
  using K = rl::lab::Derivation::Kind;
  const std::size_t rows = 6000, first = 16384;
  const double Ts = 0.0005, T = 0.001, a = (2 * T - Ts) / (2 * T + Ts), b = 2.0 / (2 * T + Ts);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<> noise(-1e-4, 1e-4);
  // 0 t, 1 q, 2 dq (filtered from q), 3 dq but one row off, 4 filtered from a later channel,
  // 5 t declared from another first row, 6 q again (values), 7 and 8 rules of each other (zeros).
  std::vector<std::vector<double>> cols(9, std::vector<double>(rows));
  for (std::size_t i = 0; i < rows; ++i) {
    cols[0][i] = static_cast<double>(first + i) * Ts;
    cols[1][i] = std::sin(cols[0][i]) + noise(rng);
    cols[2][i] = i == 0 ? 0.25 : a * cols[2][i - 1] + b * (cols[1][i] - cols[1][i - 1]);
    cols[3][i] = cols[2][i] + (i == rows / 2 ? 1e-15 : 0.0);
    cols[5][i] = static_cast<double>(first + 1 + i) * Ts;
    cols[6][i] = std::cos(cols[0][i]) + noise(rng);
  }
  for (std::size_t i = 0; i < rows; ++i) cols[4][i] = i == 0 ? 0.0 : a * cols[4][i - 1] + b * (cols[6][i] - cols[6][i - 1]);
  std::vector<rl::lab::Derivation> rules(9);
  rules[0] = {K::row_times, -1, Ts, 0};
  rules[2] = rules[3] = {K::filtered_difference, 1, a, b};
  rules[4] = {K::filtered_difference, 6, a, b};
  rules[5] = {K::row_times, -1, Ts, 0};
  rules[7] = {K::filtered_difference, 8, a, b};
  rules[8] = {K::filtered_difference, 7, a, b};
  std::vector<std::span<const double>> in(cols.begin(), cols.end());
  const auto blobs = rl::db::encodeChunkGroup(in, true, rules, first);
  EXPECT_EQ(blobs[0].size(), 23u);
  EXPECT_EQ(blobs[2].size(), 31u);
  EXPECT_EQ(blobs[4].size(), 31u) << "a rule may refer to a later channel";
  for (std::size_t c : {1u, 3u, 5u, 6u}) EXPECT_GT(blobs[c].size(), 100u) << "channel " << c << ": its values";
  // Two rules of each other: one of them is stored as values, so that decoding ends.
  EXPECT_FALSE(rl::db::chunkRelation(blobs[7].data(), blobs[7].size()) && rl::db::chunkRelation(blobs[8].data(), blobs[8].size()));
  const auto t = rl::db::chunkRelation(blobs[0].data(), blobs[0].size());
  ASSERT_TRUE(t);
  EXPECT_EQ(t->kind, 3u);
  EXPECT_EQ(t->row0, first);
  EXPECT_EQ(t->alpha, Ts);
  const auto dq = rl::db::chunkRelation(blobs[2].data(), blobs[2].size());
  ASSERT_TRUE(dq);
  EXPECT_EQ(dq->kind, 2u);
  EXPECT_EQ(dq->a, 1u);
  EXPECT_EQ(dq->first, 0.25);
  std::vector<std::vector<double>> back(cols.size(), std::vector<double>(rows));
  std::vector<std::span<double>> out(back.begin(), back.end());
  rl::db::decodeChunkGroup(blobs, out);
  for (std::size_t c = 0; c < cols.size(); ++c)
    for (std::size_t r = 0; r < rows; ++r) ASSERT_TRUE(sameBits(back[c][r], cols[c][r])) << c << "," << r;
  // Without the rules (an older writer) the same group is values and copies only.
  const auto plain = rl::db::encodeChunkGroup(in);
  EXPECT_GT(plain[0].size(), 23u);
  EXPECT_GT(plain[2].size(), 100u);
  // A damaged rule is refused, not misread.
  std::string cut = blobs[2].substr(0, 30);
  EXPECT_THROW(rl::db::chunkRelation(cut.data(), cut.size()), rl::db::DbError);
}

// The measured position of a simulated sensor (the true one plus the seeded
// noise, quantised) is stored as the sensor's rule — with the generator's state
// after the first chunk — and what refers to it (e = q − q_d, the velocity
// estimate) refers to the rule; all of it back bit for bit.
TEST(SeriesCodec, TheMeasuredPositionIsStoredAsTheSensorsRule) {
  using K = rl::lab::Derivation::Kind;
  const double Ts = 0.0005, T = 0.001, a = (2 * T - Ts) / (2 * T + Ts), b = 2.0 / (2 * T + Ts);
  for (const auto& [first, noise, quantum] : {std::tuple<std::size_t, double, double>{0, 1e-4, 0.0},
                                              {16384, 1e-4, 0.0}, {8192, 0.0, 0.00511827}, {8192, 1e-4, 0.001}}) {
    const std::size_t rows = 3000;
    // 0 q1, 1 q2 (measured), 2 qd1, 3 e1 = q1 − qd1, 4 q_true1, 5 q_true2, 6 dq1 (filtered from q1).
    std::vector<std::vector<double>> cols(7, std::vector<double>(rows));
    std::mt19937_64 g(77);
    g.discard(first * 2);
    for (std::size_t i = 0; i < rows; ++i) {
      const double t = static_cast<double>(first + i) * Ts;
      cols[4][i] = std::sin(t) + 0.3;
      cols[5][i] = std::cos(1.3 * t);
      for (int j = 0; j < 2; ++j) {
        double x = cols[static_cast<std::size_t>(4 + j)][i];
        if (noise > 0) {
          const double u = static_cast<double>(g() >> 11) * 0x1.0p-53;
          x += noise * (2 * u - 1);
        }
        if (quantum > 0) x = quantum * std::round(x / quantum);
        cols[static_cast<std::size_t>(j)][i] = x;
      }
      cols[2][i] = std::sin(t + 0.1);
      cols[3][i] = cols[0][i] - cols[2][i];
      cols[6][i] = i == 0 ? 0.0 : a * cols[6][i - 1] + b * (cols[0][i] - cols[0][i - 1]);
    }
    std::vector<rl::lab::Derivation> rules(7);
    for (int j = 0; j < 2; ++j) {
      rules[static_cast<std::size_t>(j)] = {K::sensor, 4 + j, noise, quantum};
      rules[static_cast<std::size_t>(j)].seed = 77;
      rules[static_cast<std::size_t>(j)].draws = 2;
      rules[static_cast<std::size_t>(j)].lane = j;
    }
    rules[6] = {K::filtered_difference, 0, a, b};
    std::vector<std::span<const double>> in(cols.begin(), cols.end());
    const auto blobs = rl::db::encodeChunkGroup(in, true, rules, first);
    for (std::size_t j : {0u, 1u}) {
      const auto r = rl::db::chunkRelation(blobs[j].data(), blobs[j].size());
      ASSERT_TRUE(r) << "q" << j + 1 << " at row " << first;
      EXPECT_EQ(r->kind, 4u);
      EXPECT_EQ(r->a, 4 + j);
      EXPECT_EQ(r->state.empty(), first == 0 || noise == 0);
      EXPECT_LT(blobs[j].size(), 4000u);
    }
    const auto e = rl::db::chunkRelation(blobs[3].data(), blobs[3].size());
    ASSERT_TRUE(e);
    EXPECT_EQ(e->kind, 1u);
    EXPECT_EQ(e->a, 0u) << "e refers to the measured q, itself a rule";
    const auto dq = rl::db::chunkRelation(blobs[6].data(), blobs[6].size());
    ASSERT_TRUE(dq);
    EXPECT_EQ(dq->kind, 2u);
    std::vector<std::vector<double>> back(cols.size(), std::vector<double>(rows));
    std::vector<std::span<double>> out(back.begin(), back.end());
    rl::db::decodeChunkGroup(blobs, out);
    for (std::size_t c = 0; c < cols.size(); ++c)
      for (std::size_t r = 0; r < rows; ++r) ASSERT_TRUE(sameBits(back[c][r], cols[c][r])) << c << "," << r;
    // Another seed does not hold: the values are stored.
    auto wrong = rules;
    wrong[0].seed = 78;
    const auto other = rl::db::encodeChunkGroup(in, true, wrong, first);
    if (noise > 0) {
      EXPECT_FALSE(rl::db::chunkRelation(other[0].data(), other[0].size()));
    }
  }
}

TEST(Recorder, GrowsInChunksAsRowsAreRecorded) {
  rl::lab::Recorder rec(channels(), 10'000'000);  // 240 MB if it were allocated at once
  EXPECT_LE(rec.allocatedBytes(), 1u << 20);
  fill(rec, 100000);
  EXPECT_LE(rec.allocatedBytes(), 100000 * 3 * 8 + (2u << 20));
  for (std::size_t r = 0; r < 100000; r += 1000) EXPECT_EQ(rec.at(r, 0), static_cast<double>(r) * 0.0005);
}

}  // namespace
