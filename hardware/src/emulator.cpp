#include "robustlab/hardware/emulator.hpp"

#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace rl::hw {

namespace {
sim::ServoJoints::Config jointsConfig(const EmulatorConfig& c) {
  const std::size_t n = c.ids.size();
  if (n == 0) throw std::invalid_argument("emulator: at least one servo ID is needed");
  if (!c.models.empty() && c.models.size() != n)
    throw std::invalid_argument("emulator: " + std::to_string(c.models.size()) + " models given for " +
                                std::to_string(n) + " servos");
  sim::ServoJoints::Config j;
  for (std::size_t i = 0; i < n; ++i) {
    const ServoModel m = c.models.empty() ? c.model : c.models[i];
    j.servos.push_back(m == ServoModel::rx28 ? sim::ServoParams::rx28() : sim::ServoParams::rx64());
  }
  const int dof = static_cast<int>(n);
  j.loadInertia = c.loadInertia.size() ? c.loadInertia : sim::Vec::Constant(dof, 1e-3);
  j.model = c.arm;
  j.viscous = c.viscous;
  j.coulomb = c.coulomb;
  return j;
}
}  // namespace

ServoBusEmulator::ServoBusEmulator(EmulatorConfig config)
    : config_(std::move(config)), joints_(jointsConfig(config_)), faults_(config_.faults),
      rng_(config_.faults.seed) {
  const std::size_t n = config_.ids.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (config_.ids[i] > proto::kMaxId)
      throw std::invalid_argument("emulator: servo ID " + std::to_string(config_.ids[i]) +
                                  " is outside 0..253");
    for (std::size_t k = 0; k < i; ++k)
      if (config_.ids[k] == config_.ids[i])
        throw std::invalid_argument("emulator: servo ID " + std::to_string(config_.ids[i]) +
                                    " is given twice");
  }
  const int dof = static_cast<int>(n);
  sim::Vec q0 = config_.q0.size() ? config_.q0 : sim::Vec::Zero(dof);
  if (q0.size() != dof)
    throw std::invalid_argument("emulator: q0 has " + std::to_string(q0.size()) + " entries for " +
                                std::to_string(n) + " servos");
  joints_.reset(q0);
  servos_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    servos_[i].model = config_.models.empty() ? config_.model : config_.models[i];
    factoryDefaults(servos_[i], config_.ids[i]);
    servos_[i].table[addr::baud_rate] = config_.factory ? 34 : config_.baudValue;
    servos_[i].table[addr::return_delay] = config_.factory ? 250 : config_.returnDelayValue;
    for (auto id : config_.faults.silentIds) servos_[i].silent = servos_[i].silent || id == config_.ids[i];
    for (auto id : config_.faults.stuckTorqueIds) servos_[i].stuckTorque = servos_[i].stuckTorque || id == config_.ids[i];
    servos_[i].table[addr::torque_enable] = config_.torqueEnabled ? 1 : 0;
    // The goal starts at the present position (as at power-up).
    const int tick = joints_.presentTick(static_cast<int>(i));
    servos_[i].table[addr::goal_position] = static_cast<std::uint8_t>(tick & 0xFF);
    servos_[i].table[addr::goal_position + 1] = static_cast<std::uint8_t>(tick >> 8);
    applySettings(static_cast<int>(i));
    refreshPresent(static_cast<int>(i));
  }
}

void ServoBusEmulator::factoryDefaults(Servo& s, std::uint8_t id) {
  s.table.fill(0);
  for (const auto& e : controlTable()) {
    s.table[e.address] = static_cast<std::uint8_t>(e.defaultValue & 0xFF);
    if (e.size == 2) s.table[e.address + 1] = static_cast<std::uint8_t>(e.defaultValue >> 8);
  }
  const std::uint16_t mn = modelNumber(s.model);
  s.table[addr::model_number] = static_cast<std::uint8_t>(mn & 0xFF);
  s.table[addr::model_number + 1] = static_cast<std::uint8_t>(mn >> 8);
  s.table[addr::firmware_version] = 0x1E;
  s.table[addr::id] = id;
  // Torque limit starts at max torque.
  s.table[addr::torque_limit] = s.table[addr::max_torque];
  s.table[addr::torque_limit + 1] = s.table[addr::max_torque + 1];
  s.registered.reset();
  s.stallTime = 0;
  s.latched = 0;
}

