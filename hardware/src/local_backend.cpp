#include "robustlab/hardware/local_backend.hpp"

#include "robustlab/hardware/port_lock.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>

namespace rl::hw {

std::string isoTimeNow() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

void HardwarePlant::reset(sim::CVecRef q0, sim::CVecRef) {
  beginApproach(q0);
  for (;;) {
    const ApproachStatus s = approachStep();
    if (s.done) break;
    if (s.failed) throw HardwareError("arm: could not reach the start position (" + std::to_string(s.distance) + " rad away)");
  }
  start();
}

nlohmann::json toJson(const BusHealth& h) {
  return {{"cycle_ms", h.lastCycle * 1e3},
          {"mean_cycle_ms", h.meanCycle * 1e3},
          {"max_cycle_ms", h.maxCycle * 1e3},
          {"cycles", h.cycles},
          {"overruns", h.overruns},
          {"transactions", h.bus.transactions},
          {"retries", h.bus.retries},
          {"timeouts", h.bus.timeouts},
          {"checksum_errors", h.bus.checksumErrors},
          {"bad_replies", h.bus.badReplies},
          {"failures", h.bus.failures},
          {"servo_errors", h.bus.servoErrors},
          {"late_replies", h.bus.lateReplies},
          {"echo_bytes", h.bus.echoBytes}};
}

// The plant handed to a run: an ArmPlant plus its watchdog; destroying it
// switches torque off (read back) and gives the arm back.
class LeasedArmPlant final : public HardwarePlant {
 public:
  LeasedArmPlant(LocalHardwareBackend& owner, std::unique_ptr<ArmPlant> arm)
      : owner_(owner), arm_(std::move(arm)), watchdog_(std::make_unique<Watchdog>(*arm_)) {}
  ~LeasedArmPlant() override {
    watchdog_.reset();
    arm_->finishRun();
    arm_->torqueOff();
    // Detach first (no emergency stop may reach a dying plant), then give the arm back.
    owner_.detach(arm_->health(), arm_->events());
    arm_.reset();
    owner_.release();
  }
  int dof() const override { return arm_->dof(); }
  std::vector<std::string> jointNames() const override { return arm_->jointNames(); }
  double controlPeriod() const override { return arm_->controlPeriod(); }
  sim::PlantStepResult step(sim::CVecRef command) noexcept override { return arm_->step(command); }
  double time() const override { return arm_->time(); }
  const sim::Vec& q() const override { return arm_->q(); }
  const sim::Vec& qd() const override { return arm_->qd(); }
  const sim::Vec& appliedTorque() const override { return arm_->appliedTorque(); }
  const sim::Vec& torqueLimit() const override { return arm_->torqueLimit(); }
  std::size_t pollEvents(std::span<sim::PlantEvent> out) noexcept override { return arm_->pollEvents(out); }
  void beginApproach(sim::CVecRef q0) override { arm_->beginApproach(q0); }
  ApproachStatus approachStep() noexcept override { return arm_->approachStep(); }
  void start() override { arm_->start(); }
  void finishRun() noexcept override { arm_->finishRun(); }
  RunStats stats() const override { return arm_->stats(); }
  bool estopped() const override { return arm_->estopped(); }
  std::size_t eventsFrom(std::size_t& cursor, std::span<ArmEvent> out) const noexcept override {
    return arm_->eventsFrom(cursor, out);
  }
  ArmPlant& arm() { return *arm_; }

 private:
  LocalHardwareBackend& owner_;
  std::unique_ptr<ArmPlant> arm_;
  std::unique_ptr<Watchdog> watchdog_;
};

namespace {
double monotonic() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
}  // namespace

LocalHardwareBackend::LocalHardwareBackend(std::string port, ArmConfig config, LocalBackendOptions options)
    : port_(std::move(port)), config_(std::move(config)), options_(std::move(options)) {
  config_.validate();
  for (const auto& j : config_.joints) ids_.push_back(j.id);
  installSignalTorqueOff();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    openLocked();  // the first open throws: a wrong path or a busy port is said at once
  }
  if (options_.supervise) supervisor_ = std::thread([this] { supervisorLoop(); });
}

