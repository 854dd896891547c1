// The control step does not allocate: global operator new is counted while a
// run steps (after construction, which preallocates everything).
#include "robustlab/lab/run.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<long> gAllocations{0};
std::atomic<bool> gCounting{false};
}  // namespace

void* operator new(std::size_t n) {
  if (gCounting.load(std::memory_order_relaxed)) gAllocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

TEST(RealTime, RunStepsDoNotAllocateForAnyRegisteredControllerOnItsPreset) {
  const rl::lab::ScenarioLibrary lib;
  for (const auto& s : lib.all()) {
    for (const auto& c : s.controllers) {
      rl::lab::RunOptions opt;
      opt.controller = c.id;
      opt.duration = 0.5;
      rl::lab::Run run(rl::lab::buildExperiment(s, opt));
      run.step();  // first step resets the controller
      gAllocations = 0;
      gCounting = true;
      for (int k = 0; k < 500 && run.step(); ++k) {
      }
      const double values[rl::lab::kMaxDof] = {run.experiment().controller->info().params[0].defaultValue};
      run.postParamChange(0, std::span<const double>(values, 1));
      gCounting = false;
      const long producerSide = gAllocations.load();
      gAllocations = 0;
      gCounting = true;
      for (int k = 0; k < 100 && run.step(); ++k) {
      }
      gCounting = false;
      EXPECT_EQ(gAllocations.load(), 0) << s.id << " / " << c.id << " allocates inside the loop";
      EXPECT_EQ(producerSide, 0) << s.id << " / " << c.id;
    }
  }
}

// A run long enough to cross several recorder chunks: the steps between two reserveAhead() calls
// (outside the step, as labd's run thread does) allocate nothing, and without a reservation the
// step ends the run with a status instead of allocating.
TEST(RealTime, StepsAcrossRecorderChunksDoNotAllocate) {
  const rl::lab::ScenarioLibrary lib;
  rl::lab::RunOptions opt;
  opt.duration = 5;  // 10001 rows of ch2-regulation: several chunks
  rl::lab::Run run(rl::lab::buildExperiment(*lib.find("ch2-regulation"), opt));
  ASSERT_LT(run.recorder().chunkRows() * 2, run.recorder().capacity());
  long steps = 0, inside = 0;
  bool alive = true;
  while (alive) {
    ASSERT_TRUE(run.reserveAhead());
    gAllocations = 0;
    gCounting = true;
    for (int k = 0; k < 1024 && alive; ++k, ++steps) alive = run.step();
    gCounting = false;
    inside += gAllocations.load();
  }
  EXPECT_EQ(inside, 0) << "the steps allocated while recording " << steps << " rows";
  EXPECT_EQ(run.end().status, rl::lab::RunStatus::completed);
  EXPECT_EQ(run.recorder().published(), run.recorder().capacity());
}

TEST(RealTime, AStepPastTheReservedRowsEndsTheRunInsteadOfAllocating) {
  const rl::lab::ScenarioLibrary lib;
  rl::lab::RunOptions opt;
  opt.duration = 5;
  rl::lab::Run run(rl::lab::buildExperiment(*lib.find("ch2-regulation"), opt));
  std::size_t steps = 0;
  gAllocations = 0;
  gCounting = true;
  while (run.step()) ++steps;  // never reserved ahead: only the first chunk is in place
  gCounting = false;
  EXPECT_EQ(gAllocations.load(), 0);
  EXPECT_EQ(run.end().status, rl::lab::RunStatus::failed);
  EXPECT_EQ(run.recorder().published(), run.recorder().chunkRows());
}

}  // namespace