std::uint16_t ServoBusEmulator::get16(const Servo& s, std::uint8_t a) const {
  return static_cast<std::uint16_t>(s.table[a] | (s.table[a + 1] << 8));
}

int ServoBusEmulator::indexOf(std::uint8_t id) const {
  for (std::size_t i = 0; i < servos_.size(); ++i)
    if (servos_[i].table[addr::id] == id) return static_cast<int>(i);
  return -1;
}

std::vector<std::uint8_t> ServoBusEmulator::ids() const {
  std::vector<std::uint8_t> out;
  for (const auto& s : servos_) out.push_back(s.table[addr::id]);
  return out;
}

std::uint8_t ServoBusEmulator::reg8(std::uint8_t id, std::uint8_t a) const {
  const int i = indexOf(id);
  if (i < 0 || a >= kControlTableSize) throw std::invalid_argument("emulator: no servo/address");
  return servos_[static_cast<std::size_t>(i)].table[a];
}

std::uint16_t ServoBusEmulator::reg16(std::uint8_t id, std::uint8_t a) const {
  const int i = indexOf(id);
  if (i < 0 || a + 1u >= kControlTableSize) throw std::invalid_argument("emulator: no servo/address");
  return get16(servos_[static_cast<std::size_t>(i)], a);
}

void ServoBusEmulator::forceErrorBits(std::uint8_t id, std::uint8_t bits) {
  const int i = indexOf(id);
  if (i < 0) throw std::invalid_argument("emulator: no servo with ID " + std::to_string(id));
  servos_[static_cast<std::size_t>(i)].forced = bits & proto::err::all;
}

void ServoBusEmulator::setTemperature(std::uint8_t id, std::uint8_t c) {
  const int i = indexOf(id);
  if (i < 0) throw std::invalid_argument("emulator: no servo with ID " + std::to_string(id));
  servos_[static_cast<std::size_t>(i)].table[addr::present_temperature] = c;
}

void ServoBusEmulator::setVoltage(std::uint8_t id, std::uint8_t v) {
  const int i = indexOf(id);
  if (i < 0) throw std::invalid_argument("emulator: no servo with ID " + std::to_string(id));
  servos_[static_cast<std::size_t>(i)].table[addr::present_voltage] = v;
}

double ServoBusEmulator::returnDelay(std::uint8_t id) const {
  const int i = indexOf(id);
  if (i < 0) return 0;
  return servos_[static_cast<std::size_t>(i)].table[addr::return_delay] *
         units::kSecondsPerReturnDelayUnit;
}

double ServoBusEmulator::baud(std::uint8_t id) const {
  const int i = indexOf(id);
  if (i < 0) return 0;
  return units::baudFromValue(servos_[static_cast<std::size_t>(i)].table[addr::baud_rate]);
}

std::uint64_t ServoBusEmulator::eepromWrites(std::uint8_t id) const {
  const int i = indexOf(id);
  return i < 0 ? 0 : servos_[static_cast<std::size_t>(i)].eepromWrites;
}

std::uint64_t ServoBusEmulator::torqueWrites(std::uint8_t id) const {
  const int i = indexOf(id);
  return i < 0 ? 0 : servos_[static_cast<std::size_t>(i)].torqueWrites;
}

void ServoBusEmulator::setSilent(std::uint8_t id, bool silent) {
  const int i = indexOf(id);
  if (i < 0) throw std::invalid_argument("emulator: no servo with ID " + std::to_string(id));
  servos_[static_cast<std::size_t>(i)].silent = silent;
}

