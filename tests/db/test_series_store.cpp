// Series in the database (db/series.hpp): incremental flushing that ends with
// the same chunks as one store, a store of many row ranges at once, paged reads
// of relations and rules alone, and the named migration that converts raw chunks.
#include "robustlab/db/database.hpp"
#include "robustlab/db/series.hpp"
#include "robustlab/db/sqlite.hpp"
#include "robustlab/lab/run.hpp"
#include "robustlab/lab/scenario.hpp"

#include "series_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <random>

namespace {

using rl::db::Database;
using namespace rl::test;

TEST(SeriesStore, IncrementalFlushesEndWithTheSameSamplesAsOneStore) {
  TempDir dir;
  Database db(dir.path / "s.db");
  const std::size_t rows = 20001;  // three chunks, the last partial
  rl::lab::Recorder rec(channels(), rows);
  auto m = meta();
  m.id = db.createRun(m);
  std::size_t flushed = 0;
  for (std::size_t upTo : {1500u, 1501u, 8192u, 9000u, 16385u, 19999u}) {
    fill(rec, upTo);
    db.flushRun(m, rec, flushed, upTo);
    flushed = upTo;
    EXPECT_EQ(db.getRun(m.id, false)->rows, static_cast<long long>(upTo));
    const auto back = db.loadSeries(m.id);
    ASSERT_EQ(back->published(), upTo);
    for (std::size_t r = 0; r < upTo; r += 97) ASSERT_TRUE(sameBits(back->at(r, 1), rec.at(r, 1))) << r;
  }
  fill(rec, rows);
  auto fin = m;
  fin.status = "completed";
  fin.rows = static_cast<long long>(rows);
  db.storeRun(fin, rec, rows, flushed);
  const auto back = db.loadSeries(m.id);
  ASSERT_EQ(back->published(), rows);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < 3; ++c) ASSERT_TRUE(sameBits(back->at(r, c), rec.at(r, c))) << r << "," << c;
  // One row per channel and chunk, however often it was flushed.
  const long long chunks = db.read([&](sqlite3* h) {
    rl::db::Stmt s(h, "SELECT count(*) FROM series WHERE run_id=?");
    s.bind(1, m.id);
    s.step();
    return s.i64(0);
  });
  EXPECT_EQ(chunks, 3 * 3);
  // Pages: any window, any channel subset.
  const auto page = db.loadRows(m.id, 8000, 500, {2});
  ASSERT_EQ(page->published(), 500u);
  ASSERT_EQ(page->channelCount(), 1u);
  for (std::size_t i = 0; i < 500; ++i) ASSERT_TRUE(sameBits(page->at(i, 0), rec.at(8000 + i, 2)));
}

// A run flushed up to its very last row before it is stored (the writer's last flush came after the
// run's end): its partial last chunk, written quickly by the flush, is written again to stay — the same
// bytes as a run stored at once (it stayed quick before).
TEST(SeriesStore, ARunFlushedToItsLastRowStoresItsLastChunkToStay) {
  TempDir dir;
  Database db(dir.path / "s.db");
  const std::size_t rows = 12001;
  rl::lab::Recorder rec(channels(), rows);
  fill(rec, rows);
  auto m = meta();
  const long long flushedRun = db.createRun(m), storedRun = db.createRun(m);
  m.id = flushedRun;
  db.flushRun(m, rec, 0, rows);
  auto fin = m;
  fin.status = "completed";
  fin.rows = static_cast<long long>(rows);
  db.storeRun(fin, rec, rows, rows);
  fin.id = storedRun;
  db.storeRun(fin, rec, rows, 0);
  const auto lastChunks = [&](long long id) {
    return db.read([&](sqlite3* h) {
      std::vector<std::string> blobs;
      rl::db::Stmt s(h, "SELECT data FROM series WHERE run_id=? AND first_row=8192 ORDER BY channel");
      s.bind(1, id);
      while (s.step()) {
        std::size_t n = 0;
        const auto* b = static_cast<const char*>(s.blob(0, &n));
        blobs.emplace_back(b, n);
      }
      return blobs;
    });
  };
  const auto flushed = lastChunks(flushedRun), stored = lastChunks(storedRun);
  ASSERT_EQ(flushed.size(), 3u);
  ASSERT_EQ(stored.size(), 3u);
  for (std::size_t c = 0; c < 3; ++c)
    EXPECT_TRUE(flushed[c] == stored[c]) << "channel " << c << ": " << flushed[c].size() << " bytes, stored at once "
                                         << stored[c].size();
  expectReadsBack(db, flushedRun, rec, 8000, 1000, {{1}, {2}});
}

