// labd's side of the driver process (driver.hpp): spawning it, the control
// requests, and the plant of a run over the lease socket.
#include "driver_wire.hpp"

#include "robustlab/hardware/driver.hpp"
#include "robustlab/hardware/port_lock.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <thread>

namespace rl::hw {

namespace {

using nlohmann::json;

double monotonic() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// Waits up to `timeout` s for a message; −1 on EOF/error, 0 on timeout.
long recvTimed(int fd, wire::Buffer& b, double timeout) noexcept {
  const double end = monotonic() + timeout;
  for (;;) {
    const double left = end - monotonic();
    if (left <= 0) return 0;
    struct pollfd p {fd, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left * 1000) + 1);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return -1;
    if (r == 0) continue;
    const ssize_t n = ::recv(fd, b.bytes.data(), b.bytes.size(), MSG_DONTWAIT);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) return -1;
    b.size = static_cast<std::size_t>(n);
    b.pos = 0;
    return n;
  }
}

// Receives the reply with sequence number `seq` (older replies of requests
// that timed out are dropped).
long recvReply(int fd, wire::Buffer& b, std::uint32_t seq, double timeout) noexcept {
  const double end = monotonic() + timeout;
  for (;;) {
    const long r = recvTimed(fd, b, std::max(0.0, end - monotonic()));
    if (r <= 0) return r;
    b.get<std::uint8_t>();
    if (b.get<std::uint32_t>() == seq) return r;
  }
}

void sendJson(int fd, wire::Buffer& b, wire::Type t, std::uint32_t seq, const json& j) {
  b.begin(t, seq);
  const std::string s = j.dump(-1, ' ', false, json::error_handler_t::replace);
  b.put(s.data(), s.size());
  if (!wire::send(fd, b)) throw HardwareError("the hardware driver is not running");
}