void ServoBusEmulator::setStuckTorque(std::uint8_t id, bool stuck) {
  const int i = indexOf(id);
  if (i < 0) throw std::invalid_argument("emulator: no servo with ID " + std::to_string(id));
  servos_[static_cast<std::size_t>(i)].stuckTorque = stuck;
}

bool ServoBusEmulator::understands(int i, double lineBaud) const {
  if (servos_[static_cast<std::size_t>(i)].silent) return false;
  if (lineBaud <= 0) return true;
  const double b = units::baudFromValue(servos_[static_cast<std::size_t>(i)].table[addr::baud_rate]);
  return std::fabs(b - lineBaud) / lineBaud <= 0.03;
}

void ServoBusEmulator::applySettings(int i) {
  const auto& s = servos_[static_cast<std::size_t>(i)];
  const auto& p = joints_.params(i);
  auto& l = joints_.settings(i);
  l.torqueEnabled = s.table[addr::torque_enable] != 0;
  l.torqueLimit = get16(s, addr::torque_limit) / 1023.0 * p.stallTorque;
  const std::uint16_t ms = get16(s, addr::moving_speed);
  l.speedLimit = ms == 0 ? p.speedLimit : units::movingSpeedToRadPerSec(ms);
  l.kpCW = sim::complianceSlopeToKp(std::max<int>(1, s.table[addr::cw_compliance_slope]), p.kpAtSlope32);
  l.kpCCW = sim::complianceSlopeToKp(std::max<int>(1, s.table[addr::ccw_compliance_slope]), p.kpAtSlope32);
  l.marginCW = s.table[addr::cw_compliance_margin] * p.radPerTick;
  l.marginCCW = s.table[addr::ccw_compliance_margin] * p.radPerTick;
  joints_.setGoal(i, units::ticksToRad(get16(s, addr::goal_position)));
}

void ServoBusEmulator::refreshPresent(int i) {
  auto& s = servos_[static_cast<std::size_t>(i)];
  const auto& p = joints_.params(i);
  const int tick = joints_.presentTick(i);
  const double qd = joints_.qd()[i];
  const std::uint16_t speed = units::radPerSecToPresentSpeed(qd);
  const std::uint16_t load = units::fractionToPresentLoad(joints_.torque()[i] / p.stallTorque);
  s.table[addr::present_position] = static_cast<std::uint8_t>(tick & 0xFF);
  s.table[addr::present_position + 1] = static_cast<std::uint8_t>(tick >> 8);
  s.table[addr::present_speed] = static_cast<std::uint8_t>(speed & 0xFF);
  s.table[addr::present_speed + 1] = static_cast<std::uint8_t>(speed >> 8);
  s.table[addr::present_load] = static_cast<std::uint8_t>(load & 0xFF);
  s.table[addr::present_load + 1] = static_cast<std::uint8_t>(load >> 8);
  s.table[addr::registered] = s.registered ? 1 : 0;
  const int goal = get16(s, addr::goal_position);
  const int margin = std::max(s.table[addr::cw_compliance_margin], s.table[addr::ccw_compliance_margin]);
  s.table[addr::moving] = (std::abs(qd) > 0.02 || std::abs(goal - tick) > margin + 1) ? 1 : 0;
}

std::uint8_t ServoBusEmulator::conditionBits(int i) const {
  const auto& s = servos_[static_cast<std::size_t>(i)];
  std::uint8_t bits = s.forced;
  const std::uint8_t v = s.table[addr::present_voltage];
  if (v < s.table[addr::low_voltage_limit] || v > s.table[addr::high_voltage_limit])
    bits |= proto::err::input_voltage;
  if (s.table[addr::present_temperature] > s.table[addr::temperature_limit])
    bits |= proto::err::overheating;
  bits |= s.latched;
  return bits;
}

