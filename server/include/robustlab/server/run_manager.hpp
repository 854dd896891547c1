// The run manager: runs several experiments at once, each on its own thread,
// stores them when they end, and streams them to WebSocket subscribers.
//
// Threads and who waits on whom:
//   run thread (one per run) — steps the loop; realtime runs sleep to wall
//     clock × speed, fast runs step freely. It never waits on a client or on
//     the database: subscribers read its recorder lock-free and the store is
//     handed to the writer thread when the run has ended.
//   writer thread — stores ended runs (one transaction each).
//   streamer thread — 60 times a second, turns the rows published since the
//     previous tick into one serialized frame shared by every subscriber that
//     is up to date (shared_ptr<const std::string>). Each subscriber has a
//     bounded queue; one whose queue is full is skipped and later gets one
//     decimated frame ("decimated": true) covering what it missed, so a slow
//     client never stalls the run or the other clients. A late joiner gets
//     the backlog in chunks.
#pragma once

#include "robustlab/db/database.hpp"
#include "robustlab/lab/run.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace rl::server {

// A WebSocket client of a run stream (implemented by the WebSocket session).
class Subscriber {
 public:
  virtual ~Subscriber() = default;
  // Queues a frame for writing; thread-safe, never blocks.
  virtual void send(std::shared_ptr<const std::string> frame) = 0;
  // Closes the socket once the queued frames are written.
  virtual void finish() = 0;
  virtual bool gone() const = 0;

  // The streamer's side: counts the frame as pending, then send()s it.
  void queue(std::shared_ptr<const std::string> frame) {
    pending.fetch_add(1);
    pendingBytes.fetch_add(frame->size());
    send(std::move(frame));
  }
  // The session's side: a frame of `bytes` was written (or dropped).
  void written(std::size_t bytes) {
    pending.fetch_sub(1);
    pendingBytes.fetch_sub(bytes);
  }
  // The session's side: `bytes` took `took` to write — the client's pace.
  // The pace is bytes over time, both decayed alike (not an average of per-write rates: a write
  // that fits the kernel's free space completes at once, and averaging its huge rate made a
  // 30 KB/s reader look fast — it then lagged by many seconds with no decimation).
  // Called on the session's strand only.
  void measured(std::size_t bytes, std::chrono::steady_clock::duration took) {
    bytesDecayed_ = 0.8 * bytesDecayed_ + static_cast<double>(bytes);
    secondsDecayed_ = 0.8 * secondsDecayed_ + std::max(1e-6, std::chrono::duration<double>(took).count());
    rate_.store(bytesDecayed_ / secondsDecayed_);
  }
  // The measured pace in bytes per second (0 until a frame was written).
  double bytesPerSecond() const { return rate_.load(); }

  // Frames and bytes handed over and not yet written; the streamer keeps them bounded.
  std::atomic<int> pending{0};
  std::atomic<std::size_t> pendingBytes{0};

 private:
  std::atomic<double> rate_{0};
  double bytesDecayed_ = 0, secondsDecayed_ = 0;
};

// The streamer's view of one subscriber.
struct StreamCursor {
  std::shared_ptr<Subscriber> sub;
  std::size_t row = 0;    // next sample row to send
  std::size_t event = 0;  // next event to send
  bool headerSent = false;
  bool lagging = false;   // its queue was full at a tick
};

// A plant a run borrows (the hardware lease): forwards to it until release(),
// which destroys it — giving the arm back — and keeps the last readings so the
// ended run can still be inspected (metrics, JSON). Released by the run
// thread once the loop has ended, so nothing steps it concurrently.
class BorrowedPlant final : public sim::Plant {
 public:
  // deferReset: reset() does not reach the plant (the run's prepare hook
  // brings the arm to its start position itself, on the run thread).
  explicit BorrowedPlant(std::unique_ptr<sim::Plant> plant, bool deferReset = false);
  void release();
  sim::Plant* inner() { return plant_.get(); }

