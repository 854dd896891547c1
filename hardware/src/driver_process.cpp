// The driver process (driver.hpp): a LocalHardwareBackend served over the
// control and lease sockets; safe state when labd goes away.
#include "driver_wire.hpp"

#include "robustlab/hardware/driver.hpp"
#include "robustlab/hardware/local_backend.hpp"
#include "robustlab/hardware/port_lock.hpp"
#include "robustlab/hardware/realtime.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <csignal>
#include <iostream>
#include <memory>
#include <thread>

namespace rl::hw {

namespace {

using nlohmann::json;

long recvMessage(int fd, wire::Buffer& b) noexcept {
  for (;;) {
    const ssize_t r = ::recv(fd, b.bytes.data(), b.bytes.size(), 0);
    if (r < 0 && errno == EINTR) continue;
    b.size = r > 0 ? static_cast<std::size_t>(r) : 0;
    b.pos = 0;
    return r;
  }
}

json errorJson(const std::exception& e) {
  json j = {{"ok", false}, {"error", e.what()}};
  if (dynamic_cast<const HardwareBusy*>(&e)) j["busy"] = true;
  if (dynamic_cast<const PortInUse*>(&e)) j["port_in_use"] = true;
  return j;
}

void replyJson(int fd, wire::Buffer& out, std::uint32_t seq, const json& j) {
  out.begin(wire::json, seq);
  const std::string s = j.dump(-1, ' ', false, json::error_handler_t::replace);
  out.put(s.data(), s.size());
  wire::send(fd, out);
}

struct Driver {
  int control = -1, lease = -1;
  int wake = -1;  // eventfd: the lease thread saw labd go
  std::unique_ptr<LocalHardwareBackend> backend;
  std::atomic<bool> hostGone{false};
  std::atomic<bool> shuttingDown{false};

