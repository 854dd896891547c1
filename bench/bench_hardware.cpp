// Control-cycle time for three RX-28 servos against the emulator over a
// pseudo-terminal (real termios driver, byte-timed emulator):
//   BM_BusCycle       one SYNC_WRITE of the goals + one READ (position,
//                     speed, load) per servo: the bus part of a cycle;
//   BM_ArmPlantStep   the same through ArmPlant::step (limits, (5.4),
//                     bookkeeping) with the period wait removed;
//   BM_DriverCpu      the driver and emulator logic alone over the in-process
//                     loopback wire (no OS, no timing): CPU cost per cycle.
// Arguments: line rate (bps), return delay (µs). The thesis ran at 57,600 bps
// with a 500 µs return delay and 48 ms per cycle; the target at 1 Mbps with
// return delay 0 is ≤ 5 ms.
#include "robustlab/hardware/arm.hpp"
#include "robustlab/hardware/emulator.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <span>

using namespace rl::hw;

namespace {
EmulatorConfig emulatorFor(double bps, int returnDelayUs) {
  EmulatorConfig c;
  c.ids = {1, 2, 3};
  c.baudValue = units::baudValueFor(bps).value_or(1);
  c.returnDelayValue = static_cast<std::uint8_t>(returnDelayUs / 2);
  return c;
}

// One bus cycle: a SYNC_WRITE of three goals, then per servo a READ of `bytes`
// from PRESENT_POSITION (6: position, speed, load; 4: position and speed, what
// the arm's cycle reads — ArmPlant::readState).
void cycle(Bus& bus, int k, std::size_t bytes) {
  static const std::uint8_t ids[3] = {1, 2, 3};
  const std::uint16_t g = static_cast<std::uint16_t>(500 + (k % 20));
  const std::uint8_t data[6] = {static_cast<std::uint8_t>(g & 0xFF), static_cast<std::uint8_t>(g >> 8),
                                static_cast<std::uint8_t>(g & 0xFF), static_cast<std::uint8_t>(g >> 8),
                                static_cast<std::uint8_t>(g & 0xFF), static_cast<std::uint8_t>(g >> 8)};
  bus.syncWrite(addr::goal_position, 2, ids, data);
  for (auto id : ids) {
    std::uint8_t b[6];
    benchmark::DoNotOptimize(bus.read(id, addr::present_position, std::span<std::uint8_t>(b, bytes)));
  }
}

class NoWaitPacer final : public Pacer {
 public:
  double now() noexcept override { return real_.now(); }
  void sleepUntil(double) noexcept override {}

 private:
  RealTimePacer real_;
};
}  // namespace

static void BM_BusCycle(benchmark::State& st) {
  const double bps = static_cast<double>(st.range(0));
  const int rd = static_cast<int>(st.range(1));
  const auto bytes = static_cast<std::size_t>(st.range(2));
  PtyEmulator emu(emulatorFor(bps, rd));
  emu.start();
  SerialPort port(emu.path(), units::baudFromValue(units::baudValueFor(bps).value_or(1)));
  Bus bus(port);
  bus.config().returnDelay = rd * 1e-6;
  bus.config().spinWait = defaultSpinWait(bps);  // as labd's arm backend sets it
  int k = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : st) cycle(bus, k++, bytes);
  const double perCycle =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / static_cast<double>(st.iterations());
  // The byte floor: what the wire needs at this rate (10 bits a byte) plus each reply's return delay.
  // SYNC_WRITE of 3 goals: 17 bytes; per servo a READ of n bytes: 8 bytes out, 6 + n back.
  auto floorOf = [&](std::size_t n) { return (17 + 3 * (8 + 6 + static_cast<double>(n))) * 10.0 / bps + 3 * rd * 1e-6; };
  const double floor = floorOf(bytes);
  st.counters["floor_ms"] = floor * 1e3;
  st.counters["x_floor"] = perCycle / floor;
  // The cycle against the floor of reading position, speed and load (6 bytes a servo).
  st.counters["x_floor6"] = perCycle / floorOf(6);
  st.counters["failures"] = static_cast<double>(bus.stats().failures);
  st.counters["retries"] = static_cast<double>(bus.stats().retries);
  st.counters["timeouts"] = static_cast<double>(bus.stats().timeouts);
  st.counters["bad"] = static_cast<double>(bus.stats().badReplies + bus.stats().checksumErrors + bus.stats().garbageBytes);
}
BENCHMARK(BM_BusCycle)
    ->Args({1'000'000, 0, 6})
    ->Args({1'000'000, 0, 4})
    ->Args({57'600, 0, 6})
    ->Args({57'600, 500, 6})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

static void BM_ArmPlantStep(benchmark::State& st) {
  const double bps = static_cast<double>(st.range(0));
  const int rd = static_cast<int>(st.range(1));
  PtyEmulator emu(emulatorFor(bps, rd));
  emu.start();
  SerialPort port(emu.path(), units::baudFromValue(units::baudValueFor(bps).value_or(1)));
  Bus bus(port);
  bus.config().returnDelay = rd * 1e-6;
  bus.config().spinWait = defaultSpinWait(bps);
  auto cfg = ArmConfig::coolArm();
  cfg.baud = units::baudFromValue(units::baudValueFor(bps).value_or(1));
  cfg.returnDelayUs = rd;
  cfg.commTimeout = 1.0;
  ArmPlantOptions o;
  o.command = rl::sim::CommandKind::position;
  o.controlPeriod = 0.048;
  NoWaitPacer pacer;
  ArmPlant arm(bus, cfg, o, &pacer);
  arm.reset(rl::sim::Vec::Zero(3), rl::sim::Vec::Zero(3));
  rl::sim::Vec cmd = rl::sim::Vec::Zero(3);
  int k = 0;
  for (auto _ : st) {
    cmd.setConstant(0.01 * (k++ % 10));
    benchmark::DoNotOptimize(arm.step(cmd));
  }
  const auto h = arm.health();
  st.counters["mean_cycle_ms"] = h.meanCycle * 1e3;
  st.counters["max_cycle_ms"] = h.maxCycle * 1e3;
  st.counters["failures"] = static_cast<double>(h.bus.failures);
}
BENCHMARK(BM_ArmPlantStep)
    ->Args({1'000'000, 0})
    ->Args({57'600, 500})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

static void BM_DriverCpu(benchmark::State& st) {
  ServoBusEmulator emu(emulatorFor(1'000'000, 0));
  LoopbackTransport wire(emu, 1'000'000);
  Bus bus(wire);
  bus.config().returnDelay = 0;
  int k = 0;
  for (auto _ : st) cycle(bus, k++, 6);
}
BENCHMARK(BM_DriverCpu)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
