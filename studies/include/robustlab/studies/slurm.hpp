// Scale-out on a Slurm cluster: a study's design split into N shards run by
// one job array (task i runs `labctl study run --shard i/N` into its own
// SQLite file in the job directory), then gathered into one database.
// Slurm does the distribution; nothing here schedules.
//
// The job directory holds: study.json (a copy of the study file as submitted),
// job.sh (the sbatch script), job.json (job id, shards, paths), logs/, and
// shard-<i>.db per task.
#pragma once

#include "robustlab/db/studies.hpp"
#include "robustlab/studies/study.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace rl::studies {

struct SlurmOptions {
  std::filesystem::path dir;       // job directory (created)
  int arraySize = 4;               // shards = array tasks
  std::string partition;           // empty: the cluster's default
  int cpusPerTask = 1;             // --jobs of each task
  std::string timeLimit;           // sbatch --time, empty: the partition's
  std::filesystem::path labctl;    // the labctl the tasks run
  std::filesystem::path scenarioDir;
  bool dryRun = false;             // write the files, do not call sbatch
};

struct SlurmJob {
  std::string jobId;               // empty for a dry run
  int arraySize = 0;
  std::string studyId, hash;
  std::filesystem::path dir;
  std::filesystem::path shardDb(int i) const { return dir / ("shard-" + std::to_string(i) + ".db"); }
  std::filesystem::path studyFile() const { return dir / "study.json"; }
};

// The sbatch script for `job` (pure; exposed for tests and --dry-run).
std::string jobScript(const Study& study, const SlurmJob& job, const SlurmOptions& options);

// Writes the job directory and submits the array with `sbatch --parsable`.
// Throws StudyError (bad options, sbatch missing or refusing, with its message).
SlurmJob submitStudy(const Study& study, const std::filesystem::path& studyFile, const SlurmOptions& options);

// Reads job.json of a job directory. Throws StudyError.
SlurmJob readJob(const std::filesystem::path& dir);

struct ShardState {
  int index = 0;
  std::string state;       // from squeue (PENDING, RUNNING, ...), or "finished" / "not started" from its file
  long long done = 0, total = 0;
};
// Each task's state: squeue's view while Slurm knows the task, then its shard file.
std::vector<ShardState> jobStatus(const SlurmJob& job, const lab::ScenarioLibrary& lib);

struct GatherResult {
  long long studyId = 0;
  long long merged = 0;         // rows copied this time
  long long stored = 0, total = 0;
  std::vector<int> missingShards;  // without a file or with runs missing
  int seriesStored = 0;
};
// Merges every shard file into `db` (idempotent: gathering twice changes
// nothing). When every run is there the study is complete and the requested
// series are stored. Throws StudyError when a shard holds another study.
GatherResult gatherJob(const SlurmJob& job, const lab::ScenarioLibrary& lib, db::Database& db);

}  // namespace rl::studies
