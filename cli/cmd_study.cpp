// labctl study run|export|list|submit|status|gather: studies over gains and
// plant uncertainty (docs/studies.md).
#include "command.hpp"

#include "robustlab/studies/export.hpp"
#include "robustlab/studies/runner.hpp"
#include "robustlab/studies/slurm.hpp"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <thread>

namespace rl::cli {

namespace {

using nlohmann::json;

constexpr const char* kDefaultDb = "data/robustlab.db";
constexpr int kExitInterrupted = 130;

std::atomic<bool> gStop{false};

extern "C" void onInterrupt(int) {
  gStop.store(true);
  std::signal(SIGINT, SIG_DFL);  // a second Ctrl-C ends at once
  std::signal(SIGTERM, SIG_DFL);
}

std::string duration(double s) {
  char buf[32];
  if (s < 60) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 3600) std::snprintf(buf, sizeof buf, "%d min %02d s", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  else std::snprintf(buf, sizeof buf, "%d h %02d min", static_cast<int>(s) / 3600, (static_cast<int>(s) / 60) % 60);
  return buf;
}

// A progress bar on a terminal, a line every 10 s otherwise (logs, Slurm).
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled), tty_(isatty(STDERR_FILENO) != 0) {}
  void operator()(const studies::Progress& p) {
    if (!enabled_) return;
    const bool end = p.done >= p.total;
    if (!tty_ && !end && p.elapsed - lastLine_ < 10) return;
    lastLine_ = p.elapsed;
    const double frac = p.total ? static_cast<double>(p.done) / static_cast<double>(p.total) : 1.0;
    constexpr int width = 30;
    const int filled = static_cast<int>(frac * width);
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.append(static_cast<std::size_t>(width - filled), '.');
    char buf[200];
    std::snprintf(buf, sizeof buf, "[%s] %lld/%lld (%3.0f%%)  %.1f runs/s  ETA %s", bar.c_str(), p.done, p.total,
                  100 * frac, p.rate, p.rate > 0 ? duration(p.eta).c_str() : "?");
    if (tty_) std::cerr << "\r" << buf << "\x1b[K" << std::flush;
    else std::cerr << buf << "\n";
    drawn_ = true;
  }
  void finish() {
    if (enabled_ && tty_ && drawn_) std::cerr << "\n";
  }

 private:
  bool enabled_, tty_;
  bool drawn_ = false;
  double lastLine_ = -1e9;
};

struct StudyArgs {
  std::string file, db = kDefaultDb, shard, format = "csv", out, partition, dir, time;
  int jobs = 0, arraySize = 4, cpusPerTask = 1;
  bool replace = false, noProgress = false, slurm = false, wait = false;
};

int defaultJobs() {
  const auto n = std::thread::hardware_concurrency();
  return n ? static_cast<int>(n) : 1;
}

// A study given as a file, or by its id in the database.
db::StudyRecord findStudy(db::StudyStore& store, Context& ctx, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(what, ec)) {
    const auto st = studies::loadStudy(what, ctx.library());
    if (auto r = store.find(st.id, "design")) return *r;
    if (auto r = store.find(st.id, "tune")) return *r;
    throw BadInput("study '" + st.id + "' is not in the database yet (run it first: labctl study run " + what + ")");
  }
  if (auto r = store.find(what, "design")) return *r;
  if (auto r = store.find(what, "tune")) return *r;
  std::string names;
  for (const auto& s : store.list()) names += (names.empty() ? "" : ", ") + s.name;
  throw BadInput("no study file or stored study '" + what + "'; stored: " + (names.empty() ? "none" : names));
}

int runCommand(Context& ctx, const StudyArgs& a) {
  const auto study = studies::loadStudy(a.file, ctx.library());
  studies::RunnerOptions opt;
  opt.jobs = a.jobs > 0 ? a.jobs : defaultJobs();
  if (!a.shard.empty()) opt.shard = studies::parseShard(a.shard);
  opt.replace = a.replace;
  opt.stop = &gStop;
  ProgressBar bar(!a.noProgress);
  opt.onProgress = [&bar](const studies::Progress& p) { bar(p); };
  db::Database db(a.db);
  std::signal(SIGINT, onInterrupt);
  std::signal(SIGTERM, onInterrupt);
  const auto r = studies::runStudy(study, ctx.library(), db, opt);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  bar.finish();
  const auto& p = r.progress;
  const long long before = p.done - p.ranNow;
  std::cout << "study '" << study.id << "'" << (opt.shard.count > 1 ? " shard " + a.shard : std::string()) << ": "
            << p.done << "/" << p.total << " runs stored in " << a.db;
  if (before > 0) std::cout << " (" << before << " already there)";
  std::cout << "; " << p.infeasible << " of the " << p.ranNow << " new runs not feasible, " << p.diverged << " diverged";
  if (r.seriesStored) std::cout << "; " << r.seriesStored << " series stored";
  std::cout << "\n";
  if (r.interrupted) std::cout << "interrupted: run the same command again to continue\n";
  char buf[128];
  std::snprintf(buf, sizeof buf, "%lld runs in %.2f s (%.1f runs/s)\n", p.ranNow, p.elapsed, p.rate);
  std::cout << buf;
  return r.interrupted ? kExitInterrupted : kExitOk;
}

