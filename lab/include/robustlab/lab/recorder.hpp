// Sample storage for a run: one row per control step, a fixed set of channels.
//
// Memory grows in chunks of whole rows as the run advances (nothing is
// allocated or zero-filled for the part of the duration not reached yet), so
// a long run costs only what it has recorded. The chunk table is sized once
// for the capacity; reserveAhead() allocates the chunks of the next rows ahead
// of the producer, outside the control step, so that recording itself never
// allocates: beginRow() only hands out rows whose chunk is in place.
//
// Single producer (the run loop), many readers (server sessions, the database
// writer): rows below published() are complete and never change, so readers
// need no lock; published() is an acquire load of the producer's release, and
// a chunk is in place before any of its rows is published.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace rl::lab {

// How the run computes a channel from the row index or from another channel of
// the recording, when it does (declared with the layout, where the channel is
// computed): the database may then store the rule instead of the values, for
// the rows where it holds bit for bit (db/series.hpp checks every row).
struct Derivation {
  enum class Kind : std::uint8_t {
    none,
    row_times,  // c[k] = k · a (the run's time t = k·Ts)
    filtered_difference,  // c[k] = a · c[k−1] + b · (of[k] − of[k−1]) (the velocity estimate from q)
    sensor,  // c[k] = of[k] + a·(2u − 1), quantised to b: the measured q from the true one (sim::Sensor)
  };
  Kind kind = Kind::none;
  int of = -1;  // filtered_difference: the channel differenced; sensor: the true position
  double a = 0, b = 0;
  // sensor: u is the 53-bit uniform of draw `lane` of the `draws` a row of std::mt19937_64(seed).
  std::uint64_t seed = 0;
  int draws = 0, lane = 0;
};

struct Channel {
  std::string name;   // "t", "q1", "qd1", "e1", "tau1", "s1", "q_true1", ...
  std::string unit;   // "s", "rad", "N·m", ...
  std::string group;  // "time", "q", "q_d", "e", "tau", "signal", "q_true", "dq", "dq_true", "dq_d"
  int joint = -1;     // 0-based joint index, -1 when not per joint
  std::string description;
  Derivation derivation{};
};

class Recorder {
 public:
  // `chunkRows` 0: a power of two near 512 KiB of samples per chunk.
  Recorder(std::vector<Channel> channels, std::size_t capacityRows, std::size_t chunkRows = 0);

  const std::vector<Channel>& channels() const { return channels_; }
  std::size_t channelCount() const { return channels_.size(); }
  std::size_t capacity() const { return capacity_; }
  int channelIndex(const std::string& name) const;  // −1 if absent

  // Producer side. Returns a row to fill, or an empty span when full or when its
  // chunk was not reserved (reserveAhead() not called in time, or no memory).
  // Never allocates.
  std::span<double> beginRow() noexcept;
  void commitRow() noexcept;
  // Rows reserveAhead() makes room for by default; a producer calls it at least
  // every kAheadRows / 2 rows (outside the real-time step).
  static constexpr std::size_t kAheadRows = 2048;
  // Allocates the chunks holding the next `rows` rows (fewer at the capacity);
  // false if memory could not be had.
  bool reserveAhead(std::size_t rows = kAheadRows) noexcept;

  // Reader side.
  std::size_t published() const noexcept { return published_.load(std::memory_order_acquire); }
  std::span<const double> row(std::size_t i) const noexcept {
    return {chunks_[i >> shift_].get() + (i & mask_) * channels_.size(), channels_.size()};
  }
  double at(std::size_t rowIndex, std::size_t channel) const noexcept {
    return chunks_[rowIndex >> shift_][(rowIndex & mask_) * channels_.size() + channel];
  }
  // Copies one channel over rows [0, published()); std::out_of_range for a channel the run does not have.
  std::vector<double> column(std::size_t channel) const;

  std::size_t chunkRows() const { return std::size_t{1} << shift_; }

  // Chunks of ended runs are kept for the next runs of the process (a study's
  // thousands, labd's next run) up to this many bytes in all, instead of being
  // given back to the system and faulted in again page by page (a third of a
  // short run's time went there). Default 32 MiB; 0 turns the reuse off.
  static void setChunkPoolLimit(std::size_t bytes) noexcept;
  static std::size_t chunkPoolBytes() noexcept;  // bytes kept for reuse now
  // Bytes of samples allocated so far, and for the whole capacity.
  std::size_t allocatedBytes() const noexcept { return allocated_.load(std::memory_order_relaxed); }
  std::size_t capacityBytes() const { return capacity_ * channels_.size() * sizeof(double); }

 private:
  bool ensureChunk(std::size_t index) noexcept;

  std::vector<Channel> channels_;
  std::size_t capacity_;
  unsigned shift_;
  std::size_t mask_;
  // Gives a chunk back to the pool (or to the system when the pool is full).
  struct ChunkRelease {
    std::size_t count = 0;  // doubles
    void operator()(double* p) const noexcept;
  };
  std::vector<std::unique_ptr<double[], ChunkRelease>> chunks_;  // sized once; filled as the run advances
  std::atomic<std::size_t> allocated_{0};
  std::size_t writing_ = 0;
  std::atomic<std::size_t> published_{0};
};

}  // namespace rl::lab
