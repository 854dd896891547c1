// The torque state of servos, read back from them (never assumed).
//
// An RX servo acknowledges a WRITE before it has acted on it, a servo at
// another baud rate or with a loose cable does not answer at all, and a
// broadcast is never acknowledged. So "torque off" is only believed when
// TORQUE_ENABLE (address 24) reads back 0 from the servo itself.
#pragma once

#include "robustlab/hardware/bus.hpp"

#include <cstdint>
#include <span>

namespace rl::hw {

// What a servo's TORQUE_ENABLE last read back as; unknown when it has not
// answered since (no reply, a corrupted exchange, a failed port).
enum class TorqueState : std::uint8_t { unknown, off, on };
const char* toString(TorqueState s);

// Reads TORQUE_ENABLE back from each servo (ids[i] → states[i]).
// Returns true when every servo answered. Never allocates or throws.
bool readTorque(Bus& bus, std::span<const std::uint8_t> ids, std::span<TorqueState> states) noexcept;

// Torque off on every listed servo and proof of it: a broadcast WRITE of
// TORQUE_ENABLE = 0 (reaches every servo at once), then a WRITE to each ID,
// then a read-back of each; servos not confirmed off are written and read
// again, up to `rounds` rounds in all. states[i] is what ids[i] read back
// (off, on — it ignored the write — or unknown — it did not answer).
// Returns true when every servo read back 0. Never allocates or throws.
bool torqueOffVerified(Bus& bus, std::span<const std::uint8_t> ids, std::span<TorqueState> states,
                       int rounds = 3) noexcept;

// Torque on with the same proof (each servo written, then read back 1).
bool torqueOnVerified(Bus& bus, std::span<const std::uint8_t> ids, std::span<TorqueState> states,
                      int rounds = 2) noexcept;

}  // namespace rl::hw
