// Run storage in SQLite (WAL mode, named migrations: db/src/migrations.cpp).
//
// Schema of the runs (see docs/server.md):
//   runs    — one row per run: names, mode, status, times, channel layout (JSON)
//   params  — the gains a run started with, one row per parameter
//   events  — the run's events: gain changes (t, name, old, new) and, with
//             their kind (migration 0015), the plant's and safety events (data: JSON)
//   metrics — per joint (then task axis) and metric: value or the reason it is
//             undefined, with the entry's space (joint | task) and units
//   series  — the samples, per channel in compressed chunks (db/series.hpp)
//
// A run row is inserted with status "running" when the run starts; while it
// runs its samples and events are flushed about every second (flushRun); the
// rest is written in one transaction when it ends, so a crash leaves a
// "running" row with what was flushed, which markInterrupted() turns into
// "interrupted" at the next start-up.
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
  bool ideal = false;                          // ran on the nominal model (RunOptions::idealPlant)
  std::string variant;                         // the preset entry its gains came from ("" if none)
  // Who it belongs to (migration 0018-run-owner): the owner's user id (0: the
  // single-user mode or a run from before accounts) and name, their class, and
  // whether it is shared with everyone signed in.
  long long ownerId = 0;
  std::string owner, className;
  bool shared = false;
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
  nlohmann::json metrics;  // [{name, space, unit, effort_unit, metrics, reasons}] or null
};

// Which runs a reader may see (from the server's permission table): every run,
// or the union of their own (ownerId), their class's (className) and shared ones.
struct RunVisibility {
  bool all = true;
  long long ownerId = 0;   // 0: none by ownership
  std::string className;   // "": none by class
  bool shared = false;
};

struct RunFilter {
  std::string scenario, controller, status;
  std::string owner;       // a user name ("" = any)
  RunVisibility visible;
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

  // Flushes a running run in one transaction: rows [from, to) of its samples
  // (every chunk they touch; db/series.hpp), the events so far (record.events)
  // and its progress (t_end, steps, rows = to). The status stays "running".
  void flushRun(const RunRecord& record, const lab::Recorder& recorder, std::size_t from, std::size_t to);

  // Writes the end of a run in one transaction: the runs row (status, times,
  // cause, steps), events, metrics and rows [from, rows) of the recorder (rows
  // before `from` were flushed already).
  void storeRun(const RunRecord& record, const lab::Recorder& recorder, std::size_t rows, std::size_t from = 0);

  // Runs left "running" by a crash or kill become "interrupted", keeping what
  // was flushed. Returns how many.
  int markInterrupted();

  // Summary fields only unless `details` (params, events, metrics).
  std::optional<RunRecord> getRun(long long id, bool details = true);
  // Newest first; returns the total matching count too.
  std::vector<RunRecord> listRuns(const RunFilter& filter, long long* total);
  // Shares or unshares a run; false when there is no such run.
  bool setShared(long long id, bool shared);
  // The stored samples as a recorder with every row published; nullptr when absent.
  std::unique_ptr<lab::Recorder> loadSeries(long long id);
  // Rows [first, first + count) (clipped to the stored rows) of the channels
  // given by index (all when empty), as a recorder whose row 0 is `first`:
  // pages of a long run without loading it whole. nullptr when absent.
  std::unique_ptr<lab::Recorder> loadRows(long long id, std::size_t first, std::size_t count,
                                          std::vector<std::size_t> channels = {});
  bool deleteRun(long long id);

  std::string integrityCheck();
  // Copies the WAL into the database file. Passive: never blocks readers.
  // `truncate`: waits for readers and then empties the WAL file, so it cannot
  // grow without end (after a disk-full episode, for instance). Automatic
  // checkpoints are off so that storeRun() only appends to the WAL; the run
  // manager's writer thread calls this when it has nothing to store.
  // Returns false when the checkpoint could not complete.
  bool checkpoint(bool truncate = false);

  // Whether the file at path() is still the one opened: a message naming the
  // problem when it was deleted or replaced (writes would be lost), else nullopt.
  std::optional<std::string> fileProblem() const;
  // Bytes free for labd on the file system of the database.
  std::optional<unsigned long long> freeBytes() const;


 private:
  void migrate();

  std::filesystem::path path_;
  unsigned long long device_ = 0, inode_ = 0;  // the file opened
  sqlite3* writer_ = nullptr;
  sqlite3* reader_ = nullptr;
  std::mutex writeMutex_, readMutex_;
};

// Current time as ISO 8601 UTC with milliseconds ("2026-12-14T18:41:26.123Z").
std::string isoNow();

}  // namespace rl::db