void ServoBusEmulator::advanceTo(double t) noexcept {
  double left = t - joints_.time();
  while (left > 1e-9) {
    const double h = std::min(1e-3, left);
    joints_.advance(h);
    left -= h;
    for (int i = 0; i < joints_.size(); ++i) {
      auto& s = servos_[static_cast<std::size_t>(i)];
      const auto& l = joints_.settings(i);
      const bool stalled = l.torqueEnabled && l.torqueLimit > 0 &&
                           std::abs(joints_.torque()[i]) >= 0.98 * l.torqueLimit &&
                           std::abs(joints_.qd()[i]) < 0.05;
      s.stallTime = stalled ? s.stallTime + h : 0.0;
      if (s.stallTime >= 0.5) s.latched |= proto::err::overload;
      const std::uint8_t bits = conditionBits(i);
      if ((bits & s.table[addr::alarm_shutdown]) &&
          (s.table[addr::torque_limit] | s.table[addr::torque_limit + 1])) {
        // Alarm shutdown: the torque limit drops to 0 until rewritten.
        s.table[addr::torque_limit] = 0;
        s.table[addr::torque_limit + 1] = 0;
        applySettings(i);
      }
    }
  }
}

std::uint8_t ServoBusEmulator::applyWrite(int i, std::uint8_t address,
                                          std::span<const std::uint8_t> data) {
  auto& s = servos_[static_cast<std::size_t>(i)];
  if (data.empty() || address + data.size() > kControlTableSize) return proto::err::range;
  auto table = s.table;
  bool goalTouched = false, eepromTouched = false;
  for (std::size_t k = 0; k < data.size(); ++k) {
    const auto a = static_cast<std::uint8_t>(address + k);
    const ControlEntry* e = entryCovering(a);
    if (!e) continue;  // reserved address: ignored
    if (e->access == Access::read_only) return proto::err::range;
    if (e->area == Area::eeprom && s.table[addr::lock]) return proto::err::range;
    if (e->area == Area::eeprom) eepromTouched = true;
    if (e->address == addr::torque_enable) {
      ++s.torqueWrites;
      if (s.stuckTorque && data[k] == 0) continue;  // acknowledged, not done
    }
    table[a] = data[k];
    if (e->address == addr::goal_position) goalTouched = true;
    if (e->address == addr::torque_limit || e->address == addr::torque_enable) s.latched = 0;
  }
  if (eepromTouched) ++s.eepromWrites;
  // Range check of every entry touched.
  for (std::size_t k = 0; k < data.size(); ++k) {
    const ControlEntry* e = entryCovering(static_cast<std::uint8_t>(address + k));
    if (!e) continue;
    const std::uint16_t v = e->size == 2 ? static_cast<std::uint16_t>(table[e->address] | (table[e->address + 1] << 8))
                                         : table[e->address];
    if (v < e->min || v > e->max) return proto::err::range;
  }
  if (goalTouched) {
    const std::uint16_t g = static_cast<std::uint16_t>(table[addr::goal_position] | (table[addr::goal_position + 1] << 8));
    const std::uint16_t cw = static_cast<std::uint16_t>(table[addr::cw_angle_limit] | (table[addr::cw_angle_limit + 1] << 8));
    const std::uint16_t ccw = static_cast<std::uint16_t>(table[addr::ccw_angle_limit] | (table[addr::ccw_angle_limit + 1] << 8));
    if (g < cw || g > ccw) {
      // The goal is refused; the other bytes of the write still apply.
      table[addr::goal_position] = s.table[addr::goal_position];
      table[addr::goal_position + 1] = s.table[addr::goal_position + 1];
      s.table = table;
      applySettings(i);
      return proto::err::angle_limit;
    }
  }
  s.table = table;
  applySettings(i);
  return 0;
}

