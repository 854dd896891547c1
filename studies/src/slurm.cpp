#include "robustlab/studies/slurm.hpp"

#include "robustlab/studies/design.hpp"
#include "robustlab/studies/runner.hpp"

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

namespace rl::studies {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// Single-quoted for bash.
std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

struct Command {
  int status = -1;
  std::string out;
};

// Runs a shell command line, capturing stdout and stderr.
Command capture(const std::string& cmd) {
  Command r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

bool validName(const std::string& s) {
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.' || c == ',')) return false;
  return true;
}

}  // namespace

std::string jobScript(const Study& study, const SlurmJob& job, const SlurmOptions& o) {
  std::ostringstream s;
  const std::string dir = fs::absolute(job.dir).string();
  s << "#!/bin/bash\n"
    << "# RobustLab study '" << study.id << "': " << job.arraySize << " shards as one Slurm job array.\n"
    << "# Each task runs its shard into its own SQLite file; gather with: labctl study gather " << quote(dir) << "\n"
    << "#SBATCH --job-name=rl-" << study.id << "\n"
    << "#SBATCH --array=0-" << (job.arraySize - 1) << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << o.cpusPerTask << "\n"
    << "#SBATCH --output=" << dir << "/logs/task-%a.out\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.timeLimit.empty()) s << "#SBATCH --time=" << o.timeLimit << "\n";
  s << "set -euo pipefail\n";
  if (!o.scenarioDir.empty()) s << "export ROBUSTLAB_SCENARIOS=" << quote(fs::absolute(o.scenarioDir).string()) << "\n";
  s << "exec " << quote(fs::absolute(o.labctl).string()) << " study run " << quote(dir + "/study.json")
    << " --shard \"${SLURM_ARRAY_TASK_ID}/" << job.arraySize << "\" --db " << quote(dir) << "\"/shard-${SLURM_ARRAY_TASK_ID}.db\""
    << " --jobs \"${SLURM_CPUS_PER_TASK:-" << o.cpusPerTask << "}\" --no-progress\n";
  return s.str();
}

SlurmJob submitStudy(const Study& study, const fs::path& studyFile, const SlurmOptions& o) {
  if (o.arraySize < 1 || o.arraySize > 10000) throw StudyError("--array-size " + std::to_string(o.arraySize) + "; allowed: 1 to 10000");
  if (o.cpusPerTask < 1 || o.cpusPerTask > 1024) throw StudyError("--cpus-per-task: allowed: 1 to 1024");
  if (!validName(o.partition)) throw StudyError("--partition '" + o.partition + "': letters, digits, '-', '_', '.' and ',' only");
  if (!o.timeLimit.empty() && o.timeLimit.find_first_not_of("0123456789:-") != std::string::npos)
    throw StudyError("--time '" + o.timeLimit + "': use Slurm's forms, e.g. 30, 1:00:00 or 1-00:00:00");
  if (!study.hasDesign) throw StudyError("study '" + study.id + "' has no 'design' to run");
  SlurmJob job;
  job.arraySize = o.arraySize;
  job.studyId = study.id;
  job.hash = study.hash;
  job.dir = fs::absolute(o.dir);
  std::error_code ec;
  if (fs::exists(job.dir / "job.json", ec))
    throw StudyError("'" + job.dir.string() + "' already holds a submitted job; gather it or choose another --dir");
  fs::create_directories(job.dir / "logs", ec);
  if (ec) throw StudyError("cannot create '" + job.dir.string() + "': " + ec.message());
  fs::copy_file(studyFile, job.studyFile(), fs::copy_options::overwrite_existing, ec);
  if (ec) throw StudyError("cannot copy the study file into '" + job.dir.string() + "': " + ec.message());
  const fs::path script = job.dir / "job.sh";
  std::ofstream(script) << jobScript(study, job, o);
  fs::permissions(script, fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read, ec);
  if (!o.dryRun) {
    const auto r = capture("sbatch --parsable " + quote(script.string()));
    if (r.status == -1 || r.status == 127)
      throw StudyError("sbatch is not available here (install Slurm's client, e.g. Debian slurm-client): " + r.out);
    if (r.status != 0) throw StudyError("sbatch refused the job: " + r.out);
    std::string id = r.out.substr(0, r.out.find_first_of(";\n"));
    if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
      throw StudyError("sbatch answered '" + r.out + "', not a job id");
    job.jobId = id;
  }
  json j = {{"job_id", job.jobId}, {"array_size", job.arraySize}, {"study", job.studyId}, {"hash", job.hash},
            {"partition", o.partition}, {"cpus_per_task", o.cpusPerTask}, {"submitted_from", fs::absolute(studyFile).string()}};
  std::ofstream(job.dir / "job.json") << j.dump(2) << "\n";
  return job;
}

SlurmJob readJob(const fs::path& dir) {
  std::ifstream in(dir / "job.json");
  if (!in) throw StudyError("'" + dir.string() + "' is not a job directory (no job.json; made by labctl study submit)");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw StudyError((dir / "job.json").string() + ": " + e.what());
  }
  SlurmJob job;
  job.dir = fs::absolute(dir);
  job.jobId = j.value("job_id", std::string());
  job.arraySize = j.value("array_size", 0);
  job.studyId = j.value("study", std::string());
  job.hash = j.value("hash", std::string());
  if (job.arraySize < 1) throw StudyError((dir / "job.json").string() + ": no array_size");
  return job;
}