  int dof() const override { return dof_; }
  std::vector<std::string> jointNames() const override { return names_; }
  double controlPeriod() const override { return Ts_; }
  void reset(sim::CVecRef q0, sim::CVecRef qd0) override;
  sim::PlantStepResult step(sim::CVecRef tau) noexcept override;
  double time() const override { return plant_ ? plant_->time() : t_; }
  const sim::Vec& q() const override { return plant_ ? plant_->q() : q_; }
  const sim::Vec& qd() const override { return plant_ ? plant_->qd() : qd_; }
  const sim::Vec& appliedTorque() const override { return plant_ ? plant_->appliedTorque() : tau_; }
  const sim::Vec& torqueLimit() const override { return limit_; }
  const sim::Vec& contactForce() const override { return plant_ ? plant_->contactForce() : force_; }
  bool measuresItself() const override { return measures_; }
  std::size_t pollEvents(std::span<sim::PlantEvent> out) noexcept override {
    return plant_ ? plant_->pollEvents(out) : 0;
  }

 private:
  std::unique_ptr<sim::Plant> plant_;
  bool deferReset_ = false;
  int dof_;
  std::vector<std::string> names_;
  double Ts_, t_ = 0;
  bool measures_;
  sim::Vec q_, qd_, tau_, limit_, force_;
};

// What a hardware run says when its loop has ended: a status that replaces
// the loop's ("degraded", "estopped") with its cause, and the record's
// "hardware" block (saturation per joint, overruns).
struct RunConclusion {
  std::string status, cause;
  nlohmann::json hardware;  // null for none
};

// What a run needs beyond the simulation (the hardware path).
struct RunHooks {
  // Called with the run's id before the loop is built; returns the plant that
  // replaces the experiment's (the hardware lease). May throw (ApiError,
  // HardwareBusy…); the run is then not created.
  std::function<std::unique_ptr<sim::Plant>(long long id)> plant;
  // Called on the run thread before the first step: the run's own first
  // phase (the move to the start position). `cancelled()` is true once a stop
  // was requested; `phase(text)` shows what it does ("moving_to_start") in the
  // run's status. A failure makes the plant's first step fault (the run then
  // ends failed with that cause).
  std::function<void(const std::function<bool()>& cancelled, const std::function<void(const char*)>& phase)> prepare;
  // Called on the run thread once the loop has ended, before the plant is
  // released: closes what is open (saturation episodes), so the run collects
  // the plant's last events.
  std::function<void()> finish;
  // Then: the run's final word (see RunConclusion).
  std::function<RunConclusion()> conclude;
  // The run's WebSocket clients while it runs: false when the last one has
  // gone, true when one is attached again. Called from the streamer thread.
  std::function<void(bool connected)> clients;
};

// Bytes of samples held in memory — live runs (what they will hold at their
// end), replays and stored runs being read — and the budget they may not pass.
class MemoryBudget {
 public:
  explicit MemoryBudget(std::size_t limit) : limit_(limit) {}
  // Takes `bytes` unless that would pass the limit.
  bool tryReserve(std::size_t bytes);
  void release(std::size_t bytes) { used_.fetch_sub(bytes); }
  std::size_t used() const { return used_.load(); }
  std::size_t limit() const { return limit_; }

 private:
  std::size_t limit_;
  std::atomic<std::size_t> used_{0};
};

// A share of the budget, given back when destroyed.
class Reservation {
 public:
  Reservation() = default;
  Reservation(MemoryBudget* budget, std::size_t bytes) : budget_(budget), bytes_(bytes) {}
  Reservation(Reservation&& o) noexcept : budget_(std::exchange(o.budget_, nullptr)), bytes_(o.bytes_) {}
  Reservation& operator=(Reservation&& o) noexcept {
    if (this != &o) {
      reset();
      budget_ = std::exchange(o.budget_, nullptr);
      bytes_ = o.bytes_;
    }
    return *this;
  }
  ~Reservation() { reset(); }
  void reset() {
    if (budget_) budget_->release(bytes_);
    budget_ = nullptr;
  }

 private:
  MemoryBudget* budget_ = nullptr;
  std::size_t bytes_ = 0;
};

// A run in memory: running, or ended and not yet stored, or a stored run being
// replayed to a WebSocket client.
class LiveRun {
 public:
  db::RunRecord meta;                            // fixed at start (id, names, mode, params, channels…)
  std::unique_ptr<lab::Run> run;                 // live runs
  std::shared_ptr<const lab::Recorder> storedSeries;  // replays (shared with other readers)
  std::vector<std::string> paramNames;           // the controller's parameter names by index