LocalHardwareBackend::~LocalHardwareBackend() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (supervisor_.joinable()) supervisor_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  if (bus_) {
    std::array<TorqueState, kMaxJoints> st{};
    torqueOffVerified(*bus_, ids_, {st.data(), ids_.size()});
  }
  closeLocked();
}

void LocalHardwareBackend::note(EventKind k, int joint, double value) noexcept {
  recent_.push_back(ArmEvent{0, k, joint, value, 0, 0, 0});
  while (recent_.size() > 100) recent_.pop_front();
}

void LocalHardwareBackend::openLocked() {
  SerialOptions so = options_.serial;
  serial_ = std::make_unique<SerialPort>(port_, config_.baud, so);
  BusConfig bc = options_.bus;
  latencyTimerMs_ = serial_->latencyTimerMs();
  latencyWarning_ = serial_->latencyWarning();
  if (options_.usbLatencyMs >= 0)
    bc.usbLatency = std::chrono::microseconds(static_cast<long long>(options_.usbLatencyMs * 1000));
  else if (latencyTimerMs_ > 0)
    bc.usbLatency = std::chrono::milliseconds(latencyTimerMs_);
  bc.returnDelay = config_.returnDelayUs * 1e-6;
  if (bc.usbLatency.count() == 0) bc.spinWait = defaultSpinWait(config_.baud);  // a latency timer batches the bytes anyway
  bus_ = std::make_unique<Bus>(*serial_, bc);
  signalSlot_ = registerSignalTorqueOff(serial_->fd());
  echo_ = bus_->detectEcho();
  // Start-up: torque off on every servo before anything else, read back.
  torqueOffVerified(*bus_, ids_, {idleTorque_.data(), ids_.size()});
  connected_ = true;
  lastError_.clear();
  backoff_ = 0;
  hint_.clear();
  bool anyAnswer = false;
  for (std::size_t i = 0; i < ids_.size(); ++i) anyAnswer = anyAnswer || idleTorque_[i] != TorqueState::unknown;
  if (!anyAnswer) findServosLocked();
}

void LocalHardwareBackend::closeLocked() noexcept {
  unregisterSignalTorqueOff(signalSlot_);
  signalSlot_ = -1;
  bus_.reset();
  serial_.reset();
  connected_ = false;
  for (auto& t : idleTorque_) t = TorqueState::unknown;
}

// No servo answers at the configured rate: ping the configured IDs at every
// standard rate and say where they are.
void LocalHardwareBackend::findServosLocked() {
  std::vector<double> others;
  for (double b : standardScanBauds())
    if (std::abs(b - config_.baud) / config_.baud > 0.03) others.push_back(b);
  std::string found;
  double at = 0;
  for (double b : others) {
    if (!serial_->setBaud(b)) continue;
    for (auto id : ids_) {
      auto& c = bus_->config();
      const int savedRetries = c.retries;
      c.retries = 0;
      const Reply r = bus_->ping(id);
      c.retries = savedRetries;
      if (r.ok()) {
        found += (found.empty() ? "" : ", ") + std::to_string(id);
        at = b;
      }
    }
    if (!found.empty()) break;
  }
  serial_->setBaud(config_.baud);
  bus_->resetStats();
  char rate[64];
  std::snprintf(rate, sizeof rate, "%.0f", config_.baud);
  if (found.empty()) {
    hint_ = "no servo answers on " + port_ + " at " + rate +
            " bps or at any other standard rate: check the servos' power and cable, and their IDs "
            "(labctl hw scan --port " + port_ + ")";
    return;
  }
  char other[64];
  std::snprintf(other, sizeof other, "%.0f", at);
  const bool factory = std::abs(at - units::baudFromValue(34)) < 100;
  hint_ = "servo ID " + found + " answer" + (found.find(',') == std::string::npos ? "s" : "") + " at " + other +
          " bps" + (factory ? " (the factory default)" : "") + ", not at the configured " + rate +
          " bps. Set them up once with: labctl hw setup --port " + port_ + " --id <ID> --baud " + rate +
          " --return-delay " + std::to_string(config_.returnDelayUs) + " (one servo at a time; stop labd first)";
}