void ServoBusEmulator::reply(int i, std::uint8_t extraError, std::span<const std::uint8_t> params,
                             std::vector<std::uint8_t>& out) {
  const auto& s = servos_[static_cast<std::size_t>(i)];
  proto::Frame f;
  proto::encodeStatus(s.table[addr::id], static_cast<std::uint8_t>(conditionBits(i) | extraError), params, f);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (faults_.dropReply > 0 && u(rng_) < faults_.dropReply) return;
  if (faults_.garbageBefore > 0 && u(rng_) < faults_.garbageBefore) {
    const int n = 1 + static_cast<int>(rng_() % 8);
    for (int k = 0; k < n; ++k) out.push_back(static_cast<std::uint8_t>(rng_() & 0xFF));
  }
  if (faults_.badChecksum > 0 && u(rng_) < faults_.badChecksum)
    f.bytes[f.size - 1] = static_cast<std::uint8_t>(f.bytes[f.size - 1] ^ (1u + rng_() % 255));
  if (faults_.corruptByte > 0 && u(rng_) < faults_.corruptByte) {
    const std::size_t k = 2 + rng_() % (f.size - 2);
    f.bytes[k] = static_cast<std::uint8_t>(f.bytes[k] ^ (1u << (rng_() % 8)));
  }
  out.insert(out.end(), f.bytes.begin(), f.bytes.begin() + static_cast<long>(f.size));
}

bool ServoBusEmulator::handleChecksumError(std::uint8_t id, double t, std::vector<std::uint8_t>& out,
                                           double lineBaud) {
  advanceTo(t);
  const int i = indexOf(id);
  if (i < 0 || !understands(i, lineBaud)) return false;
  const std::size_t before = out.size();
  reply(i, proto::err::checksum, {}, out);
  return out.size() > before;
}

bool ServoBusEmulator::handle(const proto::Packet& p, double t, std::vector<std::uint8_t>& out,
                              double lineBaud) {
  advanceTo(t);
  ++packets_;
  const std::size_t before = out.size();
  using proto::Instruction;
  const auto inst = p.code;
  auto params = p.paramView();

  if (p.id == proto::kBroadcastId) {
    for (int i = 0; i < static_cast<int>(servos_.size()); ++i) {
      if (!understands(i, lineBaud)) continue;
      auto& s = servos_[static_cast<std::size_t>(i)];
      if (inst == static_cast<std::uint8_t>(Instruction::write) && params.size() >= 2) {
        applyWrite(i, params[0], params.subspan(1));
      } else if (inst == static_cast<std::uint8_t>(Instruction::reg_write) && params.size() >= 2) {
        s.registered = std::make_pair(params[0], std::vector<std::uint8_t>(params.begin() + 1, params.end()));
      } else if (inst == static_cast<std::uint8_t>(Instruction::action)) {
        if (s.registered) {
          auto r = *s.registered;
          s.registered.reset();
          applyWrite(i, r.first, r.second);
        }
      } else if (inst == static_cast<std::uint8_t>(Instruction::reset)) {
        factoryDefaults(s, 1);
        applySettings(i);
      } else if (inst == static_cast<std::uint8_t>(Instruction::sync_write) && params.size() >= 2) {
        const std::size_t L = params[1];
        if (L == 0 || (params.size() - 2) % (L + 1) != 0) continue;
        for (std::size_t k = 2; k + L < params.size(); k += L + 1) {
          if (params[k] == s.table[addr::id]) applyWrite(i, params[0], params.subspan(k + 1, L));
        }
      }
      refreshPresent(i);
    }
    return false;  // a broadcast gets no reply
  }

  const int i = indexOf(p.id);
  if (i < 0 || !understands(i, lineBaud)) return false;
  auto& s = servos_[static_cast<std::size_t>(i)];
  const std::uint8_t srl = s.table[addr::status_return_level];
  switch (inst) {
    case static_cast<std::uint8_t>(Instruction::ping):
      reply(i, 0, {}, out);
      break;
    case static_cast<std::uint8_t>(Instruction::read): {
      if (params.size() != 2) {
        if (srl >= 1) reply(i, proto::err::instruction, {}, out);
        break;
      }
      const std::uint8_t a = params[0], n = params[1];
      refreshPresent(i);
      if (n == 0 || a + n > static_cast<int>(kControlTableSize)) {
        if (srl >= 1) reply(i, proto::err::range, {}, out);
        break;
      }
      if (srl >= 1) reply(i, 0, {&s.table[a], n}, out);
      break;
    }
    case static_cast<std::uint8_t>(Instruction::write): {
      const std::uint8_t e = params.size() >= 2 ? applyWrite(i, params[0], params.subspan(1))
                                                : proto::err::instruction;
      if (srl >= 2) reply(i, e, {}, out);
      break;
    }
    case static_cast<std::uint8_t>(Instruction::reg_write): {
      std::uint8_t e = proto::err::instruction;
      if (params.size() >= 2) {
        s.registered = std::make_pair(params[0], std::vector<std::uint8_t>(params.begin() + 1, params.end()));
        e = 0;
      }
      refreshPresent(i);
      if (srl >= 2) reply(i, e, {}, out);
      break;
    }
    case static_cast<std::uint8_t>(Instruction::action): {
      // ACTION with nothing registered is an instruction error (e-manual).
      std::uint8_t e = proto::err::instruction;
      if (s.registered) {
        auto r = *s.registered;
        s.registered.reset();
        e = applyWrite(i, r.first, r.second);
      }
      if (srl >= 2) reply(i, e, {}, out);
      break;
    }
    case static_cast<std::uint8_t>(Instruction::reset):
      if (srl >= 2) reply(i, 0, {}, out);
      factoryDefaults(s, 1);
      applySettings(i);
      break;
    default:  // unknown, or SYNC_WRITE not sent to broadcast
      if (srl >= 2) reply(i, proto::err::instruction, {}, out);
      break;
  }
  return out.size() > before;
}

