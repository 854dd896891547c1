// Helpers of the series tests: a temporary directory, bit-for-bit comparison,
// the run record's channel list, reading a stored run back, and two small
// synthetic runs.
#pragma once

#include "robustlab/db/database.hpp"
#include "robustlab/lab/recorder.hpp"
#include "robustlab/lab/run.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <bit>
#include <cstdint>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace rl::test {

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "rl-series-XXXXXX").string();
    path = mkdtemp(tmpl.data());
  }
  ~TempDir() { std::filesystem::remove_all(path); }
};

inline bool sameBits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

// The run record's channel list, as labd stores it.
inline nlohmann::json channelsJson(const std::vector<rl::lab::Channel>& channels) {
  nlohmann::json ch = nlohmann::json::array();
  for (const auto& c : channels)
    ch.push_back({{"name", c.name}, {"unit", c.unit}, {"group", c.group}, {"joint", c.joint}, {"description", ""}});
  return ch;
}

// Every stored channel of the run, read whole and as rows [first, first + count) of
// each pick of channels, equals what was recorded, bit for bit.
inline void expectReadsBack(rl::db::Database& db, long long id, const rl::lab::Recorder& rec, std::size_t first, std::size_t count,
                     const std::vector<std::vector<std::size_t>>& picks) {
  const auto all = db.loadSeries(id);
  ASSERT_EQ(all->published(), rec.published());
  for (std::size_t r = 0; r < rec.published(); ++r)
    for (std::size_t c = 0; c < rec.channelCount(); ++c) ASSERT_TRUE(sameBits(all->at(r, c), rec.at(r, c))) << r << "," << c;
  for (const auto& pick : picks) {
    const auto page = db.loadRows(id, first, count, pick);
    ASSERT_EQ(page->published(), count);
    for (std::size_t i = 0; i < count; ++i)
      for (std::size_t k = 0; k < pick.size(); ++k)
        ASSERT_TRUE(sameBits(page->at(i, k), rec.at(first + i, pick[k]))) << pick[k] << " row " << first + i;
  }
}

// Three channels (t, a noisy q1, tau1), the run record that holds them, and the recorder filled.
inline std::vector<rl::lab::Channel> channels() {
  return {{"t", "s", "time", -1, ""}, {"q1", "rad", "q", 0, ""}, {"tau1", "N·m", "tau", 0, ""}};
}

inline rl::db::RunRecord meta() {
  rl::db::RunRecord m;
  m.scenario = "synthetic";
  m.controller = "smc";
  m.duration = 10;
  m.Ts = 0.0005;
  m.createdAt = rl::db::isoNow();
  m.channels = channelsJson(channels());
  return m;
}

inline void fill(rl::lab::Recorder& rec, std::size_t rows) {
  std::mt19937_64 rng(7);
  std::normal_distribution<> noise(0, 1e-4);
  rec.reserveAhead(rows - rec.published());
  for (std::size_t r = rec.published(); r < rows; ++r) {
    auto row = rec.beginRow();
    row[0] = static_cast<double>(r) * 0.0005;
    row[1] = 1 - std::exp(-0.001 * static_cast<double>(r)) + noise(rng);
    row[2] = std::sin(0.01 * static_cast<double>(r));
    rec.commitRow();
  }
}

// Channels that repeat others exactly (q_true = q without noise, z1 = e, e = q − q_d), and the
// recorder filled with them.
inline std::vector<rl::lab::Channel> relatedChannels() {
  return {{"t", "s", "time", -1, ""},         {"q1", "rad", "q", 0, ""},        {"qd1", "rad", "q_d", 0, ""},
          {"e1", "rad", "e", 0, ""},          {"z1", "rad", "signal", -1, ""}, {"q_true1", "rad", "q_true", 0, ""},
          {"tau1", "N·m", "tau", 0, ""},      {"near", "rad", "signal", -1, ""}};
}

inline void fillRelated(rl::lab::Recorder& rec, std::size_t rows) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<> noise(-1e-4, 1e-4);
  rec.reserveAhead(rows - rec.published());
  for (std::size_t r = rec.published(); r < rows; ++r) {
    auto row = rec.beginRow();
    const double t = static_cast<double>(r) * 0.0005;
    row[0] = t;
    row[1] = std::sin(t) + noise(rng);
    row[2] = std::sin(t + 0.1);
    row[3] = row[1] - row[2];                            // e = q − q_d, as the recorder computes it
    row[4] = row[3];                                     // z1 = e
    row[5] = row[1];                                     // q_true = q (no noise)
    row[6] = 40 * row[3] + noise(rng);
    row[7] = r == rows - 1 ? row[1] + 1e-12 : row[1];  // equal but for the last row: values
    rec.commitRow();
  }
}

// Runs `run` to its end as labd records it — the run's record created first, its samples flushed every
// 3,000 steps, then stored completed — and returns the run's id.
inline long long storeFlushedRun(rl::db::Database& db, rl::lab::Run& run) {
  const auto& rec = run.recorder();
  auto m = meta();
  m.channels = channelsJson(rec.channels());
  m.id = db.createRun(m);
  std::size_t flushed = 0;
  while (run.status() == rl::lab::RunStatus::running) {
    for (int k = 0; k < 3000 && run.step(); ++k) run.reserveAhead();
    const std::size_t upTo = rec.published();
    db.flushRun(m, rec, flushed, upTo);
    flushed = upTo;
  }
  auto fin = m;
  fin.status = "completed";
  fin.rows = static_cast<long long>(rec.published());
  db.storeRun(fin, rec, rec.published(), flushed);
  return m.id;
}

}  // namespace rl::test
