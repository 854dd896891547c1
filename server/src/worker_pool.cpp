#include "robustlab/server/worker_pool.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <iostream>

namespace rl::server {

WorkerPool::WorkerPool(int threads, std::size_t queueLimit, int niceness) : limit_(queueLimit) {
  for (int i = 0; i < std::max(1, threads); ++i) threads_.emplace_back([this, niceness] { loop(niceness); });
}

WorkerPool::~WorkerPool() { stop(); }

bool WorkerPool::submit(std::function<void()> task, bool force) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ || (!force && queue_.size() >= limit_)) return false;
    queue_.push_back(std::move(task));
  }
  cv_.notify_one();
  return true;
}

void WorkerPool::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
}

std::size_t WorkerPool::queued() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

void WorkerPool::loop(int niceness) {
  // Linux: the nice value is per thread (setpriority on the thread id).
  if (niceness > 0) {
    const auto tid = static_cast<id_t>(syscall(SYS_gettid));
    const int now = getpriority(PRIO_PROCESS, tid);
    setpriority(PRIO_PROCESS, tid, now + niceness);
  }
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;
      task = std::move(queue_.front());
      queue_.pop_front();
    }
    try {
      task();
    } catch (const std::exception& e) {
      std::cerr << "labd: a worker task failed: " << e.what() << std::endl;
    } catch (...) {
      std::cerr << "labd: a worker task failed" << std::endl;
    }
  }
}

}  // namespace rl::server