void LocalHardwareBackend::verifyIdleLocked() noexcept {
  if (!bus_) return;
  std::array<TorqueState, kMaxJoints> st{};
  readTorque(*bus_, ids_, {st.data(), ids_.size()});
  for (std::size_t i = 0; i < ids_.size(); ++i) {
    if (st[i] == TorqueState::on) {
      // Nobody runs: torque must be off. Switch it off again and say so.
      note(EventKind::torque_off_unconfirmed, static_cast<int>(i), 1);
      torqueOffVerified(*bus_, ids_, {st.data(), ids_.size()});
      break;
    }
  }
  idleTorque_ = st;
}

void LocalHardwareBackend::supervisorLoop() {
  std::unique_lock<std::mutex> lock(mutex_);
  double nextVerify = monotonic() + options_.verifyPeriod;
  while (!stopping_) {
    cv_.wait_for(lock, std::chrono::milliseconds(100));
    if (stopping_) break;
    if (current_) continue;  // the lease's own watchdog and steps watch the bus
    const double now = monotonic();
    if (connected_ && serial_ && serial_->broken()) {
      lastError_ = "the serial port failed (I/O error: adapter unplugged or emulator stopped)";
      closeLocked();
      note(EventKind::communication_failure);
      backoff_ = options_.reconnectMin;
      nextAttempt_ = now + backoff_;
      continue;
    }
    if (!connected_) {
      if (now < nextAttempt_) continue;
      try {
        openLocked();
        nextVerify = now + options_.verifyPeriod;
      } catch (const std::exception& e) {
        closeLocked();
        lastError_ = e.what();
        backoff_ = std::min(options_.reconnectMax, std::max(options_.reconnectMin, 2 * backoff_));
        nextAttempt_ = now + backoff_;
      }
      continue;
    }
    if (now >= nextVerify) {
      verifyIdleLocked();
      nextVerify = now + options_.verifyPeriod;
    }
  }
}

std::unique_ptr<HardwarePlant> LocalHardwareBackend::lease(const std::string& runId, sim::CommandKind command,
                                                           double controlPeriod) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!owner_.empty())
    throw HardwareBusy("the hardware is in use by run '" + owner_ + "'; only one run owns the arm at a time");
  if (!connected_ || !bus_ || serial_->broken())
    throw HardwareError("the arm is disconnected (" + (lastError_.empty() ? std::string("port closed") : lastError_) +
                        "); labd reconnects by itself — try again when the hardware strip says ready");
  ArmPlantOptions o;
  o.command = command;
  o.controlPeriod = controlPeriod;
  // The ArmPlant verifies torque off by read-back before anything else.
  std::unique_ptr<ArmPlant> arm;
  try {
    arm = std::make_unique<ArmPlant>(*bus_, config_, o);
  } catch (const HardwareError& e) {
    std::string msg = e.what();
    if (!hint_.empty()) msg += ". " + hint_;
    throw HardwareError(msg);
  }
  current_ = arm.get();
  owner_ = runId.empty() ? "unnamed" : runId;
  return std::make_unique<LeasedArmPlant>(*this, std::move(arm));
}

void LocalHardwareBackend::detach(const BusHealth& last, const std::vector<ArmEvent>& events) {
  std::lock_guard<std::mutex> lock(mutex_);
  lastHealth_ = last;
  recent_.assign(events.begin(), events.end());
  while (recent_.size() > 100) recent_.pop_front();
  current_ = nullptr;
}

void LocalHardwareBackend::release() {
  std::lock_guard<std::mutex> lock(mutex_);
  owner_.clear();
  if (bus_) readTorque(*bus_, ids_, {idleTorque_.data(), ids_.size()});
}

bool LocalHardwareBackend::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return !owner_.empty();
}

std::string LocalHardwareBackend::owner() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return owner_;
}

bool LocalHardwareBackend::connected() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return connected_;
}

std::string LocalHardwareBackend::baudHint() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return hint_;
}

