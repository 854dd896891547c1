// Run storage in SQLite (WAL mode, named migrations: db/src/migrations.cpp).
//
// Schema of the runs (see docs/server.md):
//   runs    — one row per run: names, mode, status, times, channel layout (JSON)
//   params  — the gains a run started with, one row per parameter
//   events  — the run's events: gain changes (t, name, old, new) and, with
//             their kind (0005), the plant's and safety events (data: JSON)
//   metrics — per joint and metric: value or the reason it is undefined
//   series  — the samples, per channel in chunks of raw little-endian float64
//
// A run row is inserted with status "running" when the run starts; the rest is
// written in one transaction when it ends, so a crash leaves a "running" row
// that markInterrupted() turns into "aborted" at the next start-up.
//
// Thread-safe: one connection for writes and one for reads, each behind a mutex
// (WAL lets readers proceed while a run is being stored).
#pragma once

#include "robustlab/db/error.hpp"
#include "robustlab/lab/recorder.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

struct sqlite3;

namespace rl::db {

// One run as stored. JSON members hold the API's shapes (docs/api.md).
struct RunRecord {
  long long id = 0;
  std::string scenario, controller, status = "running", mode = "realtime";
  std::string backend = "sim";                 // "sim" or "hardware"
  double speed = 1, duration = 0, Ts = 0;
  std::uint64_t seed = 0;
  std::string createdAt, endedAt;  // ISO 8601 UTC; endedAt empty while running
  double tEnd = 0;
  long long steps = 0;
  std::string cause;
  long long rows = 0;                          // stored samples
  nlohmann::json channels = nlohmann::json::array();    // [Channel]
  nlohmann::json joints = nlohmann::json::array();      // joint names
  nlohmann::json conditions = nlohmann::json::array();  // of the starting gains
  nlohmann::json params = nlohmann::json::object();     // starting gains {name: [values]}
  // [{t, kind: "gain", name, old, new} | {t, kind: "plant"|"safety", type, joint, value, limit, duration?, …}]
  nlohmann::json events = nlohmann::json::array();
  nlohmann::json hardware;                              // runs on the arm: saturation, overruns (null otherwise)
  std::string phase;                                    // not stored: what a running run does ("moving_to_start")
  nlohmann::json metrics;                               // [{name, metrics, reasons}] or null
};

struct RunFilter {
  std::string scenario, controller, status;
  int limit = 50;
  int offset = 0;
};

class Database {
 public:
  // Opens (creating the file and its parent directory) and migrates. Throws DbError.
  explicit Database(const std::filesystem::path& path);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  // The number of migrations applied, and their names in order.
  int schemaVersion();
  std::vector<std::string> migrationNames();

  // For the stores of other features (db/src/<feature>.cpp, using
  // robustlab/db/sqlite.hpp): runs f(sqlite3*) on the write or the read
  // connection while holding its lock. Keep f short: it blocks other writers
  // (or readers).
  template <class F>
  decltype(auto) write(F&& f) {
    std::lock_guard lock(writeMutex_);
    return f(writer_);
  }
  template <class F>
  decltype(auto) read(F&& f) {
    std::lock_guard lock(readMutex_);
    return f(reader_);
  }
  const std::filesystem::path& path() const { return path_; }

  // Inserts the run row (status running); returns its id. Uses record's names,
  // mode, speed, seed, duration, Ts, createdAt, channels, joints, conditions, params.
  long long createRun(const RunRecord& record);

  // Writes the end of a run in one transaction: the runs row (status, times,
  // cause, steps), params, events, metrics and rows [0, rows) of the recorder.
  void storeRun(const RunRecord& record, const lab::Recorder& recorder, std::size_t rows);

  // Runs left "running" by a crash become "aborted". Returns how many.
  int markInterrupted();

  // Summary fields only unless `details` (params, events, metrics).
  std::optional<RunRecord> getRun(long long id, bool details = true);
  // Newest first; returns the total matching count too.
  std::vector<RunRecord> listRuns(const RunFilter& filter, long long* total);
  // The stored samples as a recorder with every row published; nullptr when absent.
  std::unique_ptr<lab::Recorder> loadSeries(long long id);
  bool deleteRun(long long id);

  std::string integrityCheck();
  // Copies the WAL into the database file (passive: never blocks readers).
  // Automatic checkpoints are off so that storeRun() only appends to the WAL;
  // the run manager's writer thread calls this when it has nothing to store.
  void checkpoint();

  static constexpr std::size_t kChunkRows = 16384;

 private:
  void migrate();

  std::filesystem::path path_;
  sqlite3* writer_ = nullptr;
  sqlite3* reader_ = nullptr;
  std::mutex writeMutex_, readMutex_;
};

// Current time as ISO 8601 UTC with milliseconds ("2026-12-14T18:41:26.123Z").
std::string isoNow();

}  // namespace rl::db
