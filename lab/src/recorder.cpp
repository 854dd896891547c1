#include "robustlab/lab/recorder.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <new>

namespace rl::lab {

namespace {
constexpr std::size_t kHugePage = std::size_t{2} << 20;

double* allocate(std::size_t count) {
  const std::size_t bytes = std::max<std::size_t>(count, 1) * sizeof(double);
  if (bytes < 4 * kHugePage) {
    auto* p = static_cast<double*>(std::malloc(bytes));
    if (!p) throw std::bad_alloc();
    return p;
  }
  const std::size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
  void* p = std::aligned_alloc(kHugePage, rounded);
  if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  ::madvise(p, rounded, MADV_HUGEPAGE);  // advice only: ignored where transparent huge pages are off
#endif
  return static_cast<double*>(p);
}
}  // namespace

void Recorder::Free::operator()(double* p) const noexcept { std::free(p); }

Recorder::Recorder(std::vector<Channel> channels, std::size_t capacityRows)
    : channels_(std::move(channels)), capacity_(capacityRows), data_(allocate(capacityRows * channels_.size())) {}

int Recorder::channelIndex(const std::string& name) const {
  for (std::size_t i = 0; i < channels_.size(); ++i)
    if (channels_[i].name == name) return static_cast<int>(i);
  return -1;
}

std::span<double> Recorder::beginRow() noexcept {
  if (writing_ >= capacity_) return {};
  return {data_.get() + writing_ * channels_.size(), channels_.size()};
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