json parseReply(const wire::Buffer& b) {
  json j = json::parse(b.rest(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw HardwareError("the hardware driver sent a malformed reply");
  return j;
}

const char* driverGone() noexcept {
  static const char* const cause = faultCause(
      faultCauseIndex("the hardware driver stopped answering: the run is stopped (the driver switches torque off)"));
  return cause;
}

}  // namespace

// The run's plant on the other side of the lease socket. step() sends the
// command and waits for the readings: no allocation, no lock.
class DriverPlant final : public HardwarePlant {
 public:
  DriverPlant(DriverHardwareBackend& owner, int fd, int dof, std::vector<std::string> names, sim::Vec limits,
              double Ts, double replyTimeout)
      : owner_(owner), fd_(fd), n_(dof), names_(std::move(names)), Ts_(Ts), replyTimeout_(replyTimeout),
        q_(sim::Vec::Zero(dof)), qd_(sim::Vec::Zero(dof)), applied_(sim::Vec::Zero(dof)), limit_(std::move(limits)),
        in_(std::make_unique<wire::Buffer>()), out_(std::make_unique<wire::Buffer>()) {
    stats_.dof = dof;
  }
  ~DriverPlant() override {
    try {
      sendJson(fd_, *out_, wire::release, ++seq_, json::object());
      recvReply(fd_, *in_, seq_, replyTimeout_);
    } catch (const std::exception&) {
    }
    owner_.leaseEnded();
  }

  int dof() const override { return n_; }
  std::vector<std::string> jointNames() const override { return names_; }
  double controlPeriod() const override { return Ts_; }
  double time() const override { return t_; }
  const sim::Vec& q() const override { return q_; }
  const sim::Vec& qd() const override { return qd_; }
  const sim::Vec& appliedTorque() const override { return applied_; }
  const sim::Vec& torqueLimit() const override { return limit_; }

  void beginApproach(sim::CVecRef q0) override {
    std::vector<double> v(q0.data(), q0.data() + q0.size());
    jsonRequest(wire::approach_begin, {{"q0", v}}, replyTimeout_);
  }

  ApproachStatus approachStep() noexcept override {
    ApproachStatus s;
    out_->begin(wire::approach_step, ++seq_);
    if (!wire::send(fd_, *out_) || recvReply(fd_, *in_, seq_, replyTimeout_) <= 0) {
      gone_ = true;
      s.failed = true;
      return s;
    }
    s.done = in_->get<std::uint8_t>() != 0;
    s.failed = in_->get<std::uint8_t>() != 0;
    s.progress = in_->get<double>();
    s.distance = in_->get<double>();
    s.joint = in_->get<std::int32_t>();
    takeEvents();
    return s;
  }

  void start() override { jsonRequest(wire::start, json::object(), replyTimeout_); }

  sim::PlantStepResult step(sim::CVecRef command) noexcept override {
    if (gone_) return {sim::PlantStatus::fault, driverGone()};
    out_->begin(wire::step, ++seq_);
    for (int i = 0; i < n_; ++i) out_->put(command[i]);
    if (!wire::send(fd_, *out_) || recvReply(fd_, *in_, seq_, replyTimeout_ + 10 * Ts_) <= 0) {
      gone_ = true;
      return {sim::PlantStatus::fault, driverGone()};
    }
    const auto status = static_cast<sim::PlantStatus>(in_->get<std::uint8_t>());
    const auto cause = in_->get<std::int16_t>();
    t_ = in_->get<double>();
    if (in_->pos + sizeof(double) * 3 * static_cast<std::size_t>(n_) <= in_->size) {
      for (int i = 0; i < n_; ++i) q_[i] = in_->get<double>();
      for (int i = 0; i < n_; ++i) qd_[i] = in_->get<double>();
      for (int i = 0; i < n_; ++i) applied_[i] = in_->get<double>();
    }
    takeEvents();
    if (status == sim::PlantStatus::ok) return {};
    return {status, faultCause(cause)};
  }

  std::size_t pollEvents(std::span<sim::PlantEvent> out) noexcept override {
    std::size_t k = 0;
    while (polled_ < received_ && k < out.size()) {
      out[k++] = toPlantEvent(events_[polled_++ % events_.size()]);
    }
    return k;
  }

  void finishRun() noexcept override {
    try {
      const json j = jsonRequest(wire::finish, json::object(), replyTimeout_);
      if (recvReply(fd_, *in_, seq_, replyTimeout_) > 0) takeEvents();
      if (j.contains("stats")) {
        const auto& s = j["stats"];
        stats_.steps = s.value("steps", 0LL);
        stats_.overruns = s.value("overruns", 0LL);
        int i = 0;
        for (const auto& a : s["joints"]) {
          if (i >= kMaxJoints) break;
          auto& js = stats_.joints[static_cast<std::size_t>(i++)];
          js.saturated = a.at(0);
          js.torqueClipped = a.at(1);
          js.positionClamped = a.at(2);
          js.speedLimited = a.at(3);
          js.invalid = a.at(4);
          js.readFailures = a.at(5);
          js.retries = a.at(6);
        }
      }
      estopped_ = j.value("estopped", false);
    } catch (const std::exception&) {
      gone_ = true;
    }
  }
  RunStats stats() const override { return stats_; }
  bool estopped() const override { return estopped_; }

 private:
  json jsonRequest(wire::Type t, const json& body, double timeout) {
    sendJson(fd_, *out_, t, ++seq_, body);
    if (recvReply(fd_, *in_, seq_, timeout) <= 0) {
      gone_ = true;
      throw HardwareError("the hardware driver did not answer");
    }
    json j = parseReply(*in_);
    if (!j.value("ok", false)) throw HardwareError(j.value("error", std::string("the hardware driver refused")));
    return j;
  }
  void takeEvents() noexcept {
    const auto n = in_->get<std::uint8_t>();
    for (int k = 0; k < n && !in_->overflow; ++k) events_[received_++ % events_.size()] = wire::getEvent(*in_);
    if (received_ - polled_ > events_.size()) polled_ = received_ - events_.size();
  }

  DriverHardwareBackend& owner_;
  int fd_;
  int n_;
  std::vector<std::string> names_;
  double Ts_, replyTimeout_;
  double t_ = 0;
  sim::Vec q_, qd_, applied_, limit_;
  std::unique_ptr<wire::Buffer> in_, out_;
  std::uint32_t seq_ = 0;
  bool gone_ = false;
  std::array<ArmEvent, 1024> events_{};
  std::size_t received_ = 0, polled_ = 0;
  RunStats stats_;
  bool estopped_ = false;
};

DriverHardwareBackend::DriverHardwareBackend(std::string port, ArmConfig config, DriverOptions options)
    : port_(std::move(port)), config_(std::move(config)), options_(std::move(options)) {
  config_.validate();
  if (options_.owner.empty()) options_.owner = "labd (pid " + std::to_string(getpid()) + ")";
  std::lock_guard<std::mutex> lock(controlMutex_);
  spawn();
}

DriverHardwareBackend::~DriverHardwareBackend() {
  std::lock_guard<std::mutex> lock(controlMutex_);
  const pid_t pid = pid_.load();
  if (pid > 0 && control_ >= 0) {
    try {
      auto b = std::make_unique<wire::Buffer>();
      sendJson(control_, *b, wire::json, 0xFFFFFFFFu, {{"op", "shutdown"}});
      recvReply(control_, *b, 0xFFFFFFFFu, 3.0);
    } catch (const std::exception&) {
    }
  }
  if (control_ >= 0) ::close(control_);
  if (step_ >= 0) ::close(step_);
  control_ = step_ = -1;
  // The driver exits once torque is off (it has its own deadline).
  for (int k = 0; pid > 0 && k < 300; ++k) {
    if (waitpid(pid, nullptr, WNOHANG) == pid) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (pid > 0) {
    ::kill(pid, SIGTERM);
    waitpid(pid, nullptr, 0);
  }
}

void DriverHardwareBackend::spawn() const {
  if (step_ >= 0) ::close(step_);
  step_ = -1;
  int c[2], s[2];
  if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, c) != 0 ||
      socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, s) != 0)
    throw HardwareError(std::string("cannot create the driver's sockets: ") + std::strerror(errno));
  // Everything the child needs, prepared before fork (only async-signal-safe calls after it).
  std::vector<std::string> args = {options_.executable};
  for (const auto& a : options_.args) args.push_back(a);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    for (int fd : {c[0], c[1], s[0], s[1]}) ::close(fd);
    throw HardwareError(std::string("cannot start the hardware driver: ") + std::strerror(errno));
  }
  if (pid == 0) {
    // A session of its own: a Ctrl-C meant for labd does not reach it (labd
    // asks it to stop, or it sees labd go).
    setsid();
    const int cc = fcntl(c[1], F_DUPFD, 100), ss = fcntl(s[1], F_DUPFD, 100);
    if (cc < 0 || ss < 0 || dup2(cc, 3) < 0 || dup2(ss, 4) < 0) _exit(126);
    // Nothing else of labd's (its listening socket, the database) is inherited.
    syscall(SYS_close_range, 5u, ~0u, 0u);
    execv(argv[0], argv.data());
    _exit(127);
  }
  ::close(c[1]);
  ::close(s[1]);
  control_ = c[0];
  step_ = s[0];
  pid_.store(pid);
  downReason_.clear();
  json req = {{"op", "open"},
              {"port", port_},
              {"config", config_.toJson()},
              {"owner", options_.owner},
              {"latency_margin_ms", options_.latencyMarginMs},
              {"usb_latency_ms", options_.usbLatencyMs},
              {"retries", options_.retries}};
  auto b = std::make_unique<wire::Buffer>();
  json reply;
  try {
    sendJson(control_, *b, wire::json, 1, req);
    const long r = recvReply(control_, *b, 1, std::max(10.0, options_.replyTimeout));
    if (r <= 0) throw HardwareError("the hardware driver (" + options_.executable + ") did not start");
    reply = parseReply(*b);
  } catch (const HardwareError&) {
    reapLocked();
    if (step_ >= 0) ::close(step_);
    step_ = -1;
    throw;
  }
  if (!reply.value("ok", false)) {
    reapLocked();
    if (step_ >= 0) ::close(step_);
    step_ = -1;
    throw HardwareError(reply.value("error", std::string("the hardware driver could not open ") + port_));
  }
}