  const lab::Recorder& recorder() const { return run ? run->recorder() : *storedSeries; }
  std::size_t eventCount() const { return run ? run->eventCount() : meta.events.size(); }
  nlohmann::json eventJson(std::size_t i) const;
  double eventTime(std::size_t i) const;

  // Set by the run thread once the run has ended and its metrics are known;
  // `final` is complete when ended() is true.
  bool ended() const { return ended_.load(std::memory_order_acquire); }
  // The end as the run reached it — or, when storing it failed, status
  // "failed" with the cause (the samples stay in memory, see storeFailed()).
  db::RunRecord final() const;
  bool stored() const { return stored_.load(std::memory_order_acquire); }
  // Storing the ended run failed (disk full, database gone): it stays in
  // memory for download and for a retry (RunManager::retryStore).
  bool storeFailed() const { return storeFailed_.load(std::memory_order_acquire); }
  // Store attempts that have finished (succeeded or failed): a retry's outcome is known once it grows.
  int storeAttempts() const { return storeAttempts_.load(std::memory_order_acquire); }
  // Stored, or its storing failed: the outcome the clients are told.
  bool settled() const { return stored() || storeFailed(); }
  bool deleteRequested() const { return deleteRequested_.load(std::memory_order_acquire); }

  // A snapshot in the stored form (status, time reached, events so far…).
  db::RunRecord snapshot(bool details) const;
  // What a running run is doing before its loop ("moving_to_start"), or "".
  const char* phase() const { return phase_.load(); }
  // Who pressed the emergency stop of this run ("" when nobody did).
  std::string estoppedBy() const;
  // The gains now: the starting ones with the events applied.
  nlohmann::json currentParams() const;

  // Asks the loop to stop and wakes its pacing wait (any thread).
  void stop();

 private:
  friend class RunManager;
  std::mutex wakeMutex_;
  std::condition_variable wakeCv_;
  bool wake_ = false;
  Reservation memory_;   // the run's samples, from the memory budget
  db::RunRecord final_;
  std::atomic<bool> ended_{false}, stored_{false}, deleteRequested_{false}, storeFailed_{false};
  std::atomic<int> storeAttempts_{0};
  mutable std::mutex storeMutex_;  // storeError_
  std::string storeError_;
  // Writer-owned: rows flushed to the database so far (incremental flushing).
  std::size_t flushed_ = 0;
  std::chrono::steady_clock::time_point flushErrorLogged_{};
  BorrowedPlant* borrowed_ = nullptr;  // owned by run->experiment(); released when the loop ends
  std::function<void(bool)> onClients_;
  RunHooks hooks_;  // prepare, finish, conclude (run thread)
  std::atomic<const char*> phase_{""};
  mutable std::mutex estopMutex_;
  std::string estopBy_;
  std::mutex threadMutex_;  // joins from the streamer and from shutdown()
  std::thread thread_;
  void join();

  // New subscribers, handed to the streamer.
  std::mutex subsMutex_;
  std::vector<StreamCursor> newSubs_;
  std::atomic<std::size_t> streaming_{0};  // subscribers the streamer holds

  // Streamer-owned.
  std::vector<StreamCursor> cursors_;
  bool hadClients_ = false;
  std::size_t sharedFrom_ = 0;
  std::vector<std::shared_ptr<const std::string>> eventFrames_;
  std::shared_ptr<const std::string> statusFrame_, metricsFrame_;
};