int exportCommand(Context& ctx, const StudyArgs& a) {
  db::Database db(a.db);
  db::StudyStore store(db);
  const auto rec = findStudy(store, ctx, a.file);
  std::ofstream file;
  std::ostream* out = &std::cout;
  if (!a.out.empty()) {
    file.open(a.out);
    if (!file) throw BadInput("--out: cannot write '" + a.out + "'");
    out = &file;
  }
  if (a.format == "csv") studies::writeStudyCsv(store, rec, ctx.library(), *out);
  else if (a.format == "json") studies::writeStudyJson(store, rec, *out);
  else throw BadInput("--format '" + a.format + "'; allowed: csv, json");
  return kExitOk;
}

int listCommand(const StudyArgs& a) {
  db::Database db(a.db);
  db::StudyStore store(db);
  for (const auto& s : store.list())
    std::cout << s.name << "  " << s.kind << "  " << s.scenario << "/" << s.controller << "  " << s.done << "/" << s.total
              << "  " << s.status << "  " << s.updatedAt << "\n";
  return kExitOk;
}

// The job directory given, or the only one in the current directory.
std::filesystem::path jobDir(const std::string& given) {
  if (!given.empty()) return given;
  std::vector<std::filesystem::path> found;
  for (const auto& e : std::filesystem::directory_iterator("."))
    if (e.is_directory() && std::filesystem::exists(e.path() / "job.json")) found.push_back(e.path());
  if (found.size() == 1) return found.front();
  std::string names;
  for (const auto& f : found) names += (names.empty() ? "" : ", ") + f.filename().string();
  throw BadInput(found.empty() ? "no job directory here (made by labctl study submit); give its path"
                               : "several job directories here (" + names + "); give one");
}

int submitCommand(Context& ctx, const StudyArgs& a) {
  if (!a.slurm) throw BadInput("study submit: say where: --slurm (the only scheduler supported)");
  const auto study = studies::loadStudy(a.file, ctx.library());
  studies::SlurmOptions o;
  o.dir = a.dir.empty() ? std::filesystem::path(study.id + ".slurm") : std::filesystem::path(a.dir);
  o.arraySize = a.arraySize;
  o.partition = a.partition;
  o.cpusPerTask = a.cpusPerTask;
  o.timeLimit = a.time;
  o.labctl = std::filesystem::read_symlink("/proc/self/exe");
  o.scenarioDir = ctx.scenarioDir.empty() ? lab::defaultScenarioDir() : std::filesystem::path(ctx.scenarioDir);
  o.dryRun = a.wait;  // --dry-run
  const auto job = studies::submitStudy(study, a.file, o);
  if (job.jobId.empty()) std::cout << "wrote " << (job.dir / "job.sh").string() << " (not submitted)\n";
  else
    std::cout << "submitted job " << job.jobId << ": " << job.arraySize << " array tasks for study '" << study.id << "' in "
              << job.dir.string() << "\nfollow it with: labctl study status " << job.dir.string()
              << "\nthen merge it with: labctl study gather " << job.dir.string() << " --db FILE\n";
  return kExitOk;
}

int statusCommand(Context& ctx, const StudyArgs& a) {
  const auto job = studies::readJob(jobDir(a.dir));
  const auto shards = studies::jobStatus(job, ctx.library());
  long long done = 0, total = 0;
  int finished = 0;
  std::cout << "study '" << job.studyId << "', job " << (job.jobId.empty() ? "(not submitted)" : job.jobId) << "\n";
  for (const auto& s : shards) {
    std::cout << "  task " << s.index << "  " << s.state << "  " << s.done << "/" << s.total << "\n";
    done += s.done;
    total += s.total;
    finished += s.state == "finished";
  }
  std::cout << done << "/" << total << " runs, " << finished << "/" << shards.size() << " tasks finished\n";
  return kExitOk;
}

