// Sample storage for a run: one row per control step, a fixed set of channels,
// preallocated for the whole run so recording never allocates.
//
// Single producer (the run loop), many readers (server sessions, the database
// writer): rows below published() are complete and never change, so readers
// need no lock; published() is an acquire load of the producer's release.
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace rl::lab {

struct Channel {
  std::string name;   // "t", "q1", "qd1", "e1", "tau1", "s1", "q_true1", ...
  std::string unit;   // "s", "rad", "N·m", ...
  std::string group;  // "time", "q", "q_d", "e", "tau", "signal", "q_true", "dq", "dq_true", "dq_d"
  int joint = -1;     // 0-based joint index, -1 when not per joint
  std::string description;
};

class Recorder {
 public:
  Recorder(std::vector<Channel> channels, std::size_t capacityRows);

  const std::vector<Channel>& channels() const { return channels_; }
  std::size_t channelCount() const { return channels_.size(); }
  std::size_t capacity() const { return capacity_; }
  int channelIndex(const std::string& name) const;  // −1 if absent

  // Producer side. Returns a row to fill, or an empty span when full.
  std::span<double> beginRow() noexcept;
  void commitRow() noexcept;

  // Reader side.
  std::size_t published() const noexcept { return published_.load(std::memory_order_acquire); }
  std::span<const double> row(std::size_t i) const noexcept {
    return {data_.get() + i * channels_.size(), channels_.size()};
  }
  double at(std::size_t rowIndex, std::size_t channel) const noexcept {
    return data_[rowIndex * channels_.size() + channel];
  }
  // Copies one channel over rows [0, published()).
  std::vector<double> column(std::size_t channel) const;

 private:
  std::vector<Channel> channels_;
  std::size_t capacity_;
  // Rows are written whole before they are published, so the storage is not
  // zero-filled: a large one is mapped in 2 MiB pages where the system allows
  // (few page faults, no pass over memory before the run starts).
  struct Free {
    void operator()(double* p) const noexcept;
  };
  std::unique_ptr<double[], Free> data_;
  std::size_t writing_ = 0;
  std::atomic<std::size_t> published_{0};
};

}  // namespace rl::lab
