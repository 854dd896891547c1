// Helpers of the series tests: a temporary directory, bit-for-bit comparison,
// the run record's channel list, and reading a stored run back.
#pragma once

#include "robustlab/db/database.hpp"
#include "robustlab/lab/recorder.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <bit>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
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

}  // namespace rl::test
