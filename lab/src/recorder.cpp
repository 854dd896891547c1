#include "robustlab/lab/recorder.hpp"

#include <algorithm>
#include <bit>
#include <mutex>

#include <sys/mman.h>
#include <new>
#include <stdexcept>
#include <string>

namespace rl::lab {

namespace {

unsigned chunkShift(std::size_t channels, std::size_t chunkRows) {
  if (chunkRows == 0) {
    const std::size_t target = (std::size_t{512} << 10) / (std::max<std::size_t>(channels, 1) * sizeof(double));
    chunkRows = std::clamp<std::size_t>(std::bit_floor(std::max<std::size_t>(target, 1)), 256, 65536);
  }
  return static_cast<unsigned>(std::bit_width(std::bit_ceil(chunkRows)) - 1);
}

// Freed chunks by size (runs of one preset have chunks of one size), kept up
// to a limit. Used outside the control step only (reserveAhead, destruction).
// Chunks of 256 KiB and more are mapped with their pages populated in one
// call: faulting them in page by page as the run writes them cost more than
// the run itself on a virtual machine. Smaller ones come from the heap.
constexpr std::size_t kMappedBytes = std::size_t{256} << 10;

double* allocateChunk(std::size_t count) noexcept {
  const std::size_t bytes = count * sizeof(double);
  if (bytes < kMappedBytes) return new (std::nothrow) double[count];
  void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
  return p == MAP_FAILED ? nullptr : static_cast<double*>(p);
}

void freeChunk(double* p, std::size_t count) noexcept {
  const std::size_t bytes = count * sizeof(double);
  if (bytes < kMappedBytes) delete[] p;
  else ::munmap(p, bytes);
}

class ChunkPool {
 public:
  static ChunkPool& instance() {
    // Never destroyed: recorders destroyed during exit still give their chunks back.
    static ChunkPool* const pool = new ChunkPool;
    return *pool;
  }
  double* take(std::size_t count) noexcept {
    std::lock_guard lock(mutex_);
    for (std::size_t i = free_.size(); i-- > 0;)
      if (free_[i].count == count) {
        double* p = free_[i].p;
        free_[i] = free_.back();
        free_.pop_back();
        bytes_ -= count * sizeof(double);
        return p;
      }
    return nullptr;
  }
  void give(double* p, std::size_t count) noexcept {
    {
      std::lock_guard lock(mutex_);
      const std::size_t b = count * sizeof(double);
      if (bytes_ + b <= limit_ && free_.size() < free_.capacity()) {
        free_.push_back({p, count});
        bytes_ += b;
        return;
      }
    }
    freeChunk(p, count);
  }
  void setLimit(std::size_t bytes) noexcept {
    std::vector<Block> drop;
    {
      std::lock_guard lock(mutex_);
      limit_ = bytes;
      while (bytes_ > limit_ && !free_.empty()) {
        bytes_ -= free_.back().count * sizeof(double);
        drop.push_back(free_.back());
        free_.pop_back();
      }
    }
    for (auto& b : drop) freeChunk(b.p, b.count);
  }
  std::size_t bytes() noexcept {
    std::lock_guard lock(mutex_);
    return bytes_;
  }

 private:
  struct Block {
    double* p;
    std::size_t count;
  };
  ChunkPool() { free_.reserve(1024); }
  std::mutex mutex_;
  std::vector<Block> free_;
  std::size_t bytes_ = 0;
  std::size_t limit_ = std::size_t{32} << 20;
};

}  // namespace

void Recorder::ChunkRelease::operator()(double* p) const noexcept {
  if (p) ChunkPool::instance().give(p, count);
}

void Recorder::setChunkPoolLimit(std::size_t bytes) noexcept { ChunkPool::instance().setLimit(bytes); }
std::size_t Recorder::chunkPoolBytes() noexcept { return ChunkPool::instance().bytes(); }

Recorder::Recorder(std::vector<Channel> channels, std::size_t capacityRows, std::size_t chunkRows)
    : channels_(std::move(channels)),
      capacity_(capacityRows),
      shift_(chunkShift(channels_.size(), chunkRows)),
      mask_((std::size_t{1} << shift_) - 1),
      chunks_((capacityRows + mask_) >> shift_) {
  // The first chunk at once: short runs never allocate while they record.
  if (!chunks_.empty()) ensureChunk(0);
}

int Recorder::channelIndex(const std::string& name) const {
  for (std::size_t i = 0; i < channels_.size(); ++i)
    if (channels_[i].name == name) return static_cast<int>(i);
  return -1;
}

bool Recorder::ensureChunk(std::size_t index) noexcept {
  if (index >= chunks_.size()) return false;
  if (chunks_[index]) return true;
  const std::size_t rows = std::min(chunkRows(), capacity_ - (index << shift_));
  const std::size_t n = std::max<std::size_t>(rows * channels_.size(), 1);
  // Not zero-filled: every value is written before its row is published.
  double* p = ChunkPool::instance().take(n);
  if (!p) p = allocateChunk(n);
  if (!p) return false;
  chunks_[index] = std::unique_ptr<double[], ChunkRelease>(p, ChunkRelease{n});
  allocated_.fetch_add(n * sizeof(double), std::memory_order_relaxed);
  return true;
}

bool Recorder::reserveAhead(std::size_t rows) noexcept {
  if (writing_ >= capacity_) return true;
  const std::size_t last = std::min(capacity_, writing_ + std::max<std::size_t>(rows, 1)) - 1;
  for (std::size_t index = writing_ >> shift_; index <= (last >> shift_); ++index)
    if (!ensureChunk(index)) return false;
  return true;
}

std::span<double> Recorder::beginRow() noexcept {
  if (writing_ >= capacity_) return {};
  const std::size_t index = writing_ >> shift_;
  if (!chunks_[index]) return {};
  return {chunks_[index].get() + (writing_ & mask_) * channels_.size(), channels_.size()};
}

void Recorder::commitRow() noexcept {
  if (writing_ >= capacity_) return;
  ++writing_;
  published_.store(writing_, std::memory_order_release);
}

std::vector<double> Recorder::column(std::size_t channel) const {
  if (channel >= channels_.size())
    throw std::out_of_range("recorder: channel " + std::to_string(channel) + " asked for; the run has " +
                            std::to_string(channels_.size()));
  const std::size_t n = published();
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = at(i, channel);
  return out;
}

}  // namespace rl::lab
