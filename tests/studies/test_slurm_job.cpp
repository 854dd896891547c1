// The Slurm job directory without Slurm: the script a submission writes, and
// gathering shard files (made here by running the shards in-process, as the
// array tasks would) into one database. The real cluster: slurm_test.sh.
#include "robustlab/studies/export.hpp"
#include "robustlab/studies/runner.hpp"
#include "robustlab/studies/slurm.hpp"
#include "study_test_support.hpp"

#include <fstream>
#include <sstream>

namespace rl::studies {
namespace {

using nlohmann::json;
using test::library;

const char* kStudy = R"({"id": "sl", "scenario": "ch2-regulation", "controller": "smc", "duration": 0.3,
  "design": {"gains": {"k": [4, 8, 12], "W": [50, 100]}}, "objectives": [{"metric": "rmse"}], "series": {"best": 1}})";

TEST(SlurmJob, TheScriptRunsOneShardPerArrayTaskIntoItsOwnFile) {
  test::TempDir dir;
  std::ofstream(dir / "s.json") << kStudy;
  const auto st = loadStudy(dir / "s.json", library());
  SlurmOptions o;
  o.dir = dir / "job";
  o.arraySize = 3;
  o.partition = "short";
  o.cpusPerTask = 2;
  o.labctl = "/opt/robustlab/bin/labctl";
  o.scenarioDir = "/opt/robustlab/scenarios";
  o.dryRun = true;
  const auto job = submitStudy(st, dir / "s.json", o);
  std::ifstream in(dir / "job" / "job.sh");
  std::stringstream script;
  script << in.rdbuf();
  const std::string s = script.str();
  for (const char* line : {"#SBATCH --array=0-2\n", "#SBATCH --partition=short\n", "#SBATCH --cpus-per-task=2\n",
                           "export ROBUSTLAB_SCENARIOS='/opt/robustlab/scenarios'\n",
                           "--shard \"${SLURM_ARRAY_TASK_ID}/3\"", "/shard-${SLURM_ARRAY_TASK_ID}.db\"",
                           "exec '/opt/robustlab/bin/labctl' study run '"})
    EXPECT_NE(s.find(line), std::string::npos) << line << " not in\n" << s;
  EXPECT_TRUE(std::filesystem::exists(job.studyFile()));
  EXPECT_EQ(readJob(dir / "job").arraySize, 3);
  // Bad options are refused before anything is written.
  o.dir = dir / "job2";
  o.partition = "a;rm -rf";
  EXPECT_THROW(submitStudy(st, dir / "s.json", o), StudyError);
  o.partition = "";
  o.arraySize = 0;
  EXPECT_THROW(submitStudy(st, dir / "s.json", o), StudyError);
}

TEST(SlurmJob, GatheringShardsGivesTheLocalResultsAndIsIdempotent) {
  test::TempDir dir;
  std::ofstream(dir / "s.json") << kStudy;
  const auto st = loadStudy(dir / "s.json", library());
  SlurmOptions o;
  o.dir = dir / "job";
  o.arraySize = 4;
  o.labctl = "labctl";
  o.dryRun = true;
  const auto job = submitStudy(st, dir / "s.json", o);
  for (int i : {0, 1, 3}) {  // shard 2 has not run yet
    db::Database shard(job.shardDb(i));
    RunnerOptions opt;
    opt.shard = {i, 4};
    runStudy(st, library(), shard, opt);
  }
  db::Database target(dir / "all.db");
  auto g = gatherJob(job, library(), target);
  EXPECT_EQ(g.stored, 5);  // shard i holds runs i and i + 4 of the 6
  EXPECT_EQ(g.missingShards, std::vector<int>{2});
  EXPECT_EQ(g.seriesStored, 0);
  {
    db::Database shard(job.shardDb(2));
    RunnerOptions opt;
    opt.shard = {2, 4};
    runStudy(st, library(), shard, opt);
  }
  g = gatherJob(job, library(), target);
  EXPECT_EQ(g.stored, 6);
  EXPECT_TRUE(g.missingShards.empty());
  EXPECT_EQ(g.seriesStored, 1) << "the best run's series, once the study is complete";
  g = gatherJob(job, library(), target);
  EXPECT_EQ(g.stored, 6);
  EXPECT_EQ(g.seriesStored, 0) << "gathering again stores nothing twice";

  db::Database local(dir / "local.db");
  runStudy(st, library(), local, {});
  db::StudyStore a(target), b(local);
  std::ostringstream ca, cb;
  writeStudyCsv(a, *a.find("sl", "design"), library(), ca);
  writeStudyCsv(b, *b.find("sl", "design"), library(), cb);
  EXPECT_EQ(ca.str(), cb.str());
  EXPECT_EQ(a.find("sl", "design")->status, "complete");
}

}  // namespace
}  // namespace rl::studies