// ---------------------------------------------------------------------------

LoopbackTransport::LoopbackTransport(ServoBusEmulator& emulator, double bps)
    : emu_(emulator), baud_(bps) {
  out_.reserve(1024);
}

long LoopbackTransport::write(std::span<const std::uint8_t> bytes) noexcept {
  const double byteTime = 10.0 / baud_;
  t_ += static_cast<double>(bytes.size()) * byteTime;
  std::size_t off = 0;
  while (off < bytes.size()) {
    off += parser_.push(bytes.subspan(off));
    for (;;) {
      const auto ev = parser_.next();
      if (ev == proto::ParseEvent::none) break;
      out_.clear();
      std::uint8_t id = 0;
      bool replied = false;
      if (ev == proto::ParseEvent::checksum_error) {
        id = parser_.lastBadId();
        replied = emu_.handleChecksumError(id, t_, out_);
      } else {
        id = parser_.packet().id;
        replied = emu_.handle(parser_.packet(), t_, out_);
      }
      if (replied) {
        t_ += emu_.returnDelay(id) + static_cast<double>(out_.size()) * byteTime;
        rx_.insert(rx_.end(), out_.begin(), out_.end());
      }
    }
  }
  return static_cast<long>(bytes.size());
}

long LoopbackTransport::read(std::span<std::uint8_t> buf, std::chrono::microseconds timeout) noexcept {
  if (rx_.empty()) {
    t_ += static_cast<double>(timeout.count()) * 1e-6;
    return 0;
  }
  std::size_t n = 0;
  while (n < buf.size() && !rx_.empty()) {
    buf[n++] = rx_.front();
    rx_.pop_front();
  }
  return static_cast<long>(n);
}

void LoopbackTransport::wait(double seconds) noexcept {
  if (seconds > 0) t_ += seconds;
  emu_.advanceTo(t_);
}

void LoopbackTransport::injectNoise(std::span<const std::uint8_t> bytes) {
  rx_.insert(rx_.end(), bytes.begin(), bytes.end());
}

}  // namespace rl::hw
