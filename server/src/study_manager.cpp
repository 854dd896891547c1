#include "robustlab/server/study_manager.hpp"

#include "robustlab/server/api_error.hpp"
#include "robustlab/studies/design.hpp"

#include <algorithm>
#include <iostream>
#include <thread>

namespace rl::server {

using nlohmann::json;

namespace {

int defaultJobs() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

}  // namespace

StudyManager::StudyManager(const lab::ScenarioLibrary& lib, db::Database& db, StudyLimits limits)
    : lib_(lib),
      db_(db),
      limits_(limits),
      pool_(std::max(1, limits.concurrent), static_cast<std::size_t>(std::max(0, limits.queued)), limits.niceness) {
  if (limits_.jobs <= 0) limits_.jobs = defaultJobs();
  // Studies a previous labd left running or queued: what they stored is kept,
  // sending them again resumes them.
  if (const int n = db::StudyStore(db_).markInterrupted())
    std::cerr << "labd: " << n << " study(ies) left running by a previous labd marked interrupted (send again to resume)\n";
}

StudyManager::~StudyManager() { shutdown(); }

json StudyManager::start(const json& spec, bool replace, int jobs) {
  studies::Study study = studies::parseStudy(spec, lib_);
  if (!study.hasDesign)
    throw studies::StudyError("study '" + study.id +
                              "' has no 'design' to run; a tuning file (only 'tune') is run with labctl tune");
  const lab::Scenario& scenario = lib_.get(study.scenario);
  const long long total = studies::Design(study, scenario).size();
  if (total > limits_.maxRuns)
    throw ApiError(400, "too_large",
                   "study '" + study.id + "' has " + std::to_string(total) + " runs; labd runs at most " +
                       std::to_string(limits_.maxRuns) + " in one study (run larger ones with labctl study run or submit)");
  if (jobs < 0) throw ApiError(400, "out_of_range", "jobs must be ≥ 1 (0: the default)");
  jobs = jobs == 0 ? limits_.jobs : std::min(jobs, limits_.jobs);

  auto live = std::make_shared<Live>();
  live->name = study.id;
  live->jobs = jobs;
  std::lock_guard lock(mutex_);
  if (stopping_) throw ApiError(503, "busy", "labd is stopping");
  for (const auto& [id, s] : live_)
    if (s->name == study.id)
      throw ApiError(409, "conflict",
                     "study '" + study.id + "' is already " + (s->status == "queued" ? "queued" : "running") + " (id " +
                         std::to_string(id) + "); cancel it first (POST /api/studies/" + std::to_string(id) +
                         "/cancel) or wait for its end");
  if (static_cast<int>(live_.size()) >= std::max(1, limits_.concurrent) + std::max(0, limits_.queued))
    throw ApiError(503, "busy",
                   std::to_string(live_.size()) + " studies are running or waiting (the limit); retry when one has ended");

  db::StudyStore store(db_);
  if (auto existing = store.find(study.id, "design"); existing && existing->hash != study.hash && !replace)
    throw ApiError(409, "conflict",
                   "a study '" + study.id + "' with another definition is stored (id " + std::to_string(existing->id) +
                       ", " + std::to_string(existing->done) + " runs); give the study another id, or send it with "
                       "?replace=true to discard the stored results");
  const auto rec = store.open(studies::studyRecord(study, total), replace);
  store.setStatus(rec.id, "queued");
  live->id = rec.id;
  live->progress.total = total;
  live->progress.done = rec.done;
  live->study = std::move(study);
  if (!pool_.submit([this, live] { execute(live); })) {
    store.setStatus(rec.id, "interrupted");
    throw ApiError(503, "busy", "the study queue is full; retry when a study has ended");
  }
  live_[rec.id] = live;
  std::lock_guard l(live->mutex);
  return frameOf(*live, "progress");
}

void StudyManager::execute(const std::shared_ptr<Live>& s) {
  {
    std::lock_guard l(s->mutex);
    s->status = s->stop.load() ? "interrupted" : "running";
  }
  if (!s->stop.load()) {
    try {
      db::StudyStore(db_).setStatus(s->id, "running");
      broadcast(*s, "progress", false);
      studies::RunnerOptions opt;
      opt.jobs = s->jobs;
      opt.stop = &s->stop;
      opt.onProgress = [&](const studies::Progress& p) {
        {
          std::lock_guard l(s->mutex);
          s->progress = p;
        }
        broadcast(*s, "progress", false);
      };
      const auto result = studies::runStudy(s->study, lib_, db_, opt);
      std::lock_guard l(s->mutex);
      s->progress = result.progress;
      s->status = result.complete ? "complete" : "interrupted";
    } catch (const std::exception& e) {
      std::cerr << "labd: study " << s->id << " '" << s->name << "' failed: " << e.what() << std::endl;
      try {
        db::StudyStore(db_).setStatus(s->id, "failed");
      } catch (const std::exception&) {
      }
      std::lock_guard l(s->mutex);
      s->status = "failed";
      s->error = e.what();
    }
  }
  if (s->status == "interrupted") {
    try {
      db::StudyStore(db_).setStatus(s->id, "interrupted");
    } catch (const std::exception&) {
    }
  }
  {
    // Off the live list first: a client subscribing from now on reads the database.
    std::lock_guard lock(mutex_);
    live_.erase(s->id);
  }
  broadcast(*s, "end", true);
}

json StudyManager::frameOf(const Live& s, const char* type) {
  const auto& p = s.progress;
  json f = {{"type", type},         {"study", s.id},          {"name", s.name},         {"status", s.status},
            {"done", p.done},       {"total", p.total},       {"ran", p.ranNow},        {"rate", p.rate},
            {"eta", p.eta},         {"elapsed", p.elapsed},   {"infeasible", p.infeasible}, {"diverged", p.diverged},
            {"jobs", s.jobs}};
  if (!s.error.empty()) f["error"] = s.error;
  return f;
}

void StudyManager::broadcast(Live& s, const char* type, bool finish) {
  std::vector<std::shared_ptr<Subscriber>> subs;
  std::shared_ptr<const std::string> frame;
  {
    std::lock_guard l(s.mutex);
    s.subs.erase(std::remove_if(s.subs.begin(), s.subs.end(), [](const auto& x) { return x->gone(); }), s.subs.end());
    if (s.subs.empty()) return;
    frame = std::make_shared<const std::string>(
        frameOf(s, type).dump(-1, ' ', false, json::error_handler_t::replace));
    subs = finish ? std::move(s.subs) : s.subs;
  }
  for (const auto& sub : subs) {
    // Each frame is the whole state: a client still writing older ones skips this one (never the end).
    if (finish || sub->pending.load() < limits_.subscriberFrames) sub->queue(frame);
    if (finish) sub->finish();
  }
}

std::optional<json> StudyManager::progress(long long id) {
  std::shared_ptr<Live> s;
  {
    std::lock_guard lock(mutex_);
    auto it = live_.find(id);
    if (it == live_.end()) return std::nullopt;
    s = it->second;
  }
  std::lock_guard l(s->mutex);
  return frameOf(*s, "progress");
}

std::vector<long long> StudyManager::liveIds() {
  std::lock_guard lock(mutex_);
  std::vector<long long> out;
  for (const auto& [id, s] : live_) out.push_back(id);
  return out;
}

bool StudyManager::cancel(long long id) {
  std::lock_guard lock(mutex_);
  auto it = live_.find(id);
  if (it == live_.end()) return false;
  it->second->stop.store(true);
  return true;
}

bool StudyManager::subscribe(long long id, std::shared_ptr<Subscriber> sub) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = live_.find(id); it != live_.end()) {
      auto& s = *it->second;
      std::lock_guard l(s.mutex);
      sub->queue(std::make_shared<const std::string>(
          frameOf(s, "progress").dump(-1, ' ', false, json::error_handler_t::replace)));
      s.subs.push_back(std::move(sub));
      return true;
    }
  }
  // Not live: its stored state, and the end of the stream.
  const auto rec = db::StudyStore(db_).get(id);
  if (!rec) return false;
  Live s;
  s.id = rec->id;
  s.name = rec->name;
  s.status = rec->status;
  s.progress.done = rec->done;
  s.progress.total = rec->total;
  s.jobs = 0;
  sub->queue(std::make_shared<const std::string>(frameOf(s, "end").dump(-1, ' ', false, json::error_handler_t::replace)));
  sub->finish();
  return true;
}

bool StudyManager::exists(long long id) {
  {
    std::lock_guard lock(mutex_);
    if (live_.count(id)) return true;
  }
  return db::StudyStore(db_).get(id).has_value();
}

void StudyManager::shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
    for (auto& [id, s] : live_) s->stop.store(true);
  }
  // Queued studies run through execute() with their stop flag set: marked interrupted at once.
  pool_.stop();
}

}  // namespace rl::server
