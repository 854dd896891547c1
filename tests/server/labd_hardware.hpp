// Helpers of labd's hardware tests: `labctl hw emulate` as a subprocess, a
// fresh temporary directory per test, polling, and reading the servos back
// over the emulator's link once nobody else holds it.
#pragma once

#include "../support/run_command.hpp"
#include "labd_client.hpp"

#include "robustlab/hardware/bus.hpp"
#include "robustlab/hardware/port_lock.hpp"
#include "robustlab/hardware/torque.hpp"

#include <fcntl.h>
#include <sys/resource.h>

#include <array>
#include <functional>
#include <optional>

namespace labd_test {

// A fresh directory for one test's links and databases (never a fixed path).
inline std::filesystem::path freshDir(const std::string& name) {
  std::string tmpl = (std::filesystem::temp_directory_path() / ("labd-hw-" + name + "-XXXXXX")).string();
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  return tmpl;
}

// `labctl hw emulate --link LINK --arm cool3 --baud 1000000 [extra…]` as a
// subprocess; interrupted (then killed) at destruction.
class Emulator {
 public:
  explicit Emulator(const std::filesystem::path& link, std::vector<std::string> extra = {}) : link_(link) {
    std::filesystem::remove(link_);
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      const int devnull = open("/dev/null", O_WRONLY);
      if (devnull >= 0) dup2(devnull, STDOUT_FILENO);
      std::vector<std::string> args = {LABCTL_PATH, "hw", "emulate", "--link", link_.string(), "--arm", "cool3"};
      bool baud = false;
      for (const auto& e : extra) baud = baud || e == "--baud" || e == "--factory";
      if (!baud) {
        args.push_back("--baud");
        args.push_back("1000000");
      }
      for (auto& e : extra) args.push_back(e);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(LABCTL_PATH, argv.data());
      _exit(127);
    }
    for (int i = 0; i < 500 && !std::filesystem::exists(link_); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (!std::filesystem::exists(link_)) {
      stop();
      throw std::runtime_error("the emulator did not create " + link_.string());
    }
  }
  ~Emulator() { stop(); }
  const std::filesystem::path& link() const { return link_; }
  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGINT);
    for (int i = 0; i < 100; ++i) {
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ::kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  std::filesystem::path link_;
  pid_t pid_ = -1;
};

inline bool eventually(const std::function<bool()>& pred, double seconds = 15) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}

// Polls GET /api/hardware until the arm has no owner.
inline json waitReleased(unsigned short port, double seconds = 15) {
  json j;
  eventually([&] {
    j = get(port, "/api/hardware").j();
    return j.contains("owner") && j["owner"].is_null();
  }, seconds);
  return j;
}

// Reads TORQUE_ENABLE back from servos 1..3 over `link` (the port must be free).
inline std::optional<std::array<rl::hw::TorqueState, 3>> readTorqueBack(const std::filesystem::path& link) {
  try {
    rl::hw::SerialPort port(link.string(), 1'000'000);
    rl::hw::BusConfig bc;
    bc.latencyMargin = std::chrono::milliseconds(30);
    bc.retries = 3;
    rl::hw::Bus bus(port, bc);
    std::array<rl::hw::TorqueState, 3> st{};
    const std::uint8_t ids[3] = {1, 2, 3};
    rl::hw::readTorque(bus, ids, st);
    return st;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// Runs `labctl args…`; returns {exit code, output}.
inline std::pair<int, std::string> labctl(const std::vector<std::string>& args) {
  return rl::test::runCommand(LABCTL_PATH, args);
}

// The run's event list (GET /api/runs/{id}).
inline std::vector<json> eventsOfType(const json& run, const std::string& type) {
  std::vector<json> out;
  for (const auto& e : run.value("events", json::array()))
    if (e.value("type", "") == type) out.push_back(e);
  return out;
}

}  // namespace labd_test
