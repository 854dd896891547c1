// Hardware sessions on the one arm (docs/api.md, "Hardware sessions"): the
// calendar's rules, the limits a hardware run may set per role, and the
// supervisor that ends a run safely when its driver's slot is over.
//
//   - Instructors publish slots (db/bookings.hpp); students book, cancel or
//     queue for the next free slot; only the holder of the slot under way may
//     start a hardware run (the permission table's holds_slot condition).
//   - The supervisor ticks once a second: queued users get free slots; when the
//     run on the arm may no longer drive (its owner's slot ended, another holds
//     the slot under way) the arm holds (the backend's client-gone path: hold at
//     once, torque off after its deadline) and the run is stopped, which gives
//     the lease back with torque off; the next holder is told through
//     GET /api/hardware ("session.you.holds_slot") and the audit log.
//   - Limits per role (--hardware-limits FILE): longest duration, gain ranges,
//     a torque limit (commands saturate) and a speed limit (the run fails and
//     the arm is released torque-off when a joint goes faster).
#pragma once

#include "robustlab/db/accounts.hpp"
#include "robustlab/server/api.hpp"
#include "robustlab/server/permissions.hpp"
#include "robustlab/sim/plant.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

namespace rl::server {

class Access;

struct HardwareLimits {
  double maxDuration = 0;  // s; 0: none (students are bounded by their slot too)
  double torqueLimit = 0;  // N·m on each joint; 0: the arm's own
  double speedLimit = 0;   // rad/s on each joint; 0: the arm's own
  std::map<std::string, std::pair<double, double>> params;  // gain ranges [lo, hi], every component
};

struct HardwarePolicy {
  std::map<db::Role, HardwareLimits> byRole;
  const HardwareLimits& of(db::Role r) const;
  // {"student": {"max_duration": 120, "torque_limit": 1.5, "speed_limit": 2, "params": {"k": [0, 50]}}, ...}
  // Throws std::runtime_error naming the file and the bad entry.
  static HardwarePolicy load(const std::filesystem::path& file);
  static HardwarePolicy defaults();  // students: 300 s at most; no other limits
  nlohmann::json toJson() const;
};

// The leased arm with a role's limits on top: torque commands saturate at
// torqueLimit; a joint faster than speedLimit ends the run (PlantStatus::fault,
// the lease is then given back with torque off). No limit set: the arm itself.
std::unique_ptr<sim::Plant> limitPlant(std::unique_ptr<sim::Plant> arm, const HardwareLimits& limits,
                                       sim::CommandKind command);

class ArmSchedule {
 public:
  ArmSchedule(ApiServices& svc, Access& access, HardwarePolicy policy);
  ~ArmSchedule();
  ArmSchedule(const ArmSchedule&) = delete;
  ArmSchedule& operator=(const ArmSchedule&) = delete;

  // Becomes svc.schedule and starts the supervisor thread.
  void install(Api& api);
  // One supervisor step (the thread calls it every second; tests may call it).
  void tick(double now);

  const HardwarePolicy& policy() const { return policy_; }
  // The limits for the asker (none in single-user mode).
  const HardwareLimits* limitsFor(const Principal& p) const;
  // Checks a hardware run the asker wants to start: duration (their limit and
  // the end of their slot) and gains; throws ApiError 400 naming the bound.
  void checkStart(const Principal& p, double duration, const nlohmann::json& params) const;
  // Checks gain changes on a hardware run.
  void checkGains(const Principal& p, const nlohmann::json& applied) const;

  // The "session" member of GET /api/hardware for this asker: driver, slot,
  // time left, watchers, the next holder, what the asker may do.
  nlohmann::json status(const RouteContext& ctx) const;

  // Most users a slot may hold at once (current and future), per student.
  static constexpr int kMaxBookings = 2;

 private:
  void loop();
  void stopSafely(long long runId, const std::string& why);

  ApiServices& svc_;
  Access& access_;
  HardwarePolicy policy_;
  long long lastSlot_ = 0;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace rl::server