void LocalHardwareBackend::emergencyStop(const std::string& who) noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  lastEstopBy_ = who;
  lastEstopAt_ = isoTimeNow();
  if (current_) {
    current_->emergencyStop();
    return;
  }
  if (!bus_) return;
  note(EventKind::emergency_stop);
  torqueOffVerified(*bus_, ids_, {idleTorque_.data(), ids_.size()});
}

bool LocalHardwareBackend::torqueOffNow() noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  if (current_) return current_->torqueOff();
  if (!bus_) return false;
  return torqueOffVerified(*bus_, ids_, {idleTorque_.data(), ids_.size()});
}

bool LocalHardwareBackend::hostLost() noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  if (current_) return current_->hostLost();
  if (!bus_) return false;
  note(EventKind::host_lost);
  bool off = false;
  for (int k = 0; k < 20 && !off; ++k) off = torqueOffVerified(*bus_, ids_, {idleTorque_.data(), ids_.size()});
  return off;
}

void LocalHardwareBackend::clientDisconnected() noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  if (current_) current_->clientDisconnected();
}

void LocalHardwareBackend::clientReconnected() noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  if (current_) current_->clientReconnected();
}

nlohmann::json LocalHardwareBackend::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json j = {{"backend", "hardware"}, {"port", port_}, {"arm", config_.name},
                      {"owner", owner_.empty() ? nlohmann::json(nullptr) : nlohmann::json(owner_)}};
  const BusHealth h = current_ ? current_->health() : lastHealth_;
  j["health"] = toJson(h);
  const auto torque = current_ ? current_->torqueStates() : idleTorque_;
  bool allOff = connected_;
  j["torque"] = nlohmann::json::array();
  j["servos"] = nlohmann::json::array();
  for (std::size_t i = 0; i < ids_.size(); ++i) {
    const TorqueState t = connected_ ? torque[i] : TorqueState::unknown;
    allOff = allOff && t == TorqueState::off;
    j["torque"].push_back(toString(t));
    j["servos"].push_back({{"id", ids_[i]},
                           {"joint", config_.joints[i].name},
                           {"torque", toString(t)},
                           {"errors", proto::describeErrors(h.errorBits[i])},
                           {"voltage", h.voltage[i]},
                           {"temperature", h.temperature[i]},
                           {"load", h.load[i]}});
  }
  j["torque_off"] = allOff;  // true only when every servo read it back
  j["holding"] = current_ ? current_->holding() : false;
  std::string state;
  if (!connected_) state = "disconnected";
  else if (current_) state = toString(current_->phase());
  else state = allOff ? "ready" : "torque_unconfirmed";
  if (current_ && state == "idle") state = "leased";
  j["state"] = state;
  j["phase"] = current_ ? nlohmann::json(toString(current_->phase())) : nlohmann::json(nullptr);
  if (!connected_) {
    j["disconnected"] = {{"error", lastError_}, {"next_attempt_s", std::max(0.0, nextAttempt_ - monotonic())}};
  }
  j["events"] = nlohmann::json::array();
  std::vector<ArmEvent> events = current_ ? current_->events() : std::vector<ArmEvent>(recent_.begin(), recent_.end());
  const std::size_t first = events.size() > 20 ? events.size() - 20 : 0;
  for (std::size_t i = first; i < events.size(); ++i) j["events"].push_back(toJson(events[i], &config_));
  j["warnings"] = nlohmann::json::array();
  if (!latencyWarning_.empty()) j["warnings"].push_back(latencyWarning_);
  if (echo_) j["warnings"].push_back("the adapter echoes what it sends; its echo is skipped");
  j["echo"] = echo_;
  j["latency_timer_ms"] = latencyTimerMs_ >= 0 ? nlohmann::json(latencyTimerMs_) : nlohmann::json(nullptr);
  j["hint"] = hint_.empty() ? nlohmann::json(nullptr) : nlohmann::json(hint_);
  j["last_estop"] = lastEstopBy_.empty() ? nlohmann::json(nullptr)
                                         : nlohmann::json{{"by", lastEstopBy_}, {"at", lastEstopAt_}};
  return j;
}

}  // namespace rl::hw
