#include "robustlab/lab/recorder.hpp"

#include <algorithm>
#include <bit>
#include <new>

namespace rl::lab {

namespace {

unsigned chunkShift(std::size_t channels, std::size_t chunkRows) {
  if (chunkRows == 0) {
    const std::size_t target = (std::size_t{512} << 10) / (std::max<std::size_t>(channels, 1) * sizeof(double));
    chunkRows = std::clamp<std::size_t>(std::bit_floor(std::max<std::size_t>(target, 1)), 256, 65536);
  }
  return static_cast<unsigned>(std::bit_width(std::bit_ceil(chunkRows)) - 1);
}

}  // namespace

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
  chunks_[index].reset(new (std::nothrow) double[n]);
  if (!chunks_[index]) return false;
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
  const std::size_t n = published();
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = at(i, channel);
  return out;
}

}  // namespace rl::lab