TEST(SeriesStore, RelationsReadBackAloneAndWithTheirReferents) {
  TempDir dir;
  Database db(dir.path / "rel.db");
  const std::size_t rows = 20001;  // three chunks, the last partial
  rl::lab::Recorder rec(relatedChannels(), rows);
  auto m = meta();
  m.channels = channelsJson(relatedChannels());
  m.id = db.createRun(m);
  std::size_t flushed = 0;
  for (std::size_t upTo : {3000u, 9000u}) {  // incremental flushes: partial chunks with relations, rewritten
    fillRelated(rec, upTo);
    db.flushRun(m, rec, flushed, upTo);
    flushed = upTo;
  }
  fillRelated(rec, rows);
  auto fin = m;
  fin.status = "completed";
  fin.rows = static_cast<long long>(rows);
  db.storeRun(fin, rec, rows, flushed);
  const long long relations = db.read([&](sqlite3* h) {
    rl::db::Stmt s(h, "SELECT count(*) FROM series WHERE run_id=? AND length(data) = 7");
    s.bind(1, m.id);
    s.step();
    return s.i64(0);
  });
  EXPECT_GE(relations, 3 * 3) << "e, z1 and q_true in each of the three chunks";
  ASSERT_EQ(rec.published(), rows);
  // Whole; alone (referents not asked for), across a chunk boundary; and with one referent of two.
  expectReadsBack(db, m.id, rec, 8000, 500, {{3}, {4}, {5, 0}, {2, 3}});
}

// A real run (noisy sensing, the pseudo-differentiator): its declared rules are
// stored as rules, and every channel reads back bit for bit — whole, alone,
// across a chunk boundary, after incremental flushes.
TEST(SeriesStore, ARunsDeclaredRulesReadBackBitForBit) {
  const rl::lab::ScenarioLibrary lib(rl::lab::defaultScenarioDir());
  rl::lab::RunOptions opt;
  opt.controller = "smc";
  rl::lab::Run run(rl::lab::buildExperiment(lib.get("ch2-cool-tracking"), opt));
  const auto& rec = run.recorder();
  const int dq1 = rec.channelIndex("dq1"), q1 = rec.channelIndex("q1"), t = rec.channelIndex("t"), e1 = rec.channelIndex("e1");
  ASSERT_GE(dq1, 0);
  ASSERT_EQ(rec.channels()[static_cast<std::size_t>(dq1)].derivation.kind, rl::lab::Derivation::Kind::filtered_difference);
  ASSERT_EQ(rec.channels()[static_cast<std::size_t>(dq1)].derivation.of, q1);
  TempDir dir;
  Database db(dir.path / "rules.db");
  const long long id = storeFlushedRun(db, run);
  ASSERT_EQ(rec.published(), 10001u);
  auto countOf = [&](int channel, int bytes) {
    return db.read([&](sqlite3* h) {
      rl::db::Stmt s(h, "SELECT count(*) FROM series WHERE run_id=? AND channel=? AND length(data)=?");
      s.bind(1, id).bind(2, static_cast<long long>(channel)).bind(3, static_cast<long long>(bytes));
      s.step();
      return s.i64(0);
    });
  };
  EXPECT_EQ(countOf(dq1, 31), 2) << "dq1 as the rule in both chunks";
  EXPECT_EQ(countOf(q1, 45), 1) << "q1 as the sensor's rule in the first chunk";
  const long long q1Later = db.read([&](sqlite3* h) {
    rl::db::Stmt st(h, "SELECT length(data) FROM series WHERE run_id=? AND channel=? AND first_row=8192");
    st.bind(1, id).bind(2, static_cast<long long>(q1));
    st.step();
    return st.i64(0);
  });
  EXPECT_GT(q1Later, 45) << "with the generator's state";
  EXPECT_LT(q1Later, 4000);
  EXPECT_EQ(countOf(t, 23), 2) << "t as the rule in both chunks";
  const auto ch = [](int c) { return static_cast<std::size_t>(c); };
  // e1 = q1 − qd1 with q1 the sensor's rule; dq1 filtered from q1.
  expectReadsBack(db, id, rec, 8000, 1500, {{ch(dq1)}, {ch(t)}, {ch(e1)}, {ch(t), ch(dq1), ch(q1)}});
}

