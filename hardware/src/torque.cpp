#include "robustlab/hardware/torque.hpp"

namespace rl::hw {

const char* toString(TorqueState s) {
  switch (s) {
    case TorqueState::unknown: return "unknown";
    case TorqueState::off: return "off";
    case TorqueState::on: return "on";
  }
  return "unknown";
}

bool readTorque(Bus& bus, std::span<const std::uint8_t> ids, std::span<TorqueState> states) noexcept {
  bool all = true;
  for (std::size_t i = 0; i < ids.size() && i < states.size(); ++i) {
    std::uint8_t v = 0;
    const Reply r = bus.read8(ids[i], addr::torque_enable, v);
    if (!r.ok()) {
      states[i] = TorqueState::unknown;
      all = false;
      continue;
    }
    states[i] = v ? TorqueState::on : TorqueState::off;
  }
  return all;
}

namespace {
bool setVerified(Bus& bus, std::span<const std::uint8_t> ids, std::span<TorqueState> states, bool on,
                 int rounds) noexcept {
  const TorqueState want = on ? TorqueState::on : TorqueState::off;
  const std::uint8_t value = on ? 1 : 0;
  if (!on) bus.write8(proto::kBroadcastId, addr::torque_enable, 0);
  for (std::size_t i = 0; i < ids.size() && i < states.size(); ++i) states[i] = TorqueState::unknown;
  bool all = false;
  for (int round = 0; round < (rounds < 1 ? 1 : rounds) && !all; ++round) {
    all = true;
    for (std::size_t i = 0; i < ids.size() && i < states.size(); ++i) {
      if (states[i] == want) continue;
      bus.write8(ids[i], addr::torque_enable, value);  // the reply proves nothing: read it back
      std::uint8_t v = 0;
      const Reply r = bus.read8(ids[i], addr::torque_enable, v);
      states[i] = !r.ok() ? TorqueState::unknown : (v ? TorqueState::on : TorqueState::off);
      if (states[i] != want) all = false;
    }
  }
  return all;
}
}  // namespace

bool torqueOffVerified(Bus& bus, std::span<const std::uint8_t> ids, std::span<TorqueState> states,
                       int rounds) noexcept {
  return setVerified(bus, ids, states, false, rounds);
}

bool torqueOnVerified(Bus& bus, std::span<const std::uint8_t> ids, std::span<TorqueState> states,
                      int rounds) noexcept {
  return setVerified(bus, ids, states, true, rounds);
}

}  // namespace rl::hw
