// Series chunks stored as a linear prediction from other channels of the same
// rows (relation kind 5, db/series.hpp): the signals a run derives from others
// through the sensor's noise — a sliding variable s = ė + λe, a position that
// integrates a velocity — take a fraction of their values' bytes, read back bit
// for bit, alone or with the rest, and never in a loop; damaged ones are refused.
#include "robustlab/db/database.hpp"
#include "robustlab/db/series.hpp"
#include "robustlab/db/sqlite.hpp"
#include "robustlab/lab/run.hpp"
#include "robustlab/lab/scenario.hpp"

#include "series_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

namespace {

using rl::db::Database;
using rl::test::sameBits;
using Columns = std::vector<std::vector<double>>;

std::vector<std::string> encode(const Columns& cols) {
  std::vector<std::span<const double>> in(cols.begin(), cols.end());
  return rl::db::encodeChunkGroup(in);
}

void expectGroupRoundTrip(const Columns& cols, const std::vector<std::string>& blobs) {
  Columns back(cols.size(), std::vector<double>(cols[0].size()));
  std::vector<std::span<double>> out(back.begin(), back.end());
  rl::db::decodeChunkGroup(blobs, out);
  for (std::size_t c = 0; c < cols.size(); ++c)
    for (std::size_t r = 0; r < cols[c].size(); ++r) ASSERT_TRUE(sameBits(back[c][r], cols[c][r])) << c << "," << r;
}

std::size_t bytes(const std::vector<std::string>& blobs) {
  std::size_t n = 0;
  for (const auto& b : blobs) n += b.size();
  return n;
}

// Each channel stored as its values alone (no relations, no predictions).
std::size_t valuesOnly(const Columns& cols) {
  std::size_t n = 0;
  for (const auto& c : cols) n += rl::db::encodeChunk(c).size();
  return n;
}

std::vector<std::size_t> predicted(const std::vector<std::string>& blobs) {
  std::vector<std::size_t> out;
  for (std::size_t c = 0; c < blobs.size(); ++c) {
    const auto r = rl::db::chunkRelation(blobs[c].data(), blobs[c].size());
    if (r && r->kind == 5) out.push_back(c);
  }
  return out;
}

// What each blob refers to, and whether any channel needs itself to be decoded.
bool hasLoop(const std::vector<std::string>& blobs) {
  const std::size_t nc = blobs.size();
  std::vector<std::vector<std::size_t>> refs(nc);
  for (std::size_t c = 0; c < nc; ++c)
    if (const auto r = rl::db::chunkRelation(blobs[c].data(), blobs[c].size())) refs[c] = rl::db::relationReferents(*r);
  std::vector<int> state(nc, 0);  // 0 unseen, 1 on the path, 2 done
  std::function<bool(std::size_t)> visit = [&](std::size_t c) {
    if (state[c] == 1) return true;
    if (state[c] == 2) return false;
    state[c] = 1;
    for (std::size_t k : refs[c])
      if (visit(k)) return true;
    state[c] = 2;
    return false;
  };
  for (std::size_t c = 0; c < nc; ++c)
    if (visit(c)) return true;
  return false;
}

// a: a noise-driven walk; b: smooth plus noise; s = a − 0.7·b, as a controller computes its signal.
Columns slidingVariable(std::size_t rows) {
  std::mt19937_64 rng(11);
  std::normal_distribution<> noise(0, 1e-3);
  Columns cols(3, std::vector<double>(rows));
  double a = 0.3;
  for (std::size_t k = 0; k < rows; ++k) {
    a += noise(rng);
    cols[0][k] = a;
    cols[1][k] = std::sin(0.002 * static_cast<double>(k)) + 0.1 * noise(rng);
    cols[2][k] = cols[0][k] - 0.7 * cols[1][k];
  }
  return cols;
}

TEST(SeriesPrediction, ALinearCombinationOfChannelsTakesAFractionOfItsBytes) {
  const auto cols = slidingVariable(8192);
  const auto blobs = encode(cols);
  const auto p = predicted(blobs);
  ASSERT_EQ(p.size(), 1u) << "one of a, s predicted from the other two (the other then cannot refer to it)";
  const auto r = rl::db::chunkRelation(blobs[p[0]].data(), blobs[p[0]].size());
  EXPECT_EQ(r->refs.size(), 2u);
  EXPECT_LT(blobs[p[0]].size() * 3, rl::db::encodeChunk(cols[p[0]]).size()) << "under a third of its values' bytes";
  EXPECT_LT(bytes(blobs) * 10, valuesOnly(cols) * 7);
  EXPECT_FALSE(hasLoop(blobs));
  expectGroupRoundTrip(cols, blobs);
}

TEST(SeriesPrediction, APositionIsPredictedFromTheVelocityItIntegrates) {
  // v: a velocity driven by noisy accelerations; q integrates it (trapezoid, like a step of the plant).
  const std::size_t rows = 6000;
  const double h = 5e-4;
  std::mt19937_64 rng(5);
  std::normal_distribution<> accel(0, 50);
  Columns cols(2, std::vector<double>(rows));
  double v = 0.1, q = 0.2;
  for (std::size_t k = 0; k < rows; ++k) {
    const double vNext = v + h * accel(rng);
    q = q + h * 0.5 * (v + vNext) + 1e-12 * std::sin(0.01 * static_cast<double>(k));
    v = vNext;
    cols[0][k] = v;
    cols[1][k] = q;
  }
  const auto blobs = encode(cols);
  EXPECT_EQ(predicted(blobs).size(), 1u);
  EXPECT_LT(bytes(blobs) * 10, valuesOnly(cols) * 8);
  EXPECT_FALSE(hasLoop(blobs));
  expectGroupRoundTrip(cols, blobs);
}

TEST(SeriesPrediction, NoChannelNeedsItselfToBeDecoded) {
  // Channels that each follow from the others, with a declared rule among them: whatever each is
  // stored as, no chain of references comes back to where it started, and the group decodes.
  const std::size_t rows = 8192;
  std::mt19937_64 rng(3);
  std::normal_distribution<> noise(0, 1e-3);
  Columns cols(5, std::vector<double>(rows));
  double x = 0;
  for (std::size_t k = 0; k < rows; ++k) {
    x += noise(rng);
    cols[0][k] = x;
    cols[1][k] = 2 * x + 1e-9 * noise(rng);
    cols[2][k] = cols[0][k] + cols[1][k];
    cols[4][k] = 0.5 * cols[2][k] - cols[1][k] + 1e-7 * noise(rng);
  }
  // Channel 3: the filtered difference of channel 2, as a declared rule.
  const double alpha = 0.8, beta = 400;
  cols[3][0] = 0;
  for (std::size_t k = 1; k < rows; ++k) cols[3][k] = alpha * cols[3][k - 1] + beta * (cols[2][k] - cols[2][k - 1]);
  std::vector<rl::lab::Derivation> rules(5);
  rules[3].kind = rl::lab::Derivation::Kind::filtered_difference;
  rules[3].of = 2;
  rules[3].a = alpha;
  rules[3].b = beta;
  std::vector<std::span<const double>> in(cols.begin(), cols.end());
  const auto blobs = rl::db::encodeChunkGroup(in, true, rules, 0);
  EXPECT_EQ(blobs[3].size(), 31u) << "the rule";
  EXPECT_GE(predicted(blobs).size(), 2u);
  EXPECT_FALSE(hasLoop(blobs));
  // A read of one channel decodes what it refers to, transitively, and at most 8 chunks.
  const auto reads = rl::db::chunksRead(blobs);
  EXPECT_EQ(reads[3], reads[2] + 1) << "the rule's channel and everything channel 2 needs";
  for (std::size_t c = 0; c < reads.size(); ++c) {
    EXPECT_GE(reads[c], 1u);
    EXPECT_LE(reads[c], 8u);
  }
  expectGroupRoundTrip(cols, blobs);
}

TEST(SeriesPrediction, ValuesThatAreNotFiniteStayExact) {
  auto cols = slidingVariable(4000);
  cols[0][100] = std::numeric_limits<double>::quiet_NaN();
  cols[1][2000] = std::numeric_limits<double>::infinity();
  cols[2][3999] = -std::numeric_limits<double>::infinity();
  cols.push_back(cols[0]);
  for (std::size_t k = 0; k < 4000; ++k) cols[3][k] = 3 * cols[2][k] + cols[1][k];  // NaN and inf included
  cols.push_back(std::vector<double>(4000, std::numeric_limits<double>::quiet_NaN()));
  const auto blobs = encode(cols);
  EXPECT_FALSE(hasLoop(blobs));
  expectGroupRoundTrip(cols, blobs);
}

TEST(SeriesPrediction, DamagedPredictionsAreRefusedNotMisread) {
  const auto cols = slidingVariable(3000);
  const auto blobs = encode(cols);
  const auto p = predicted(blobs);
  ASSERT_EQ(p.size(), 1u);
  const std::string good = blobs[p[0]];
  const auto r = rl::db::chunkRelation(good.data(), good.size());
  std::vector<double> out(3000);
  auto decodeWith = [&](const std::string& blob) {
    auto group = blobs;
    group[p[0]] = blob;
    Columns back(3, std::vector<double>(3000));
    std::vector<std::span<double>> spans(back.begin(), back.end());
    rl::db::decodeChunkGroup(group, spans);
  };
  EXPECT_NO_THROW(decodeWith(good));
  // Every truncation is refused.
  for (std::size_t n = 7; n < good.size(); ++n) EXPECT_THROW(decodeWith(good.substr(0, n)), rl::db::DbError) << n;
  EXPECT_THROW(decodeWith(good + "x"), rl::db::DbError);
  // [7: head][u16 refs][refs][u8 features][features: u16 ref, u8 kind]…[u32 block]
  const std::size_t features = 7 + 2 + 2 * r->refs.size(), firstKind = features + 1 + 2;
  std::string bad = good;
  bad[firstKind] = 3;  // no such feature
  EXPECT_THROW(decodeWith(bad), rl::db::DbError);
  bad = good;
  bad[features + 1] = static_cast<char>(r->refs.size());  // a feature reading a channel not listed
  bad[features + 2] = 0;
  EXPECT_THROW(decodeWith(bad), rl::db::DbError);
  bad = good;
  bad[7] = static_cast<char>(0x40);  // refers to channel numbers the group does not have
  EXPECT_THROW(decodeWith(bad), rl::db::DbError);
  const std::size_t block = features + 1 + 3 * r->features.size();
  bad = good;
  for (std::size_t i = 0; i < 4; ++i) bad[block + i] = 0;  // blocks of 0 rows
  EXPECT_THROW(decodeWith(bad), rl::db::DbError);
}

// A real run: its sliding variables are stored as predictions in both row ranges, every channel reads
// back bit for bit whole and alone across the ranges' boundary, and the run takes under 2.3 bytes a
// value (2.84 before predictions).
TEST(SeriesStore, ARunsPredictedChannelsReadBackBitForBit) {
  const rl::lab::ScenarioLibrary lib(rl::lab::defaultScenarioDir());
  rl::lab::RunOptions opt;
  opt.controller = "smc";
  rl::lab::Run run(rl::lab::buildExperiment(lib.get("ch2-cool-tracking"), opt));
  const auto& rec = run.recorder();
  rl::test::TempDir dir;
  Database db(dir.path / "predictions.db");
  const long long id = rl::test::storeFlushedRun(db, run);
  const std::size_t rows = rec.published();
  const int s1 = rec.channelIndex("s1"), tau1 = rec.channelIndex("tau1"), qt1 = rec.channelIndex("q_true1");
  ASSERT_GE(s1, 0);
  const auto kinds = db.read([&](sqlite3* h) {
    std::vector<int> k;
    rl::db::Stmt st(h, "SELECT data FROM series WHERE run_id=? AND channel=? ORDER BY first_row");
    st.bind(1, id).bind(2, static_cast<long long>(s1));
    while (st.step()) {
      std::size_t n = 0;
      const void* blob = st.blob(0, &n);
      const auto r = rl::db::chunkRelation(blob, n);
      k.push_back(r ? static_cast<int>(r->kind) : -1);
    }
    return k;
  });
  EXPECT_EQ(kinds, (std::vector<int>{5, 5})) << "s1 predicted in both row ranges";
  const long long stored = db.read([&](sqlite3* h) {
    rl::db::Stmt st(h, "SELECT sum(length(data)) FROM series WHERE run_id=?");
    st.bind(1, id);
    st.step();
    return st.i64(0);
  });
  EXPECT_LT(static_cast<double>(stored) / static_cast<double>(rows * rec.channelCount()), 2.3);
  const auto ch = [](int c) { return static_cast<std::size_t>(c); };
  rl::test::expectReadsBack(db, id, rec, 8000, 1500, {{ch(s1)}, {ch(tau1), ch(s1)}, {ch(qt1)}});
}

}  // namespace
