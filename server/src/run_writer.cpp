// The database writer of the run manager: final stores, incremental flushes of
// running runs, checkpoints, and the retry of a store that failed.
#include "robustlab/server/run_manager.hpp"

#include <chrono>
#include <iostream>

namespace rl::server {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// The writer thread does every write of the runs' data, in order: final
// stores first, then the incremental flushes of running runs (about every
// second), then checkpoints when idle. One thread because SQLite has one
// writer at a time anyway; none of this runs on a run or an I/O thread.
void RunManager::writerLoop() {
  auto nextFlush = Clock::now() + limits_.flushInterval;
  auto nextTruncate = Clock::now() + limits_.truncateInterval;
  bool checkpointDue = false;
  for (;;) {
    std::shared_ptr<LiveRun> r;
    {
      std::unique_lock lock(writeMutex_);
      writeCv_.wait_until(lock, std::min(nextFlush, nextTruncate), [&] { return writerStop_ || !toStore_.empty(); });
      if (!toStore_.empty()) {
        r = toStore_.front();
        toStore_.pop_front();
      } else if (writerStop_) {
        lock.unlock();
        db_.checkpoint(true);
        return;
      }
    }
    if (r) {
      store(*r);
      checkpointDue = true;
      continue;
    }
    const auto now = Clock::now();
    if (now >= nextFlush) {
      flushRunning();
      nextFlush = now + limits_.flushInterval;
    }
    if (checkpointDue) {
      // Passive: copies the WAL into the file without blocking readers.
      db_.checkpoint(false);
      checkpointDue = false;
    }
    if (now >= nextTruncate) {
      db_.checkpoint(true);  // empties the WAL file so that it cannot grow without end
      nextTruncate = now + limits_.truncateInterval;
    }
  }
}

void RunManager::store(LiveRun& r) {
  try {
    if (r.deleteRequested()) {
      db_.deleteRun(r.meta.id);
    } else {
      db_.storeRun(r.final_, r.recorder(), static_cast<std::size_t>(r.final_.rows), r.flushed_);
      r.flushed_ = static_cast<std::size_t>(r.final_.rows);
    }
    // Deleted while being stored.
    if (r.deleteRequested()) db_.deleteRun(r.meta.id);
    r.storeFailed_.store(false, std::memory_order_release);
    r.stored_.store(true, std::memory_order_release);
    r.storeAttempts_.fetch_add(1, std::memory_order_acq_rel);
  } catch (const std::exception& e) {
    std::cerr << "labd: storing run " << r.meta.id << " failed: " << e.what()
              << " (its samples are kept in memory)" << std::endl;
    {
      std::lock_guard lock(r.storeMutex_);
      r.storeError_ = e.what();
    }
    r.storeFailed_.store(true, std::memory_order_release);
    r.storeAttempts_.fetch_add(1, std::memory_order_acq_rel);
  }
}

void RunManager::flushRunning() {
  for (auto& r : live()) {
    if (r->ended() || r->deleteRequested() || !r->run) continue;
    const std::size_t rows = r->recorder().published();
    if (rows <= r->flushed_) continue;
    try {
      const db::RunRecord progress = r->snapshot(true);
      db_.flushRun(progress, r->recorder(), r->flushed_, rows);
      r->flushed_ = rows;
    } catch (const std::exception& e) {
      const auto now = Clock::now();
      if (now - r->flushErrorLogged_ > std::chrono::seconds(10)) {
        std::cerr << "labd: flushing run " << r->meta.id << " failed: " << e.what()
                  << " (the run goes on in memory)" << std::endl;
        r->flushErrorLogged_ = now;
      }
    }
  }
}

std::optional<std::string> RunManager::storageProblem() {
  if (auto p = db_.fileProblem()) return p;
  if (const auto free = db_.freeBytes(); free && *free < limits_.minFreeDisk)
    return "the disk of the database has " + std::to_string(*free >> 20) + " MiB free, below the " +
           std::to_string(limits_.minFreeDisk >> 20) + " MiB labd keeps for storing runs; free some space";
  return std::nullopt;
}

bool RunManager::retryStore(long long id) {
  auto r = find(id);
  if (!r || !r->storeFailed()) return false;
  {
    std::lock_guard lock(writeMutex_);
    toStore_.push_back(r);
  }
  writeCv_.notify_one();
  return true;
}

}  // namespace rl::server
