#include "robustlab/hardware/control_table.hpp"

#include <cmath>

namespace rl::hw {

std::string_view toString(ServoModel m) { return m == ServoModel::rx28 ? "rx28" : "rx64"; }
std::uint16_t modelNumber(ServoModel m) { return m == ServoModel::rx28 ? 28 : 64; }
std::optional<ServoModel> modelFromNumber(std::uint16_t n) {
  if (n == 28) return ServoModel::rx28;
  if (n == 64) return ServoModel::rx64;
  return std::nullopt;
}
std::optional<ServoModel> modelFromName(std::string_view name) {
  if (name == "rx28") return ServoModel::rx28;
  if (name == "rx64") return ServoModel::rx64;
  return std::nullopt;
}

namespace {
using A = Access;
using R = Area;
constexpr std::array<ControlEntry, 32> kTable{{
    {0, 2, "model_number", A::read_only, R::eeprom, 28, 0, 65535, "28 = RX-28, 64 = RX-64"},
    {2, 1, "firmware_version", A::read_only, R::eeprom, 0, 0, 255, ""},
    {3, 1, "id", A::read_write, R::eeprom, 1, 0, 253, ""},
    {4, 1, "baud_rate", A::read_write, R::eeprom, 34, 0, 254, "bps = 2,000,000 / (value + 1)"},
    {5, 1, "return_delay", A::read_write, R::eeprom, 250, 0, 254, "2 us"},
    {6, 2, "cw_angle_limit", A::read_write, R::eeprom, 0, 0, 1023, "tick"},
    {8, 2, "ccw_angle_limit", A::read_write, R::eeprom, 1023, 0, 1023, "tick"},
    {11, 1, "temperature_limit", A::read_write, R::eeprom, 80, 10, 99, "degC"},
    {12, 1, "low_voltage_limit", A::read_write, R::eeprom, 60, 50, 250, "0.1 V"},
    {13, 1, "high_voltage_limit", A::read_write, R::eeprom, 190, 50, 250, "0.1 V"},
    {14, 2, "max_torque", A::read_write, R::eeprom, 1023, 0, 1023, "1/1023 of stall torque"},
    {16, 1, "status_return_level", A::read_write, R::eeprom, 2, 0, 2,
     "0 = ping only, 1 = read only, 2 = all"},
    {17, 1, "alarm_led", A::read_write, R::eeprom, 36, 0, 127, "error bits"},
    {18, 1, "alarm_shutdown", A::read_write, R::eeprom, 36, 0, 127, "error bits"},
    {24, 1, "torque_enable", A::read_write, R::ram, 0, 0, 1, "bool"},
    {25, 1, "led", A::read_write, R::ram, 0, 0, 1, "bool"},
    {26, 1, "cw_compliance_margin", A::read_write, R::ram, 1, 0, 254, "tick"},
    {27, 1, "ccw_compliance_margin", A::read_write, R::ram, 1, 0, 254, "tick"},
    {28, 1, "cw_compliance_slope", A::read_write, R::ram, 32, 1, 254, "tick"},
    {29, 1, "ccw_compliance_slope", A::read_write, R::ram, 32, 1, 254, "tick"},
    {30, 2, "goal_position", A::read_write, R::ram, 512, 0, 1023, "tick"},
    {32, 2, "moving_speed", A::read_write, R::ram, 0, 0, 1023, "0.111 rpm, 0 = full speed"},
    {34, 2, "torque_limit", A::read_write, R::ram, 1023, 0, 1023, "1/1023 of stall torque"},
    {36, 2, "present_position", A::read_only, R::ram, 512, 0, 1023, "tick"},
    {38, 2, "present_speed", A::read_only, R::ram, 0, 0, 2047, "0.111 rpm, bit 10 = CW"},
    {40, 2, "present_load", A::read_only, R::ram, 0, 0, 2047, "1/1023 of max, bit 10 = CW"},
    {42, 1, "present_voltage", A::read_only, R::ram, 120, 0, 255, "0.1 V"},
    {43, 1, "present_temperature", A::read_only, R::ram, 30, 0, 255, "degC"},
    {44, 1, "registered", A::read_only, R::ram, 0, 0, 1, "bool"},
    {46, 1, "moving", A::read_only, R::ram, 0, 0, 1, "bool"},
    {47, 1, "lock", A::read_write, R::ram, 0, 0, 1, "1 = EEPROM locked until power-off"},
    {48, 2, "punch", A::read_write, R::ram, 32, 0, 1023, "1/1023 of stall torque"},
}};
constexpr std::size_t kEntries = kTable.size();
}  // namespace

std::span<const ControlEntry> controlTable() { return {kTable.data(), kEntries}; }

const ControlEntry* findEntry(std::uint8_t address) {
  for (std::size_t i = 0; i < kEntries; ++i)
    if (kTable[i].address == address) return &kTable[i];
  return nullptr;
}

const ControlEntry* entryCovering(std::uint8_t address) {
  for (std::size_t i = 0; i < kEntries; ++i)
    if (address >= kTable[i].address && address < kTable[i].address + kTable[i].size)
      return &kTable[i];
  return nullptr;
}

const ControlEntry* findEntry(std::string_view name) {
  for (std::size_t i = 0; i < kEntries; ++i)
    if (kTable[i].name == name) return &kTable[i];
  return nullptr;
}

namespace units {

int radToTicks(double rad) {
  return kCentreTick + static_cast<int>(std::lround(rad / kRadPerTick));
}

double presentSpeedToRadPerSec(std::uint16_t raw) {
  const double mag = (raw & 0x3FF) * kRadPerSecPerSpeedUnit;
  return (raw & 0x400) ? -mag : mag;
}

std::uint16_t radPerSecToPresentSpeed(double w) {
  long mag = std::lround(std::fabs(w) / kRadPerSecPerSpeedUnit);
  if (mag > 1023) mag = 1023;
  return static_cast<std::uint16_t>(mag | (w < 0 && mag > 0 ? 0x400 : 0));
}

double movingSpeedToRadPerSec(std::uint16_t raw) { return (raw & 0x3FF) * kRadPerSecPerSpeedUnit; }

std::optional<std::uint16_t> radPerSecToMovingSpeed(double w) {
  if (!(w > 0)) return std::nullopt;
  long v = std::lround(w / kRadPerSecPerSpeedUnit);
  if (v < 1) v = 1;
  if (v > 1023) return std::nullopt;
  return static_cast<std::uint16_t>(v);
}

double presentLoadToFraction(std::uint16_t raw) {
  const double mag = (raw & 0x3FF) / 1023.0;
  return (raw & 0x400) ? -mag : mag;
}

std::uint16_t fractionToPresentLoad(double f) {
  long mag = std::lround(std::fabs(f) * 1023.0);
  if (mag > 1023) mag = 1023;
  return static_cast<std::uint16_t>(mag | (f < 0 && mag > 0 ? 0x400 : 0));
}

std::optional<std::uint8_t> baudValueFor(double bps) {
  if (!(bps > 0)) return std::nullopt;
  const double v = 2'000'000.0 / bps - 1.0;
  const long r = std::lround(v);
  if (r < 0 || r > 254) return std::nullopt;
  const double actual = baudFromValue(static_cast<std::uint8_t>(r));
  if (std::fabs(actual - bps) / bps > 0.03) return std::nullopt;
  return static_cast<std::uint8_t>(r);
}

}  // namespace units
}  // namespace rl::hw
