// The arm backend over the emulator on the loopback wire with a virtual
// clock: shared by the arm's tests (deterministic, no threads).
#pragma once

#include "robustlab/hardware/arm.hpp"
#include "robustlab/hardware/emulator.hpp"

namespace arm_rig {

using namespace rl::hw;

class VirtualPacer final : public Pacer {
 public:
  explicit VirtualPacer(LoopbackTransport& w) : w_(w) {}
  double now() noexcept override { return w_.seconds(); }
  void sleepUntil(double t) noexcept override {
    // A late wake-up where a test asks for one (the operating system's doing on a real machine).
    const double extra = ++sleeps_ == lateAt ? lateBy : 0.0;
    w_.wait(t + extra - w_.seconds());
  }
  long lateAt = -1;   // the sleep (1-based) that wakes late
  double lateBy = 0;  // s

 private:
  LoopbackTransport& w_;
  long sleeps_ = 0;
};

struct ArmRig {
  explicit ArmRig(EmulatorConfig c = {}, ArmConfig a = ArmConfig::coolArm(), ArmPlantOptions o = {})
      : emu(std::move(c)), wire(emu, 1'000'000), bus(wire), pacer(wire), arm(bus, std::move(a), o, &pacer) {}
  ServoBusEmulator emu;
  LoopbackTransport wire;
  Bus bus;
  VirtualPacer pacer;
  ArmPlant arm;
  bool torqueOn(std::uint8_t id) const { return emu.reg8(id, addr::torque_enable) != 0; }
};

inline ArmPlantOptions positionMode(double Ts = 0.01) {
  ArmPlantOptions o;
  o.command = rl::sim::CommandKind::position;
  o.controlPeriod = Ts;
  return o;
}

inline int countEvents(const ArmPlant& a, EventKind k) {
  int n = 0;
  for (const auto& e : a.events()) n += e.kind == k;
  return n;
}

}  // namespace arm_rig