// Databases from before compression hold raw float64 chunks: the named
// migration converts them, bit-exactly.
TEST(SeriesStore, MigrationConvertsRawChunks) {
  TempDir dir;
  const auto path = dir.path / "old.db";
  const std::size_t rows = 3000;
  rl::lab::Recorder rec(channels(), rows);
  fill(rec, rows);
  long long id = 0;
  {
    Database db(path);
    auto m = meta();
    id = db.createRun(m);
    auto fin = m;
    fin.id = id;
    fin.status = "completed";
    db.storeRun(fin, rec, rows);
    // Make it look like an old database: raw chunks, the migration not applied.
    db.write([&](sqlite3* h) {
      rl::db::exec(h, "DELETE FROM series");
      rl::db::Stmt s(h, "INSERT INTO series (run_id, channel, chunk, first_row, count, data) VALUES (?,?,0,0,?,?)");
      for (std::size_t c = 0; c < 3; ++c) {
        std::vector<double> col(rows);
        for (std::size_t r = 0; r < rows; ++r) col[r] = rec.at(r, c);
        s.bind(1, id).bind(2, static_cast<long long>(c)).bind(3, static_cast<long long>(rows));
        s.bindBlob(4, col.data(), col.size() * 8);
        s.run();
      }
      rl::db::exec(h, "DELETE FROM schema_migrations WHERE name='0005-series-compressed'");
    });
  }
  Database db(path);
  const long long raw = db.read([&](sqlite3* h) {
    rl::db::Stmt s(h, "SELECT count(*) FROM series WHERE length(data) = count * 8");
    s.step();
    return s.i64(0);
  });
  EXPECT_EQ(raw, 0) << "raw chunks left after the migration";
  const auto back = db.loadSeries(id);
  ASSERT_EQ(back->published(), rows);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < 3; ++c) ASSERT_TRUE(sameBits(back->at(r, c), rec.at(r, c)));
}

// A whole run stored at once is encoded a few row ranges at a time in parallel: every range holds the
// bytes that encoding it alone gives, in its place, and reads back bit for bit.
TEST(SeriesStore, AStoreOfManyRowRangesHoldsEachRangeAsEncodedAlone) {
  TempDir dir;
  Database db(dir.path / "many.db");
  const std::size_t R = rl::db::kSeriesChunkRows, rows = 6 * R + 500;
  rl::lab::Recorder rec(relatedChannels(), rows);
  fillRelated(rec, rows);
  auto m = meta();
  m.channels = channelsJson(rec.channels());
  m.id = db.createRun(m);
  auto fin = m;
  fin.status = "completed";
  fin.rows = static_cast<long long>(rows);
  db.storeRun(fin, rec, rows, 0);
  const std::size_t nc = rec.channelCount();
  for (std::size_t k = 0; k * R < rows; ++k) {
    const std::size_t a = k * R, n = std::min(R, rows - a);
    std::vector<std::vector<double>> cols(nc, std::vector<double>(n));
    for (std::size_t c = 0; c < nc; ++c)
      for (std::size_t i = 0; i < n; ++i) cols[c][i] = rec.at(a + i, c);
    std::vector<std::span<const double>> in(cols.begin(), cols.end());
    const auto alone = rl::db::encodeChunkGroup(in, true, {}, a);
    const auto stored = db.read([&](sqlite3* h) {
      std::vector<std::string> blobs;
      rl::db::Stmt st(h, "SELECT data, count FROM series WHERE run_id=? AND chunk=? ORDER BY channel");
      st.bind(1, m.id).bind(2, static_cast<long long>(k));
      while (st.step()) {
        std::size_t bytes = 0;
        const auto* b = static_cast<const char*>(st.blob(0, &bytes));
        blobs.emplace_back(b, bytes);
        EXPECT_EQ(st.i64(1), static_cast<long long>(n));
      }
      return blobs;
    });
    ASSERT_EQ(stored.size(), nc) << "range " << k;
    for (std::size_t c = 0; c < nc; ++c) EXPECT_TRUE(stored[c] == alone[c]) << "range " << k << " channel " << c;
  }
  expectReadsBack(db, m.id, rec, 8000, 30000, {{1}, {3}, {6}, {0, 4}});
}

}  // namespace
