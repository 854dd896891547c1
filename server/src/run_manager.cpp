#include "robustlab/server/run_manager.hpp"

#include "robustlab/lab/metrics.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/server/api_error.hpp"
#include "robustlab/server/frames.hpp"

#include <chrono>

namespace rl::server {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

RunManager::RunManager(db::Database& db, Limits limits) : db_(db), limits_(limits), memory_(limits.memoryBudget) {
  writer_ = std::thread([this] { writerLoop(); });
  streamer_ = std::thread([this] { streamerLoop(); });
}

RunManager::~RunManager() { shutdown(); }

std::shared_ptr<LiveRun> RunManager::start(lab::Experiment experiment, db::RunRecord meta, RunHooks hooks) {
  if (stopping_) throw ApiError(503, "conflict", "labd is shutting down; no new runs are accepted");
  // A run that could not be stored is not started.
  if (auto problem = storageProblem()) throw ApiError(503, "storage_error", *problem);
  // The cap is taken atomically: concurrent starts cannot pass it.
  int active = active_.load();
  do {
    if (active >= limits_.maxActiveRuns)
      throw ApiError(409, "conflict",
                     "too many runs at once: " + std::to_string(limits_.maxActiveRuns) +
                         " are running; stop one or wait (allowed: at most " + std::to_string(limits_.maxActiveRuns) + ")");
  } while (!active_.compare_exchange_weak(active, active + 1));
  struct Slot {
    std::atomic<int>& n;
    bool keep = false;
    ~Slot() {
      if (!keep) n.fetch_sub(1);
    }
  } slot{active_};
  const auto channels = lab::channelLayout(experiment);
  const double Ts = experiment.plant->controlPeriod();
  const double rows = std::round(experiment.duration / Ts) + 1;
  const double bytes = rows * static_cast<double>(channels.size()) * sizeof(double);
  if (bytes > static_cast<double>(limits_.maxRunBytes)) {
    const double maxDuration = static_cast<double>(limits_.maxRunBytes) / (static_cast<double>(channels.size()) * 8.0) * Ts;
    throw ApiError(400, "too_large",
                   "a run of " + lab::formatNumber(experiment.duration) + " s at Ts = " + lab::formatNumber(Ts) +
                       " s would record " + std::to_string(static_cast<long long>(bytes / (1 << 20))) +
                       " MiB; allowed: duration ≤ " + std::to_string(static_cast<long long>(maxDuration)) + " s");
  }
  // What the run will hold at its end comes out of the memory budget now, so
  // that memory cannot be oversubscribed by runs that grow later.
  if (!memory_.tryReserve(static_cast<std::size_t>(bytes))) {
    const std::size_t freeBytes = memory_.limit() - std::min(memory_.limit(), memory_.used());
    const double maxDuration = static_cast<double>(freeBytes) / (static_cast<double>(channels.size()) * 8.0) * Ts;
    throw ApiError(503, "busy",
                   "labd's memory for samples is in use: this run needs " +
                       std::to_string(static_cast<long long>(bytes / (1 << 20))) + " MiB, " +
                       std::to_string(freeBytes >> 20) + " of " + std::to_string(memory_.limit() >> 20) +
                       " MiB are free; retry when a run has ended, or ask for at most " +
                       std::to_string(static_cast<long long>(std::max(0.0, maxDuration))) + " s");
  }
  Reservation reservation(&memory_, static_cast<std::size_t>(bytes));

  auto r = std::make_shared<LiveRun>();
  for (const auto& p : experiment.controller->info().params) r->paramNames.push_back(p.name);
  meta.status = "running";
  meta.Ts = Ts;
  meta.duration = experiment.duration;
  meta.seed = experiment.seed;
  meta.controller = experiment.controllerId;
  meta.variant = experiment.variant;
  meta.createdAt = db::isoNow();
  meta.channels = channelsJson(channels);
  meta.joints = experiment.scenario ? json(experiment.scenario->jointNames) : json(experiment.plant->jointNames());
  meta.conditions = lab::conditionsJson(experiment.controller->conditions());
  meta.params = experiment.controller->params();
  if (!hooks.plant) {
    r->run = std::make_unique<lab::Run>(std::move(experiment));
    meta.id = db_.createRun(meta);
  } else {
    // The borrowed plant is leased under the run's id, so the row comes first.
    meta.id = db_.createRun(meta);
    try {
      auto borrowed = std::make_unique<BorrowedPlant>(hooks.plant(meta.id), static_cast<bool>(hooks.prepare));
      r->borrowed_ = borrowed.get();
      experiment.plant = std::move(borrowed);
      r->run = std::make_unique<lab::Run>(std::move(experiment));
    } catch (...) {
      db_.deleteRun(meta.id);
      throw;
    }
  }
  r->onClients_ = std::move(hooks.clients);
  hooks.plant = nullptr;
  r->hooks_ = std::move(hooks);
  r->meta = std::move(meta);
  r->memory_ = std::move(reservation);
  slot.keep = true;
  {
    std::lock_guard lock(mutex_);
    runs_[r->meta.id] = r;
  }
  r->thread_ = std::thread([this, r] { runThread(r); });
  return r;
}

void RunManager::runThread(std::shared_ptr<LiveRun> r) {
  lab::Run& run = *r->run;
  // The run's own first phase (the arm moves to its start position).
  if (r->hooks_.prepare) {
    r->hooks_.prepare([&run] { return run.stopRequested(); }, [&r](const char* p) { r->phase_.store(p); });
    r->phase_.store("");
  }
  run.reserveAhead();
  if (r->meta.mode == "fast") {
    long long k = 0;
    while (run.step())
      if (++k % 1024 == 0) {
        run.reserveAhead();
        if (k % 4096 == 0) std::this_thread::yield();
      }
  } else {
    // Realtime: every step whose time has come on the wall clock × speed, then
    // sleep until the next one is due (at least 1 ms between wake-ups). A stop
    // wakes the sleep at once, however slow the speed.
    const double Ts = r->meta.Ts, speed = r->meta.speed;
    const auto t0 = Clock::now();
    long long k = 0;
    bool alive = true;
    auto wake = t0;
    while (alive) {
      const double simDue = std::chrono::duration<double>(Clock::now() - t0).count() * speed;
      while (alive && static_cast<double>(k) * Ts <= simDue) {
        alive = run.step();
        if ((++k & 1023) == 0) run.reserveAhead();  // a long batch (high speed, a late wake-up)
      }
      if (!alive) break;
      run.reserveAhead();
      // Due time in seconds of wall clock, capped so that the conversion cannot overflow.
      const double dueSeconds = std::min(static_cast<double>(k) * Ts / speed, 1e9);
      const auto due = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dueSeconds));
      wake = std::max(due, wake + std::chrono::milliseconds(1));
      std::unique_lock lock(r->wakeMutex_);
      if (r->wakeCv_.wait_until(lock, wake, [&] { return r->wake_; })) {
        lock.unlock();
        alive = run.step();  // sees the stop request and ends the run
        if (alive) {
          std::lock_guard again(r->wakeMutex_);
          r->wake_ = false;
        }
      }
    }
  }
  // The hardware's last events (open episodes), its verdict; then give the
  // borrowed plant (the arm) back as soon as the loop has ended.
  RunConclusion conclusion;
  if (r->hooks_.finish) r->hooks_.finish();
  run.drainPlantEvents();
  if (r->hooks_.conclude) conclusion = r->hooks_.conclude();
  if (r->borrowed_) r->borrowed_->release();
  finalize(*r, conclusion);
  active_.fetch_sub(1);
  {
    std::lock_guard lock(writeMutex_);
    toStore_.push_back(r);
  }
  writeCv_.notify_one();
}