  // The lease thread: owns the run's plant.
  void leaseLoop() {
    auto in = std::make_unique<wire::Buffer>();
    auto out = std::make_unique<wire::Buffer>();
    std::unique_ptr<HardwarePlant> plant;
    std::size_t cursor = 0;
    std::array<ArmEvent, wire::kMaxEventsPerReply> ev{};
    sim::Vec cmd;
    auto putEvents = [&] {
      const std::size_t n = plant ? plant->eventsFrom(cursor, ev) : 0;
      out->put(static_cast<std::uint8_t>(n));
      for (std::size_t i = 0; i < n; ++i) wire::putEvent(*out, ev[i]);
    };
    for (;;) {
      const long r = recvMessage(lease, *in);
      if (r <= 0) break;  // labd is gone (or shut the socket)
      const auto type = in->get<std::uint8_t>();
      const auto seq = in->get<std::uint32_t>();
      try {
        switch (type) {
          case wire::lease: {
            const json req = json::parse(in->rest());
            const auto kind = req.at("command").get<std::string>() == "position" ? sim::CommandKind::position
                                                                                  : sim::CommandKind::torque;
            plant.reset();
            plant = backend->lease(req.at("run").get<std::string>(), kind, req.at("Ts").get<double>());
            cursor = 0;
            cmd = sim::Vec::Zero(plant->dof());
            json limits = json::array();
            for (int i = 0; i < plant->dof(); ++i) limits.push_back(plant->torqueLimit()[i]);
            replyJson(lease, *out, seq, {{"ok", true}, {"dof", plant->dof()}, {"names", plant->jointNames()},
                                         {"limits", limits}});
            break;
          }
          case wire::approach_begin: {
            if (!plant) throw HardwareError("no lease");
            const json req = json::parse(in->rest());
            const auto v = req.at("q0").get<std::vector<double>>();
            plant->beginApproach(Eigen::Map<const sim::Vec>(v.data(), static_cast<Eigen::Index>(v.size())));
            replyJson(lease, *out, seq, {{"ok", true}});
            break;
          }
          case wire::approach_step: {
            ApproachStatus s;
            if (plant) s = plant->approachStep();
            else s.failed = true;
            out->begin(wire::approach_step, seq);
            out->put(static_cast<std::uint8_t>(s.done));
            out->put(static_cast<std::uint8_t>(s.failed));
            out->put(s.progress);
            out->put(s.distance);
            out->put(static_cast<std::int32_t>(s.joint));
            putEvents();
            wire::send(lease, *out);
            break;
          }
          case wire::start: {
            if (!plant) throw HardwareError("no lease");
            plant->start();
            replyJson(lease, *out, seq, {{"ok", true}});
            break;
          }
          case wire::step: {
            out->begin(wire::step, seq);
            if (!plant) {
              out->put(static_cast<std::uint8_t>(sim::PlantStatus::fault));
              out->put(static_cast<std::int16_t>(faultCauseIndex("the plant was released")));
              out->put(0.0);
              out->put(static_cast<std::uint8_t>(0));
              wire::send(lease, *out);
              break;
            }
            const int n = plant->dof();
            for (int i = 0; i < n; ++i) cmd[i] = in->get<double>();
            const auto res = plant->step(cmd);
            out->put(static_cast<std::uint8_t>(res.status));
            out->put(static_cast<std::int16_t>(res.status == sim::PlantStatus::ok ? -1 : faultCauseIndex(res.cause)));
            out->put(plant->time());
            for (int i = 0; i < n; ++i) out->put(plant->q()[i]);
            for (int i = 0; i < n; ++i) out->put(plant->qd()[i]);
            for (int i = 0; i < n; ++i) out->put(plant->appliedTorque()[i]);
            putEvents();
            wire::send(lease, *out);
            break;
          }
          case wire::finish: {
            json j = {{"ok", true}};
            if (plant) {
              plant->finishRun();
              const RunStats st = plant->stats();
              json joints = json::array();
              for (int i = 0; i < st.dof; ++i) {
                const auto& s = st.joints[static_cast<std::size_t>(i)];
                joints.push_back({s.saturated, s.torqueClipped, s.positionClamped, s.speedLimited, s.invalid,
                                  s.readFailures, s.retries});
              }
              j["stats"] = {{"steps", st.steps}, {"overruns", st.overruns}, {"joints", joints}};
              j["estopped"] = plant->estopped();
            }
            // The events of the closed episodes follow in a binary reply.
            replyJson(lease, *out, seq, j);
            out->begin(wire::finish, seq);
            putEvents();
            wire::send(lease, *out);
            break;
          }
          case wire::release: {
            plant.reset();  // torque off (read back), the arm given back
            replyJson(lease, *out, seq, {{"ok", true}});
            break;
          }
          default:
            replyJson(lease, *out, seq, {{"ok", false}, {"error", "unknown lease request"}});
        }
      } catch (const std::exception& e) {
        replyJson(lease, *out, seq, errorJson(e));
      }
    }
    // labd is gone: the main thread brings the arm to a safe state; the plant
    // (if any) is destroyed here afterwards.
    if (!shuttingDown.load()) {
      hostGone.store(true);
      const std::uint64_t one = 1;
      [[maybe_unused]] auto w = ::write(wake, &one, sizeof one);
    }
    while (!shuttingDown.load()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    plant.reset();
  }

  json handleControl(const json& req) {
    const std::string op = req.value("op", "");
    if (op == "status") {
      json s = backend->status();
      s["driver_pid"] = static_cast<long>(getpid());
      return {{"ok", true}, {"status", s}};
    }
    if (op == "estop") {
      backend->emergencyStop(req.value("by", std::string("unknown")));
      return {{"ok", true}};
    }
    if (op == "client") {
      if (req.value("connected", true)) backend->clientReconnected();
      else backend->clientDisconnected();
      return {{"ok", true}};
    }
    return {{"ok", false}, {"error", "unknown control request '" + op + "'"}};
  }

  // Opens the backend from the first control message.
  bool open(wire::Buffer& in, wire::Buffer& out) {
    if (recvMessage(control, in) <= 0) return false;
    in.get<std::uint8_t>();
    const auto seq = in.get<std::uint32_t>();
    try {
      const json req = json::parse(in.rest());
      if (req.value("op", "") != "open") throw HardwareError("the first request must be 'open'");
      LocalBackendOptions o;
      o.bus.latencyMargin = std::chrono::microseconds(static_cast<long long>(req.value("latency_margin_ms", 5.0) * 1000));
      o.bus.retries = req.value("retries", 2);
      o.usbLatencyMs = req.value("usb_latency_ms", -1.0);
      o.serial.owner = req.value("owner", std::string());
      backend = std::make_unique<LocalHardwareBackend>(req.at("port").get<std::string>(),
                                                       ArmConfig::fromJson(req.at("config")), o);
      json s = backend->status();
      s["driver_pid"] = static_cast<long>(getpid());
      replyJson(control, out, seq, {{"ok", true}, {"status", s}});
      return true;
    } catch (const std::exception& e) {
      replyJson(control, out, seq, errorJson(e));
      return false;
    }
  }
};

}  // namespace

int runDriverProcess(int controlFd, int leaseFd) {
  // Signals: SIGTERM/SIGINT/SIGHUP/SIGQUIT end the driver the orderly way
  // (torque off, read back); SIGPIPE never kills it.
  std::signal(SIGPIPE, SIG_IGN);
  sigset_t set;
  sigemptyset(&set);
  for (int s : {SIGTERM, SIGINT, SIGHUP, SIGQUIT}) sigaddset(&set, s);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  const int sigfd = signalfd(-1, &set, SFD_CLOEXEC);
  // The bus thread and the supervisor: real-time priority when allowed.
  if (const std::string rt = requestRealtime(kDriverPriority); !rt.empty()) std::cerr << "hw-driver: " << rt << std::endl;
  Driver d;
  d.control = controlFd;
  d.lease = leaseFd;
  d.wake = eventfd(0, EFD_CLOEXEC);
  auto in = std::make_unique<wire::Buffer>();
  auto out = std::make_unique<wire::Buffer>();
  if (!d.open(*in, *out)) return 3;
  std::thread leaseThread([&d] { d.leaseLoop(); });
  bool hostLost = false;
  for (;;) {
    struct pollfd p[3] = {{controlFd, POLLIN, 0}, {d.wake, POLLIN, 0}, {sigfd, POLLIN, 0}};
    const int r = ::poll(p, 3, -1);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      hostLost = true;
      break;
    }
    if (p[2].revents & POLLIN) break;  // asked to stop: orderly
    if (p[1].revents & POLLIN) {
      hostLost = true;
      break;
    }
    if (p[0].revents & (POLLIN | POLLHUP | POLLERR)) {
      if (recvMessage(controlFd, *in) <= 0) {
        hostLost = true;
        break;
      }
      in->get<std::uint8_t>();
      const auto seq = in->get<std::uint32_t>();
      json req = json::parse(in->rest(), nullptr, false);
      if (req.is_discarded()) {
        replyJson(controlFd, *out, seq, {{"ok", false}, {"error", "not JSON"}});
        continue;
      }
      if (req.value("op", "") == "shutdown") {
        const bool off = d.backend->torqueOffNow();
        replyJson(controlFd, *out, seq, {{"ok", true}, {"torque_off", off}});
        break;
      }
      try {
        replyJson(controlFd, *out, seq, d.handleControl(req));
      } catch (const std::exception& e) {
        replyJson(controlFd, *out, seq, errorJson(e));
      }
    }
  }
  bool off = false;
  if (hostLost) {
    std::cerr << "hw-driver: lost labd: holding, then torque off" << std::endl;
    off = d.backend->hostLost();
  } else {
    off = d.backend->torqueOffNow();
  }
  // Wake the lease thread (blocked in recv) and let it destroy the plant.
  d.shuttingDown.store(true);
  ::shutdown(leaseFd, SHUT_RDWR);
  leaseThread.join();
  d.backend.reset();  // torque off once more, the port and its lock released
  std::cerr << "hw-driver: torque " << (off ? "off (read back)" : "off NOT confirmed") << "; exiting" << std::endl;
  return off ? 0 : 4;
}

}  // namespace rl::hw
