// Study storage (migration 3 "studies"): one `studies` row per study (its
// file, a hash of what determines its results, its size and status) and one
// `study_runs` row per finished run of its design (index, design point, plant
// sample, seed, gains, plant values, status, conditions, objective, metrics).
// A run whose series was asked for is also a normal `runs` row (run_id).
//
// The rows of study_runs are the resumable state of a study: a run is done
// when its row exists. Rows are written in batches, one transaction each.
#pragma once

#include "robustlab/db/database.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <span>
#include <string>
#include <vector>

namespace rl::db {

struct StudyRecord {
  long long id = 0;
  std::string name;            // the study's id in its file
  std::string kind = "design";  // "design" (labctl study run) or "tune"
  std::string title, scenario, controller;
  std::string hash;            // of the study's definition and its preset
  nlohmann::json spec = nlohmann::json::object();  // the study file
  long long total = 0;         // runs in the whole design (every shard)
  std::string status = "running";  // running | complete | interrupted
  std::string createdAt, updatedAt;
  nlohmann::json result = nlohmann::json::object();  // e.g. the tuned gains
  long long done = 0;          // stored runs (filled by get/find/list)
};

struct StudyRunRecord {
  long long index = 0, point = 0, plant = 0;
  std::uint64_t seed = 0;
  std::string status;          // the run's status: completed, diverged, failed, ...
  double tEnd = 0;
  long long steps = 0;
  std::string cause;
  nlohmann::json params = nlohmann::json::object();   // varied gains {name: value}
  nlohmann::json plantValues = nlohmann::json::object();  // plant values {name: value}
  bool conditionsHold = true, feasible = true;
  nlohmann::json violations = nlohmann::json::array();  // why not feasible (text)
  std::optional<double> objective;                     // weighted objective, null if undefined
  nlohmann::json objectives = nlohmann::json::array();  // each objective's value (null if undefined)
  nlohmann::json metrics = nlohmann::json::object();    // {metric: [per joint, null if undefined]}
  // Presets with a task-space reference: {metric: [per axis x, y, z]}; else {}.
  nlohmann::json axisMetrics = nlohmann::json::object();
  std::optional<long long> runId;                      // runs.id when the series was stored
};

// Counts over a study's stored runs.
struct StudyTally {
  long long runs = 0, feasible = 0;
  long long diverged = 0;         // status "diverged"
  long long notCompleted = 0;     // any status but "completed" (diverged, failed, limit…)
  long long conditionsFail = 0;   // a stability condition the study checks fails
};

class StudyStore {
 public:
  explicit StudyStore(Database& db) : db_(db) {}

  // The study named record.name of record.kind, created when absent. When it
  // exists with another hash: replaced (its runs deleted) if `replace`, else
  // DbError naming the study and the way out.
  StudyRecord open(const StudyRecord& record, bool replace);
  std::optional<StudyRecord> find(const std::string& name, const std::string& kind);
  std::optional<StudyRecord> get(long long id);
  std::vector<StudyRecord> list();
  bool remove(long long id);

  // Indices of the stored runs, ascending.
  std::vector<long long> doneIndices(long long studyId);
  // Inserts runs in one transaction; a run already stored is replaced, or
  // kept when !replace (gathering shards twice changes nothing).
  void insertRuns(long long studyId, std::span<const StudyRunRecord> runs, bool replace = true);
  // Runs ordered by index, [offset, offset + limit) (limit < 0: all).
  std::vector<StudyRunRecord> runs(long long studyId, long long offset = 0, long long limit = -1);
  std::optional<StudyRunRecord> run(long long studyId, long long index);
  // Indices of the `n` feasible runs with the lowest objective (ties: lower index first).
  std::vector<long long> best(long long studyId, int n);
  long long count(long long studyId);
  StudyTally tally(long long studyId);
  void linkSeries(long long studyId, long long index, long long runId);
  void setStatus(long long studyId, const std::string& status);
  void setResult(long long studyId, const nlohmann::json& result);
  // Studies left "running" or "queued" by a process that stopped (labd at
  // start-up): marked "interrupted"; their stored runs stay. Returns how many.
  int markInterrupted();

 private:
  Database& db_;
};

}  // namespace rl::db