void RunManager::finalize(LiveRun& r, const RunConclusion& c) {
  const lab::Run& run = *r.run;
  const auto metrics = lab::runMetrics(run);
  const json doc = lab::runJson(run, metrics);
  db::RunRecord f = r.meta;
  f.status = lab::toString(run.status());
  f.endedAt = db::isoNow();
  f.tEnd = run.end().t;
  f.steps = run.end().steps;
  f.cause = run.end().cause;
  f.rows = static_cast<long long>(run.recorder().published());
  f.events = doc.at("events");
  f.metrics = storedMetrics(doc);
  f.hardware = c.hardware;
  // What the loop cannot know: a degraded hardware run, an emergency stop and who pressed it.
  const std::string by = r.estoppedBy();
  if (!by.empty() || c.status == "estopped") {
    f.status = lab::toString(lab::RunStatus::estopped);
    f.cause = "emergency stop by " + (by.empty() ? std::string("an unknown client") : by) + ": torque off";
    for (auto& e : f.events)
      if (e.value("type", "") == "emergency_stop") e["by"] = by.empty() ? json(nullptr) : json(by);
  } else if (!c.status.empty() && f.status == "completed") {
    f.status = c.status;
    f.cause = c.cause;
  }
  r.final_ = std::move(f);
  r.ended_.store(true, std::memory_order_release);
}

std::shared_ptr<LiveRun> RunManager::find(long long id) {
  std::lock_guard lock(mutex_);
  auto it = runs_.find(id);
  return it == runs_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<LiveRun>> RunManager::live() {
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<LiveRun>> out;
  for (auto& [id, r] : runs_) out.push_back(r);
  return out;
}

int RunManager::activeCount() { return active_.load(); }

bool RunManager::requestStop(long long id) {
  auto r = find(id);
  if (!r) return false;
  r->stop();
  return true;
}

bool RunManager::emergencyStopped(long long id, const std::string& who) {
  auto r = find(id);
  if (!r || r->ended()) return false;
  {
    std::lock_guard lock(r->estopMutex_);
    r->estopBy_ = who.empty() ? "an unknown client" : who;
  }
  r->stop();
  return true;
}

bool RunManager::remove(long long id) {
  {
    std::lock_guard lock(seriesMutex_);
    series_.erase(id);
  }
  if (auto r = find(id)) {
    r->deleteRequested_.store(true, std::memory_order_release);
    r->stop();
    // Ended and already stored: the writer will not see it again.
    if (r->stored()) db_.deleteRun(id);
    return true;
  }
  return db_.deleteRun(id);
}

void RunManager::shutdown() {
  if (stopping_.exchange(true)) return;
  std::vector<std::shared_ptr<LiveRun>> runs = live();
  for (auto& r : runs) r->stop();
  for (auto& r : runs) r->join();
  {
    std::lock_guard lock(writeMutex_);
    writerStop_ = true;
  }
  writeCv_.notify_one();
  if (writer_.joinable()) writer_.join();
  // Let the streamer send the final status frames, then stop it.
  const auto deadline = Clock::now() + std::chrono::seconds(2);
  while (Clock::now() < deadline) {
    bool streaming = false;
    for (auto& r : runs) {
      std::lock_guard subs(r->subsMutex_);
      streaming = streaming || r->streaming_.load() > 0 || !r->newSubs_.empty();
    }
    if (!streaming) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  streamerStop_.store(true);
  if (streamer_.joinable()) streamer_.join();
}

}  // namespace rl::server
