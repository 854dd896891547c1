// Storage of the series (db/series.hpp), per shipped preset: one run of each
// (its first controller, its own duration, noise included), stored as the
// database stores it — chunks of 8192 rows per channel, transform + byte
// shuffle + zstd — and read back. Prints the table of docs/benchmarks.md:
// bytes per value, the ratio to raw float64, and encode / decode speed
// against a plain copy (what reading raw chunks cost before).
//
// --reads: each preset is also stored in a database (as labd stores a run) and
// read back through it: the whole run, and each channel alone (2,000 rows from
// the middle, a range query); prints the times after the table.
//
//   build/bin/bench_storage [--scenarios DIR] [--channels] [--reads]
#include "robustlab/db/database.hpp"
#include "robustlab/db/series.hpp"
#include "robustlab/lab/run.hpp"
#include "robustlab/lab/scenario.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <unistd.h>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  using Clock = std::chrono::steady_clock;
  std::string dir;
  bool perChannel = false;  // --channels: each channel's bytes a value, after the preset's row
  bool reads = false;       // --reads: reads through the database
  std::vector<std::string> readLines;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scenarios" && i + 1 < argc) dir = argv[++i];
    else if (a == "--channels") perChannel = true;
    else if (a == "--reads") reads = true;
  }
  const rl::lab::ScenarioLibrary lib(dir.empty() ? rl::lab::defaultScenarioDir() : std::filesystem::path(dir));
  std::printf("| preset | controller | rows × channels | raw MB | stored MB | B/value | ratio | encode MB/s | decode MB/s | copy MB/s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  double totalValues = 0, totalBytes = 0, sumBpv = 0;
  int presets = 0;
  for (const auto& s : lib.all()) {
    rl::lab::RunOptions opt;
    opt.controller = s.controllers.empty() ? std::string() : s.controllers.front().id;
    rl::lab::Run run(rl::lab::buildExperiment(s, opt));
    run.runToEnd();
    const auto& rec = run.recorder();
    const std::size_t rows = rec.published(), nc = rec.channelCount();
    const std::size_t R = rl::db::kSeriesChunkRows;
    std::vector<double> cols(R * nc), back(R * nc), copy(R * nc);
    std::size_t bytes = 0;
    double encodeS = 0, decodeS = 0, copyS = 0;
    std::vector<std::size_t> channelBytes(nc, 0);
    std::size_t widest = 1;  // the most chunks of a row range a read of one channel decodes
    std::vector<rl::lab::Derivation> rules;
    for (const auto& ch : rec.channels()) rules.push_back(ch.derivation);
    // As labd stores a run: per row range, every channel's chunk encoded together
    // (channels that repeat others become relations).
    for (std::size_t a = 0; a < rows; a += R) {
      const std::size_t n = std::min(R, rows - a);
      std::vector<std::span<const double>> in(nc);
      std::vector<std::span<double>> out(nc);
      for (std::size_t c = 0; c < nc; ++c) {
        for (std::size_t i = 0; i < n; ++i) cols[c * R + i] = rec.at(a + i, c);
        in[c] = std::span<const double>(cols.data() + c * R, n);
        out[c] = std::span<double>(back.data() + c * R, n);
      }
      auto t0 = Clock::now();
      const auto blobs = rl::db::encodeChunkGroup(in, true, rules, a);
      if (a == 0) {
        const auto chunks = rl::db::chunksRead(blobs);
        widest = *std::max_element(chunks.begin(), chunks.end());
      }
      auto t1 = Clock::now();
      rl::db::decodeChunkGroup(blobs, out);
      auto t2 = Clock::now();
      for (std::size_t c = 0; c < nc; ++c) std::memcpy(copy.data() + c * R, cols.data() + c * R, n * 8);
      auto t3 = Clock::now();
      encodeS += std::chrono::duration<double>(t1 - t0).count();
      decodeS += std::chrono::duration<double>(t2 - t1).count();
      copyS += std::chrono::duration<double>(t3 - t2).count();
      for (std::size_t c = 0; c < nc; ++c) {
        for (std::size_t i = 0; i < n; ++i)
          if (std::bit_cast<std::uint64_t>(back[c * R + i]) != std::bit_cast<std::uint64_t>(cols[c * R + i])) {
            std::fprintf(stderr, "%s: round trip differs at row %zu channel %zu\n", s.id.c_str(), a + i, c);
            return 1;
          }
        bytes += blobs[c].size() + 40;  // + the row's other columns and SQLite's overhead, about
        channelBytes[c] += blobs[c].size() + 40;
      }
    }
    const double values = static_cast<double>(rows * nc), raw = values * 8;
    const double bpv = static_cast<double>(bytes) / values;
    std::printf("| %s | %s | %zu × %zu | %.1f | %.2f | %.2f | %.1f | %.0f | %.0f | %.0f |\n", s.id.c_str(),
                opt.controller.c_str(), rows, nc, raw / 1e6, static_cast<double>(bytes) / 1e6, bpv,
                raw / static_cast<double>(bytes), raw / 1e6 / encodeS, raw / 1e6 / decodeS,
                raw / 1e6 / std::max(copyS, 1e-9));
    if (perChannel) {
      std::string line = "  ";
      for (std::size_t c = 0; c < nc; ++c) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s %.2f%s", rec.channels()[c].name.c_str(),
                      static_cast<double>(channelBytes[c]) / static_cast<double>(rows), c + 1 < nc ? ", " : "");
        line += buf;
      }
      std::printf("%s\n", line.c_str());
    }
    if (reads) {
      char tmpl[] = "/tmp/rl-bench-storage-XXXXXX";
      const std::filesystem::path dirPath = mkdtemp(tmpl);
      {
        rl::db::Database db(dirPath / "runs.db");
        rl::db::RunRecord m;
        m.scenario = s.id;
        m.controller = opt.controller;
        m.createdAt = rl::db::isoNow();
        m.channels = nlohmann::json::array();
        for (const auto& ch : rec.channels())
          m.channels.push_back({{"name", ch.name}, {"unit", ch.unit}, {"group", ch.group}, {"joint", ch.joint}, {"description", ""}});
        m.id = db.createRun(m);
        m.status = "completed";
        m.rows = static_cast<long long>(rows);
        db.storeRun(m, rec, rows);
        auto t0 = Clock::now();
        const auto all = db.loadSeries(m.id);
        const double allMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        const std::size_t count = std::min<std::size_t>(2000, rows), first = (rows - count) / 2;
        std::vector<double> ms;
        for (std::size_t c = 0; c < nc; ++c) {
          t0 = Clock::now();
          const auto page = db.loadRows(m.id, first, count, {c});
          ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
          if (!page || page->published() != count) {
            std::fprintf(stderr, "%s: channel %zu did not read back\n", s.id.c_str(), c);
            return 1;
          }
        }
        std::sort(ms.begin(), ms.end());
        char buf[256];
        std::snprintf(buf, sizeof buf, "| %s | %.1f | %.0f | %.2f | %.2f | %zu |", s.id.c_str(), allMs,
                      raw / 1e6 / (allMs / 1e3), ms[ms.size() / 2], ms.back(), widest);
        readLines.push_back(buf);
        if (!all || all->published() != rows) return 1;
      }
      std::filesystem::remove_all(dirPath);
    }
    totalValues += values;
    totalBytes += static_cast<double>(bytes);
    sumBpv += bpv;
    ++presets;
  }
  std::printf("\nmean over the %d presets: %.2f B/value; over all their values: %.2f B/value (raw: 8)\n", presets,
              sumBpv / presets, totalBytes / totalValues);
  if (reads) {
    std::printf("\n| preset | whole run read, ms | MB/s of float64 | one channel's 2,000 rows, median ms | slowest channel, ms | most chunks one channel reads |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (const auto& l : readLines) std::printf("%s\n", l.c_str());
  }
  return 0;
}