// Closes the control socket and collects a driver that is exiting. The lease
// socket stays open while a run's plant holds it (it sees the driver gone).
void DriverHardwareBackend::reapLocked() const noexcept {
  if (control_ >= 0) ::close(control_);
  control_ = -1;
  bool leased;
  {
    std::lock_guard<std::mutex> l(leaseMutex_);
    leased = leased_;
  }
  if (!leased && step_ >= 0) {
    ::close(step_);
    step_ = -1;
  }
  const pid_t pid = pid_.exchange(-1);
  if (pid <= 0) return;
  for (int k = 0; k < 300; ++k) {
    if (waitpid(pid, nullptr, WNOHANG) == pid) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
}

bool DriverHardwareBackend::driverAlive() const {
  const pid_t pid = pid_.load();
  return pid > 0 && waitpid(pid, nullptr, WNOHANG) == 0;
}

bool DriverHardwareBackend::ensureDriverLocked() const {
  if (control_ >= 0 && driverAlive()) return true;
  if (control_ >= 0) {
    downReason_ = "the hardware driver exited";
    reapLocked();
    nextSpawn_ = monotonic() + spawnBackoff_;
  }
  {
    std::lock_guard<std::mutex> l(leaseMutex_);
    if (leased_) return false;  // the run's plant still holds the old socket: after it ends
  }
  if (monotonic() < nextSpawn_) return false;
  try {
    spawn();
    spawnBackoff_ = 1.0;
    return true;
  } catch (const std::exception& e) {
    downReason_ = e.what();
    spawnBackoff_ = std::min(10.0, spawnBackoff_ * 2);
    nextSpawn_ = monotonic() + spawnBackoff_;
    return false;
  }
}

json DriverHardwareBackend::request(const json& req, double timeout) const {
  if (!ensureDriverLocked())
    throw HardwareError("the hardware driver is not running (" + downReason_ + "); labd restarts it by itself");
  static std::atomic<std::uint32_t> seq{100};
  const std::uint32_t id = ++seq;
  auto b = std::make_unique<wire::Buffer>();
  sendJson(control_, *b, wire::json, id, req);
  const long r = recvReply(control_, *b, id, timeout);
  if (r < 0) {
    downReason_ = "the hardware driver exited";
    throw HardwareError("the hardware driver exited");
  }
  if (r == 0) throw HardwareError("the hardware driver did not answer in time");
  return parseReply(*b);
}

std::unique_ptr<HardwarePlant> DriverHardwareBackend::lease(const std::string& runId, sim::CommandKind command,
                                                            double controlPeriod) {
  {
    std::lock_guard<std::mutex> l(leaseMutex_);
    if (leased_)
      throw HardwareBusy("the hardware is in use by run '" + owner_ + "'; only one run owns the arm at a time");
  }
  int fd;
  {
    std::lock_guard<std::mutex> lock(controlMutex_);
    if (!ensureDriverLocked())
      throw HardwareError("the hardware driver is not running (" + downReason_ + "); labd restarts it by itself");
    fd = step_;
  }
  std::lock_guard<std::mutex> l(leaseMutex_);
  if (leased_) throw HardwareBusy("the hardware is in use by run '" + owner_ + "'; only one run owns the arm at a time");
  auto b = std::make_unique<wire::Buffer>();
  static std::atomic<std::uint32_t> seq{1u << 30};
  const std::uint32_t id = ++seq;
  sendJson(fd, *b, wire::lease, id,
           {{"run", runId}, {"command", command == sim::CommandKind::position ? "position" : "torque"}, {"Ts", controlPeriod}});
  if (recvReply(fd, *b, id, std::max(10.0, options_.replyTimeout)) <= 0)
    throw HardwareError("the hardware driver did not answer the lease");
  const json j = parseReply(*b);
  if (!j.value("ok", false)) {
    const std::string msg = j.value("error", std::string("the hardware driver refused the lease"));
    if (j.value("busy", false)) throw HardwareBusy(msg);
    throw HardwareError(msg);
  }
  const int dof = j.value("dof", 0);
  const auto lim = j.value("limits", std::vector<double>{});
  sim::Vec limits = sim::Vec::Zero(dof);
  for (int i = 0; i < dof && i < static_cast<int>(lim.size()); ++i) limits[i] = lim[static_cast<std::size_t>(i)];
  leased_ = true;
  owner_ = runId.empty() ? "unnamed" : runId;
  return std::make_unique<DriverPlant>(*this, fd, dof, j.value("names", std::vector<std::string>{}), limits,
                                       controlPeriod, options_.replyTimeout);
}

void DriverHardwareBackend::leaseEnded() {
  std::lock_guard<std::mutex> lock(controlMutex_);
  std::lock_guard<std::mutex> l(leaseMutex_);
  leased_ = false;
  owner_.clear();
  if (control_ < 0 && step_ >= 0) {  // the driver died during the lease
    ::close(step_);
    step_ = -1;
  }
}

bool DriverHardwareBackend::busy() const {
  std::lock_guard<std::mutex> l(leaseMutex_);
  return leased_;
}

std::string DriverHardwareBackend::owner() const {
  std::lock_guard<std::mutex> l(leaseMutex_);
  return owner_;
}

void DriverHardwareBackend::emergencyStop(const std::string& who) noexcept {
  std::lock_guard<std::mutex> lock(controlMutex_);
  try {
    request({{"op", "estop"}, {"by", who}}, options_.replyTimeout);
  } catch (const std::exception&) {
    // The driver is gone: it switched torque off when it lost labd or was
    // stopped; a driver killed outright cannot be reached (power-cut e-stop).
  }
}

void DriverHardwareBackend::clientDisconnected() noexcept {
  std::lock_guard<std::mutex> lock(controlMutex_);
  try {
    request({{"op", "client"}, {"connected", false}}, options_.replyTimeout);
  } catch (const std::exception&) {
  }
}

void DriverHardwareBackend::clientReconnected() noexcept {
  std::lock_guard<std::mutex> lock(controlMutex_);
  try {
    request({{"op", "client"}, {"connected", true}}, options_.replyTimeout);
  } catch (const std::exception&) {
  }
}

nlohmann::json DriverHardwareBackend::status() const {
  std::lock_guard<std::mutex> lock(controlMutex_);
  json s;
  try {
    const json r = request({{"op", "status"}}, options_.replyTimeout);
    s = r.value("status", json::object());
  } catch (const std::exception& e) {
    // Nothing is known about the servos: say so, never guess "torque off".
    s = {{"backend", "hardware"}, {"port", port_}, {"arm", config_.name}, {"state", "driver_down"},
         {"torque_off", false}, {"holding", false}, {"phase", nullptr}, {"events", json::array()},
         {"health", toJson(BusHealth{})}, {"error", e.what()}};
    json t = json::array();
    for (int i = 0; i < config_.dof(); ++i) t.push_back("unknown");
    s["torque"] = t;
  }
  {
    std::lock_guard<std::mutex> l(leaseMutex_);
    s["owner"] = owner_.empty() ? json(nullptr) : json(owner_);
  }
  s["driver"] = {{"pid", pid_.load()}, {"process", "separate"}};
  return s;
}

}  // namespace rl::hw