int gatherCommand(Context& ctx, const StudyArgs& a) {
  const auto job = studies::readJob(jobDir(a.dir));
  db::Database db(a.db);
  const auto g = studies::gatherJob(job, ctx.library(), db);
  std::cout << "gathered " << g.merged << " runs of study '" << job.studyId << "' into " << a.db << ": " << g.stored << "/"
            << g.total << " stored";
  if (g.seriesStored) std::cout << ", " << g.seriesStored << " series";
  std::cout << "\n";
  if (!g.missingShards.empty()) {
    std::cout << "incomplete shards:";
    for (int i : g.missingShards) std::cout << " " << i;
    std::cout << " (rerun them with: labctl study run " << job.studyFile().string() << " --shard i/" << job.arraySize
              << " --db " << job.dir.string() << "/shard-i.db, then gather again)\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void registerStudyCommands(CLI::App& app, Context& ctx, Commands& commands) {
  auto* study = app.add_subcommand("study", "studies: gain sweeps and Monte Carlo runs (docs/studies.md)");
  study->require_subcommand(1);

  auto r = std::make_shared<StudyArgs>();
  auto* run = study->add_subcommand("run", "run a study's design in parallel into SQLite (resumable)");
  run->add_option("file", r->file, "study file (JSON)")->required();
  run->add_option("--jobs,-j", r->jobs, "parallel runs (default: the number of cores)")->check(CLI::Range(1, 1024));
  run->add_option("--db", r->db, "SQLite database (default data/robustlab.db)");
  run->add_option("--shard", r->shard, "run only shard i of N (i/N, 0 ≤ i < N)");
  run->add_flag("--replace", r->replace, "discard stored results of this study when its definition changed");
  run->add_flag("--no-progress", r->noProgress, "no progress bar");
  commands.add(run, [&ctx, r] { return runCommand(ctx, *r); });

  auto e = std::make_shared<StudyArgs>();
  auto* exp = study->add_subcommand("export", "write a stored study's runs as CSV or JSON");
  exp->add_option("study", e->file, "study file or stored study id")->required();
  exp->add_option("--db", e->db, "SQLite database (default data/robustlab.db)");
  exp->add_option("--format", e->format, "csv (default) or json");
  exp->add_option("--out,-o", e->out, "output file (default: standard output)");
  commands.add(exp, [&ctx, e] { return exportCommand(ctx, *e); });

  auto l = std::make_shared<StudyArgs>();
  auto* list = study->add_subcommand("list", "the studies stored in a database");
  list->add_option("--db", l->db, "SQLite database (default data/robustlab.db)");
  commands.add(list, [l] { return listCommand(*l); });

  auto sb = std::make_shared<StudyArgs>();
  auto* submit = study->add_subcommand("submit", "submit a study to Slurm as a job array of shards");
  submit->add_option("file", sb->file, "study file (JSON)")->required();
  submit->add_flag("--slurm", sb->slurm, "submit with sbatch (required)");
  submit->add_option("--partition", sb->partition, "Slurm partition (default: the cluster's)");
  submit->add_option("--array-size", sb->arraySize, "shards = array tasks (default 4)");
  submit->add_option("--cpus-per-task", sb->cpusPerTask, "cores per task, its --jobs (default 1)");
  submit->add_option("--time", sb->time, "sbatch --time of each task (default: the partition's)");
  submit->add_option("--dir", sb->dir, "job directory (default ./<study id>.slurm)");
  submit->add_flag("--dry-run", sb->wait, "write the job directory and script without submitting");
  commands.add(submit, [&ctx, sb] { return submitCommand(ctx, *sb); });

  auto st = std::make_shared<StudyArgs>();
  auto* status = study->add_subcommand("status", "the state of a submitted study's array tasks");
  status->add_option("dir", st->dir, "job directory (default: the only one here)");
  commands.add(status, [&ctx, st] { return statusCommand(ctx, *st); });

  auto ga = std::make_shared<StudyArgs>();
  auto* gather = study->add_subcommand("gather", "merge a submitted study's shard files into a database");
  gather->add_option("dir", ga->dir, "job directory (default: the only one here)");
  gather->add_option("--db", ga->db, "SQLite database (default data/robustlab.db)");
  commands.add(gather, [&ctx, ga] { return gatherCommand(ctx, *ga); });

}

}  // namespace rl::cli
