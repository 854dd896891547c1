// The worker pool of labd: the threads that do the blocking work of requests
// (database reads, exports, reports, series loads, static files) so that the
// I/O threads only parse and write. A bounded queue: when it is full, submit()
// refuses and the transport answers 503 at once instead of queueing without
// end. Workers run at a lower scheduling priority than the I/O, streamer and
// run threads, so heavy requests cannot starve live streams.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace rl::server {

class WorkerPool {
 public:
  // `niceness`: added to the workers' nice value (Linux, per thread); 0 keeps it.
  WorkerPool(int threads, std::size_t queueLimit, int niceness = 5);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Queues a task; false when the queue is full or the pool is stopping.
  // `force` queues it even when full: the continuation of work already
  // admitted (the next piece of a streamed answer), bounded by the streams.
  // Tasks should not throw (an escaping exception is logged and dropped).
  bool submit(std::function<void()> task, bool force = false);
  // Finishes the queued tasks and joins the threads; later submits are refused.
  void stop();

  std::size_t queued() const;
  std::size_t queueLimit() const { return limit_; }
  int threads() const { return static_cast<int>(threads_.size()); }

 private:
  void loop(int niceness);

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  std::size_t limit_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace rl::server
