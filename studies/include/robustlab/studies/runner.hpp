// Running a study's design on all cores, resumably, into SQLite.
//
// Workers (one thread per job) take the pending run indices of their shard in
// order from a shared counter and evaluate them; the calling thread stores
// finished runs in batches (one transaction every `batchSeconds`) and reports
// progress. The stored rows are the state: a rerun of the same study against
// the same database skips every run already stored, so an interrupted study
// (stop flag, SIGINT, a killed job) continues where it stopped.
#pragma once

#include "robustlab/db/studies.hpp"
#include "robustlab/studies/design.hpp"
#include "robustlab/studies/evaluate.hpp"
#include "robustlab/studies/study.hpp"

#include <atomic>
#include <functional>
#include <string>

namespace rl::studies {

// Shard i of N (0 ≤ i < N): the runs whose index ≡ i (mod N).
struct Shard {
  int index = 0, count = 1;
  bool contains(long long runIndex) const { return runIndex % count == index; }
};
// Parses "i/N"; throws StudyError naming the form.
Shard parseShard(const std::string& text);

struct Progress {
  long long done = 0;      // runs of this shard stored (including those found already stored)
  long long total = 0;     // runs in this shard
  long long ranNow = 0;    // runs evaluated in this call
  double elapsed = 0;      // s since the start of this call
  double rate = 0;         // runs/s in this call
  double eta = 0;          // s, estimated
  long long infeasible = 0, diverged = 0;  // among the runs of this call
};

struct RunnerOptions {
  int jobs = 1;
  Shard shard;
  bool replace = false;               // discard stored results of a changed study
  double batchSeconds = 0.5;          // how often finished runs are committed
  const std::atomic<bool>* stop = nullptr;  // set to stop after the runs under way
  std::function<void(const Progress&)> onProgress;  // from the calling thread, about 10 times a second and at the end
  bool storeSeries = true;            // the series the study asks for (runs/best)
};

struct RunnerResult {
  long long studyId = 0;
  Progress progress;
  bool interrupted = false;
  bool complete = false;    // every run of the whole design (all shards) is stored
  int seriesStored = 0;
};

// Creates or resumes the study in `db` and runs what is pending. Throws
// StudyError (bad study) or db::DbError.
RunnerResult runStudy(const Study& study, const lab::ScenarioLibrary& lib, db::Database& db, const RunnerOptions& options);

// The study's row for `db` (name, kind "design", hash, total, spec).
db::StudyRecord studyRecord(const Study& study, long long total);

// Stores the series of the requested runs (study.series.runs, and the `best`
// feasible runs by objective when every run is stored) that are stored
// without one: each such run is run again (runs are deterministic) and kept
// as a normal run row linked from its study row. Returns how many it stored.
int storeRequestedSeries(const Study& study, const Design& design, db::Database& db, long long studyId);

// The run request of index `index` (scenario: `plantScenario`, built by the caller).
RunRequest requestFor(const Design& design, long long index, const lab::Scenario& plantScenario);

}  // namespace rl::studies