std::vector<ShardState> jobStatus(const SlurmJob& job, const lab::ScenarioLibrary& lib) {
  const Study study = loadStudy(job.studyFile(), lib);
  const Design design(study, lib.get(study.scenario));
  std::map<int, std::string> queued;
  if (!job.jobId.empty()) {
    const auto r = capture("squeue -h -r -j " + job.jobId + " -o '%K %T'");
    if (r.status == 0) {
      std::istringstream lines(r.out);
      std::string task, state;
      while (lines >> task >> state)
        if (task.find_first_not_of("0123456789") == std::string::npos) queued[std::stoi(task)] = state;
    }
  }
  std::vector<ShardState> out;
  for (int i = 0; i < job.arraySize; ++i) {
    ShardState s;
    s.index = i;
    for (long long k = i; k < design.size(); k += job.arraySize) ++s.total;
    std::error_code ec;
    if (fs::exists(job.shardDb(i), ec)) {
      db::Database db(job.shardDb(i));
      db::StudyStore store(db);
      if (const auto rec = store.find(study.id, "design")) s.done = rec->done;
    }
    if (auto it = queued.find(i); it != queued.end()) s.state = it->second;
    else if (s.done >= s.total) s.state = "finished";
    else if (fs::exists(job.shardDb(i), ec)) s.state = "stopped";
    else s.state = job.jobId.empty() ? "not submitted" : "not started";
    out.push_back(s);
  }
  return out;
}

GatherResult gatherJob(const SlurmJob& job, const lab::ScenarioLibrary& lib, db::Database& db) {
  const Study study = loadStudy(job.studyFile(), lib);
  const Design design(study, lib.get(study.scenario));
  db::StudyStore target(db);
  const auto rec = target.open(studyRecord(study, design.size()), false);
  GatherResult g;
  g.studyId = rec.id;
  g.total = design.size();
  for (int i = 0; i < job.arraySize; ++i) {
    std::error_code ec;
    if (!fs::exists(job.shardDb(i), ec)) {
      g.missingShards.push_back(i);
      continue;
    }
    db::Database shard(job.shardDb(i));
    db::StudyStore store(shard);
    const auto srec = store.find(study.id, "design");
    if (!srec) {
      g.missingShards.push_back(i);
      continue;
    }
    if (srec->hash != study.hash)
      throw StudyError(job.shardDb(i).string() + " holds another definition of study '" + study.id + "'");
    long long expected = 0;
    for (long long k = i; k < design.size(); k += job.arraySize) ++expected;
    if (srec->done < expected) g.missingShards.push_back(i);
    constexpr long long kPage = 5000;
    for (long long off = 0;; off += kPage) {
      auto rows = store.runs(srec->id, off, kPage);
      for (auto& r : rows) r.runId.reset();  // series stay in their shard; stored again below
      target.insertRuns(rec.id, rows, false);
      g.merged += static_cast<long long>(rows.size());
      if (static_cast<long long>(rows.size()) < kPage) break;
    }
  }
  g.stored = target.count(rec.id);
  const bool complete = g.stored == g.total;
  target.setStatus(rec.id, complete ? "complete" : "partial");
  if (complete) g.seriesStored = storeRequestedSeries(study, design, db, rec.id);
  db.checkpoint();
  return g;
}

}  // namespace rl::studies
