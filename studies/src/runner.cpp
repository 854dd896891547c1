#include "robustlab/studies/runner.hpp"

#include "robustlab/lab/output.hpp"

#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

namespace rl::studies {

using nlohmann::json;

Shard parseShard(const std::string& text) {
  const auto slash = text.find('/');
  Shard s;
  try {
    if (slash == std::string::npos) throw std::invalid_argument(text);
    std::size_t a = 0, b = 0;
    s.index = std::stoi(text.substr(0, slash), &a);
    s.count = std::stoi(text.substr(slash + 1), &b);
    if (a != slash || b != text.size() - slash - 1) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    throw StudyError("--shard '" + text + "': expected i/N, e.g. 0/4 (shard i of N, 0 ≤ i < N)");
  }
  if (s.count < 1 || s.index < 0 || s.index >= s.count)
    throw StudyError("--shard '" + text + "': allowed: 0 ≤ i < N and N ≥ 1");
  return s;
}

db::StudyRecord studyRecord(const Study& study, long long total) {
  db::StudyRecord r;
  r.name = study.id;
  r.kind = "design";
  r.title = study.title;
  r.scenario = study.scenario;
  r.controller = study.controller;
  r.hash = study.hash;
  r.spec = study.raw;
  r.total = total;
  return r;
}

RunRequest requestFor(const Design& design, long long index, const lab::Scenario& plantScenario) {
  const RunKey k = design.key(index);
  RunRequest r;
  r.index = k.index;
  r.point = k.point;
  r.plant = k.plant;
  r.seed = k.seed;
  r.scenario = &plantScenario;
  r.gains = design.gains(k.point);
  r.gainJson = design.gainJson(k.point);
  r.plantJson = design.plantJson(k.plant);
  return r;
}

namespace {

json channelsJson(const std::vector<lab::Channel>& channels) {
  json out = json::array();
  for (const auto& c : channels)
    out.push_back({{"name", c.name}, {"unit", c.unit}, {"group", c.group}, {"joint", c.joint}, {"description", c.description}});
  return out;
}

// Plant scenarios: all built up front for up to kCachedPlants samples, else per run.
constexpr long long kCachedPlants = 4096;

}  // namespace

int storeRequestedSeries(const Study& study, const Design& design, db::Database& db, long long studyId) {
  db::StudyStore store(db);
  std::vector<long long> wanted = study.series.runs;
  if (study.series.best > 0 && store.count(studyId) == design.size())
    for (long long i : store.best(studyId, study.series.best)) wanted.push_back(i);
  std::sort(wanted.begin(), wanted.end());
  wanted.erase(std::unique(wanted.begin(), wanted.end()), wanted.end());
  int stored = 0;
  for (long long idx : wanted) {
    const auto row = store.run(studyId, idx);
    if (!row || row->runId) continue;
    const RunKey k = design.key(idx);
    const lab::Scenario sc = design.plantScenario(k.plant);
    std::unique_ptr<lab::Run> run;
    const auto again = evaluateRun(study, requestFor(design, idx, sc), &run);
    const auto& e = run->experiment();
    db::RunRecord rr;
    rr.scenario = study.scenario;
    rr.controller = study.controller;
    rr.mode = "fast";
    rr.speed = 0;
    rr.seed = e.seed;
    rr.duration = e.duration;
    rr.Ts = e.plant->controlPeriod();
    rr.createdAt = db::isoNow();
    rr.channels = channelsJson(run->recorder().channels());
    rr.joints = sc.jointNames;
    rr.conditions = lab::conditionsJson(e.controller->conditions());
    rr.params = e.controller->params();
    rr.id = db.createRun(rr);
    const json doc = lab::runJson(*run, lab::runMetrics(*run));
    rr.status = lab::toString(run->status());
    rr.endedAt = db::isoNow();
    rr.tEnd = run->end().t;
    rr.steps = run->end().steps;
    rr.cause = run->end().cause;
    rr.rows = static_cast<long long>(run->recorder().published());
    rr.events = doc.at("events");
    rr.metrics = doc.at("joints");
    db.storeRun(rr, run->recorder(), run->recorder().published());
    store.linkSeries(studyId, idx, rr.id);
    (void)again;
    ++stored;
  }
  if (stored) db.checkpoint();
  return stored;
}

RunnerResult runStudy(const Study& study, const lab::ScenarioLibrary& lib, db::Database& db, const RunnerOptions& opt) {
  if (!study.hasDesign)
    throw StudyError("study '" + study.id + "' has no 'design' to run (a tuning file is run with labctl tune)");
  const auto& scenario = lib.get(study.scenario);
  const Design design(study, scenario);
  db::StudyStore store(db);
  const auto rec = store.open(studyRecord(study, design.size()), opt.replace);

  // What this shard still has to do.
  const auto done = store.doneIndices(rec.id);
  std::vector<long long> pending;
  long long shardTotal = 0;
  std::size_t di = 0;
  for (long long i = opt.shard.index; i < design.size(); i += opt.shard.count) {
    ++shardTotal;
    while (di < done.size() && done[di] < i) ++di;
    if (di < done.size() && done[di] == i) continue;
    pending.push_back(i);
  }

  std::vector<std::optional<lab::Scenario>> plantCache;
  if (design.variesPlant() && design.plants() <= kCachedPlants) {
    plantCache.resize(static_cast<std::size_t>(design.plants()));
    std::vector<bool> needed(plantCache.size(), false);
    for (long long i : pending) needed[static_cast<std::size_t>(design.key(i).plant)] = true;
    for (std::size_t p = 0; p < plantCache.size(); ++p)
      if (needed[p]) plantCache[p] = design.plantScenario(static_cast<long long>(p));
  }

  RunnerResult result;
  result.studyId = rec.id;
  Progress prog;
  prog.total = shardTotal;
  prog.done = shardTotal - static_cast<long long>(pending.size());

  std::atomic<std::size_t> next{0};
  std::atomic<bool> halt{false};
  std::mutex m;
  std::condition_variable cv;
  std::vector<db::StudyRunRecord> finished;
  std::exception_ptr error;
  int running = 0;

  auto worker = [&] {
    std::optional<lab::Scenario> own;
    long long ownPlant = -1;
    try {
      for (;;) {
        if (halt.load() || (opt.stop && opt.stop->load())) break;
        const std::size_t k = next.fetch_add(1);
        if (k >= pending.size()) break;
        const long long idx = pending[k];
        const RunKey key = design.key(idx);
        const lab::Scenario* sc = &scenario;
        if (design.variesPlant()) {
          if (!plantCache.empty()) sc = &*plantCache[static_cast<std::size_t>(key.plant)];
          else {
            if (key.plant != ownPlant) {
              own = design.plantScenario(key.plant);
              ownPlant = key.plant;
            }
            sc = &*own;
          }
        }
        auto r = evaluateRun(study, requestFor(design, idx, *sc));
        {
          std::lock_guard lock(m);
          finished.push_back(std::move(r));
        }
        cv.notify_one();
      }
    } catch (...) {
      std::lock_guard lock(m);
      if (!error) error = std::current_exception();
      halt = true;
    }
    {
      std::lock_guard lock(m);
      --running;
    }
    cv.notify_one();
  };

  const int jobs = std::max(1, std::min<int>(opt.jobs, static_cast<int>(std::max<std::size_t>(1, pending.size()))));
  const auto t0 = std::chrono::steady_clock::now();
  auto lastCommit = t0;
  std::vector<std::thread> threads;
  running = jobs;
  for (int i = 0; i < jobs; ++i) threads.emplace_back(worker);

  std::vector<db::StudyRunRecord> batch;
  auto report = [&] {
    prog.elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    prog.rate = prog.elapsed > 0 ? static_cast<double>(prog.ranNow) / prog.elapsed : 0;
    prog.eta = prog.rate > 0 ? static_cast<double>(prog.total - prog.done) / prog.rate : 0;
    if (opt.onProgress) opt.onProgress(prog);
  };
  auto commit = [&] {
    if (batch.empty()) return;
    store.insertRuns(rec.id, batch);
    for (const auto& r : batch) {
      ++prog.done;
      ++prog.ranNow;
      if (!r.feasible) ++prog.infeasible;
      if (r.status == "diverged") ++prog.diverged;
    }
    batch.clear();
    lastCommit = std::chrono::steady_clock::now();
  };
  for (;;) {
    bool allDone = false;
    {
      std::unique_lock lock(m);
      cv.wait_for(lock, std::chrono::milliseconds(100));
      for (auto& r : finished) batch.push_back(std::move(r));
      finished.clear();
      allDone = running == 0;
    }
    const double sinceCommit = std::chrono::duration<double>(std::chrono::steady_clock::now() - lastCommit).count();
    if (allDone || sinceCommit >= opt.batchSeconds) {
      try {
        commit();
      } catch (...) {
        halt = true;
        for (auto& t : threads) t.join();
        throw;
      }
    }
    report();
    if (allDone) break;
  }
  for (auto& t : threads) t.join();
  db.checkpoint();
  if (error) {
    store.setStatus(rec.id, "interrupted");
    std::rethrow_exception(error);
  }
  result.progress = prog;
  result.interrupted = prog.done < prog.total;
  result.complete = store.count(rec.id) == design.size();
  store.setStatus(rec.id, result.complete ? "complete" : result.interrupted ? "interrupted" : "partial");
  if (opt.storeSeries && !result.interrupted && opt.shard.count == 1)
    result.seriesStored = storeRequestedSeries(study, design, db, rec.id);
  return result;
}

}  // namespace rl::studies