struct Limits {
  int maxActiveRuns = 16;
  std::size_t maxRunBytes = std::size_t{512} << 20;  // samples of one run
  // Samples held in memory at once: live runs (at their full duration), replays
  // and stored runs being read. Past it, new runs and replays get 503 busy.
  std::size_t memoryBudget = std::size_t{1} << 30;
  int queueFrames = 32;                               // per subscriber
  // A subscriber lags when what it has been handed and not yet written would
  // take it more than maxLagSeconds at its measured pace (and is at least
  // queueBytes), or — before its pace is known — passes unmeasuredQueueBytes.
  std::size_t queueBytes = 64 * 1024;
  std::size_t unmeasuredQueueBytes = 4 << 20;
  double maxLagSeconds = 0.5;
  std::size_t frameRows = 2048;                       // rows per full-resolution frame
  std::size_t decimatedRows = 256;                    // rows per decimated frame
  double framesPerSecond = 60;
  // A running run's samples are written to the database this often, so a
  // crash or kill -9 loses at most about this much of it.
  std::chrono::milliseconds flushInterval{1000};
  // New runs are refused while the database's disk has less free than this.
  unsigned long long minFreeDisk = 256ull << 20;
  // The WAL is emptied (checkpoint TRUNCATE) this often when nothing is stored.
  std::chrono::milliseconds truncateInterval{30000};
};

class RunManager {
 public:
  RunManager(db::Database& db, Limits limits = {});
  ~RunManager();

  // Starts a built experiment. `meta` gives mode, speed and the names; fills id,
  // times, channels. Throws ApiError (too many runs, too large) or DbError.
  std::shared_ptr<LiveRun> start(lab::Experiment experiment, db::RunRecord meta, RunHooks hooks = {});

  std::shared_ptr<LiveRun> find(long long id);
  std::vector<std::shared_ptr<LiveRun>> live();
  int activeCount();

  // Stop / delete (a running run is stopped first; deletion happens once stored).
  bool requestStop(long long id);
  // The run on the arm was emergency-stopped by `who`: it ends "estopped".
  bool emergencyStopped(long long id, const std::string& who);
  bool remove(long long id);

  // Subscribes to a live run, or replays a stored one. False if there is no such
  // run; throws ApiError 503 past the memory budget, DbError on a damaged database.
  bool subscribe(long long id, std::shared_ptr<Subscriber> sub);

  // A stored run's samples, loaded once and shared by every reader while any
  // holds them; nullptr if there is no such run. Throws ApiError 503 when the
  // memory budget does not allow loading it.
  std::shared_ptr<const lab::Recorder> storedSeries(long long id);

  const MemoryBudget& memory() const { return memory_; }

  // Why runs could not be stored now (the database file deleted or replaced,
  // the disk nearly full), or nullopt.
  std::optional<std::string> storageProblem();

  // Queues a run whose storing failed for storing again; false if there is no
  // such run in memory or it is not in that state.
  bool retryStore(long long id);

  // Stops every run, stores them, flushes the streams and joins the threads.
  void shutdown();

  const Limits& limits() const { return limits_; }
  db::Database& database() { return db_; }

 private:
  void runThread(std::shared_ptr<LiveRun> r);
  void finalize(LiveRun& r, const RunConclusion& c);
  void writerLoop();
  void store(LiveRun& r);
  void flushRunning();
  void streamerLoop();
  void streamTick(LiveRun& r, bool progressTick);
  void sendHeader(LiveRun& r, StreamCursor& c);

  db::Database& db_;
  Limits limits_;
  MemoryBudget memory_;
  std::atomic<int> active_{0};  // runs whose loop has not ended (the cap is taken atomically)
  std::mutex seriesMutex_;      // series_, loading_
  std::map<long long, std::weak_ptr<const lab::Recorder>> series_;
  std::map<long long, std::shared_future<std::shared_ptr<const lab::Recorder>>> loading_;
  std::mutex mutex_;  // runs_, replays_
  std::map<long long, std::shared_ptr<LiveRun>> runs_;
  std::vector<std::shared_ptr<LiveRun>> replays_;

  std::mutex writeMutex_;
  std::condition_variable writeCv_;
  std::deque<std::shared_ptr<LiveRun>> toStore_;
  bool writerStop_ = false;

  std::atomic<bool> streamerStop_{false};
  std::atomic<bool> stopping_{false};
  std::thread writer_, streamer_;
};

// Summary JSON of a run (docs/api.md RunSummary) and its detailed form.
nlohmann::json summaryJson(const db::RunRecord& r);
nlohmann::json detailJson(const db::RunRecord& r);
// The metrics a run's record stores, from lab::runJson: one entry per joint,
// then (task-space runs) one per axis; each entry names its "space".
nlohmann::json storedMetrics(const nlohmann::json& runDoc);

}  // namespace rl::server
