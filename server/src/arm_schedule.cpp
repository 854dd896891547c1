#include "robustlab/server/arm_schedule.hpp"

#include "handler_util.hpp"

#include "robustlab/db/bookings.hpp"
#include "robustlab/hardware/backend.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/server/access.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <thread>
#include <cmath>
#include <fstream>
#include <iostream>
#include <strings.h>

namespace rl::server {

using nlohmann::json;

namespace {

// The arm with the asker's role limits on top of the arm's own (which saturate
// and report their episodes below, in the hardware layer): a torque command
// beyond the role's limit is clamped to it, and each clamping episode is
// reported as a safety event when it starts (never a silent change); a joint
// faster than the role's speed limit stops the run (speed cannot be clamped on
// a torque command). The arm's own events pass through.
class LimitedPlant final : public sim::Plant {
 public:
  LimitedPlant(std::unique_ptr<sim::Plant> arm, HardwareLimits limits, sim::CommandKind command)
      : arm_(std::move(arm)), limits_(std::move(limits)), command_(command), cmd_(arm_->dof()),
        limit_(arm_->torqueLimit()), clamping_(static_cast<std::size_t>(arm_->dof()), false) {
    if (command_ == sim::CommandKind::torque && limits_.torqueLimit > 0)
      for (int i = 0; i < limit_.size(); ++i) limit_[i] = std::min(limit_[i], limits_.torqueLimit);
  }
  int dof() const override { return arm_->dof(); }
  std::vector<std::string> jointNames() const override { return arm_->jointNames(); }
  double controlPeriod() const override { return arm_->controlPeriod(); }
  void reset(sim::CVecRef q0, sim::CVecRef qd0) override { arm_->reset(q0, qd0); }
  sim::PlantStepResult step(sim::CVecRef u) noexcept override {
    const double tl = limits_.torqueLimit;
    sim::PlantStepResult r;
    if (command_ == sim::CommandKind::torque && tl > 0) {
      for (int i = 0; i < cmd_.size(); ++i) {
        cmd_[i] = std::clamp(u[i], -tl, tl);
        const bool clamped = cmd_[i] != u[i];
        const auto j = static_cast<std::size_t>(i);
        if (clamped && !clamping_[j])
          queue({arm_->time(), true, "saturation", i, u[i], tl, 0, "torque (the limit of your role on the arm)"});
        clamping_[j] = clamped;
      }
      r = arm_->step(cmd_);
    } else {
      r = arm_->step(u);
    }
    if (r.status != sim::PlantStatus::ok) return r;
    if (limits_.speedLimit > 0) {
      const auto& qd = arm_->qd();
      for (int i = 0; i < qd.size(); ++i)
        if (std::abs(qd[i]) > limits_.speedLimit) {
          queue({arm_->time(), true, "speed_limit", i, qd[i], limits_.speedLimit, 0, "the speed limit of your role on the arm"});
          return {sim::PlantStatus::fault, "a joint went faster than the speed limit of your role"};
        }
    }
    return r;
  }
  double time() const override { return arm_->time(); }
  const sim::Vec& q() const override { return arm_->q(); }
  const sim::Vec& qd() const override { return arm_->qd(); }
  const sim::Vec& appliedTorque() const override { return arm_->appliedTorque(); }
  const sim::Vec& torqueLimit() const override { return limit_; }
  const sim::Vec& contactForce() const override { return arm_->contactForce(); }
  bool measuresItself() const override { return arm_->measuresItself(); }
  std::size_t pollEvents(std::span<sim::PlantEvent> out) noexcept override {
    std::size_t n = arm_->pollEvents(out);
    while (n < out.size() && head_ != tail_) out[n++] = events_[head_++ % events_.size()];
    return n;
  }

 private:
  // A fixed ring (no allocation in the step); when it is full the oldest is kept.
  void queue(const sim::PlantEvent& e) noexcept {
    if (tail_ - head_ < events_.size()) events_[tail_++ % events_.size()] = e;
  }
  std::unique_ptr<sim::Plant> arm_;
  HardwareLimits limits_;
  sim::CommandKind command_;
  sim::Vec cmd_, limit_;
  std::vector<bool> clamping_;
  std::array<sim::PlantEvent, 32> events_{};
  std::size_t head_ = 0, tail_ = 0;
};

std::string hhmm(double t) { return db::isoFromUnix(t).substr(11, 5) + " UTC"; }

json slotBrief(const db::Slot& s, double now) {
  return {{"id", s.id},
          {"start", db::isoFromUnix(s.starts)},
          {"end", db::isoFromUnix(s.ends)},
          {"left_s", std::max(0.0, s.ends - now)},
          {"holder", s.holderId ? json{{"name", s.holder}, {"display_name", s.holderDisplay}} : json()}};
}

long long armRun(const ApiServices& svc) {
  if (!svc.hw) return 0;
  const std::string owner = svc.hw->owner();
  long long id = 0;
  std::from_chars(owner.data(), owner.data() + owner.size(), id);
  return id;
}

void checkRange(const HardwareLimits& l, const std::string& role, const std::string& name, const json& value) {
  auto it = l.params.find(name);
  if (it == l.params.end()) return;
  const auto [lo, hi] = it->second;
  auto check = [&](const json& v) {
    if (!v.is_number()) return;
    const double x = v.get<double>();
    if (x < lo || x > hi)
      throw ApiError(400, "out_of_range",
                     "on the arm, " + role + "s may set '" + name + "' only within [" + lab::formatNumber(lo) + ", " +
                         lab::formatNumber(hi) + "]; got " + lab::formatNumber(x));
  };
  if (value.is_array())
    for (const auto& v : value) check(v);
  else
    check(value);
}

}  // namespace

std::unique_ptr<sim::Plant> limitPlant(std::unique_ptr<sim::Plant> arm, const HardwareLimits& limits,
                                       sim::CommandKind command) {
  if (limits.torqueLimit <= 0 && limits.speedLimit <= 0) return arm;
  return std::make_unique<LimitedPlant>(std::move(arm), limits, command);
}

const HardwareLimits& HardwarePolicy::of(db::Role r) const {
  static const HardwareLimits none;
  auto it = byRole.find(r);
  return it == byRole.end() ? none : it->second;
}

HardwarePolicy HardwarePolicy::defaults() {
  HardwarePolicy p;
  p.byRole[db::Role::student].maxDuration = 300;
  return p;
}

HardwarePolicy HardwarePolicy::load(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("--hardware-limits: cannot read '" + file.string() + "'");
  const json j = json::parse(in, nullptr, false);
  const std::string where = "--hardware-limits '" + file.string() + "': ";
  if (!j.is_object()) throw std::runtime_error(where + "expected a JSON object {role: limits}");
  HardwarePolicy p;
  for (const auto& [roleName, lim] : j.items()) {
    auto role = db::parseRole(roleName);
    if (!role) throw std::runtime_error(where + "unknown role '" + roleName + "'; allowed: admin, instructor, student, observer");
    if (!lim.is_object()) throw std::runtime_error(where + roleName + ": expected an object");
    HardwareLimits l;
    for (const auto& [k, v] : lim.items()) {
      auto positive = [&](double& out) {
        if (!v.is_number() || v.get<double>() < 0)
          throw std::runtime_error(where + roleName + "." + k + ": expected a number ≥ 0");
        out = v.get<double>();
      };
      if (k == "max_duration") positive(l.maxDuration);
      else if (k == "torque_limit") positive(l.torqueLimit);
      else if (k == "speed_limit") positive(l.speedLimit);
      else if (k == "params") {
        if (!v.is_object()) throw std::runtime_error(where + roleName + ".params: expected {name: [lo, hi]}");
        for (const auto& [name, range] : v.items()) {
          if (!range.is_array() || range.size() != 2 || !range[0].is_number() || !range[1].is_number() ||
              range[0].get<double>() > range[1].get<double>())
            throw std::runtime_error(where + roleName + ".params." + name + ": expected [lo, hi] with lo ≤ hi");
          l.params[name] = {range[0].get<double>(), range[1].get<double>()};
        }
      } else {
        throw std::runtime_error(where + roleName + ": unknown key '" + k +
                                 "'; allowed: max_duration, torque_limit, speed_limit, params");
      }
    }
    p.byRole[*role] = l;
  }
  return p;
}

json HardwarePolicy::toJson() const {
  json out = json::object();
  for (const auto& [role, l] : byRole) {
    json params = json::object();
    for (const auto& [k, r] : l.params) params[k] = {r.first, r.second};
    out[std::string(db::roleName(role))] = {{"max_duration", l.maxDuration ? json(l.maxDuration) : json()},
                                            {"torque_limit", l.torqueLimit ? json(l.torqueLimit) : json()},
                                            {"speed_limit", l.speedLimit ? json(l.speedLimit) : json()},
                                            {"params", params}};
  }
  return out;
}

ArmSchedule::ArmSchedule(ApiServices& svc, Access& access, HardwarePolicy policy)
    : svc_(svc), access_(access), policy_(std::move(policy)) {}

ArmSchedule::~ArmSchedule() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void ArmSchedule::install(Api& api) {
  api.services().schedule = this;
  thread_ = std::thread([this] { loop(); });
}

void ArmSchedule::loop() {
  std::unique_lock lock(mutex_);
  while (!stop_) {
    lock.unlock();
    try {
      tick(db::unixNow());
    } catch (const std::exception& e) {
      std::cerr << "labd: hardware schedule: " << e.what() << "\n";
    }
    lock.lock();
    cv_.wait_for(lock, std::chrono::seconds(1), [this] { return stop_; });
  }
}

const HardwareLimits* ArmSchedule::limitsFor(const Principal& p) const {
  if (!p.signedIn()) return nullptr;
  return &policy_.of(p.role);
}

void ArmSchedule::checkStart(const Principal& p, double duration, const json& params) const {
  const HardwareLimits* l = limitsFor(p);
  if (!l) return;
  const std::string role(db::roleName(p.role));
  if (l->maxDuration > 0 && duration > l->maxDuration)
    throw ApiError(400, "out_of_range", "on the arm, " + role + "s may run at most " + lab::formatNumber(l->maxDuration) +
                                            " s; allowed duration: (0, " + lab::formatNumber(l->maxDuration) + "] s");
  if (p.role == db::Role::student) {
    const double now = db::unixNow();
    if (auto slot = access_.bookings.at(now); slot && slot->holderId == p.id) {
      const double left = std::floor(slot->ends - now);
      if (duration > left)
        throw ApiError(400, "out_of_range", "your slot ends at " + hhmm(slot->ends) + ", in " + lab::formatNumber(left) +
                                                " s; allowed duration: (0, " + lab::formatNumber(left) + "] s");
    }
  }
  if (params.is_object())
    for (const auto& [name, v] : params.items()) checkRange(*l, role, name, v);
}

void ArmSchedule::checkGains(const Principal& p, const json& applied) const {
  const HardwareLimits* l = limitsFor(p);
  if (!l || !applied.is_object()) return;
  const std::string role(db::roleName(p.role));
  for (const auto& [name, v] : applied.items()) checkRange(*l, role, name, v);
}

void ArmSchedule::stopSafely(long long runId, const std::string& why) {
  // Hold first (the backend's client-gone path holds within 0.1 s), then end
  // the run: its lease is destroyed with torque off.
  if (svc_.hw) svc_.hw->clientDisconnected();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  svc_.runs.requestStop(runId);
  db::AuditEntry e;
  e.user = "labd";
  e.action = "hardware_stop";
  e.target = "run " + std::to_string(runId);
  e.detail = {{"reason", why}};
  if (auto r = svc_.db.getRun(runId, false)) e.className = r->className;
  access_.audit.record(e);
}

void ArmSchedule::tick(double now) {
  // Queued users get free slots.
  auto allowed = [&](const db::QueueEntry& q, const db::Slot& s) {
    return s.className.empty() || strcasecmp(s.className.c_str(), q.className.c_str()) == 0;
  };
  for (const auto& s : access_.bookings.assignFromQueue(now, allowed)) {
    db::AuditEntry e;
    e.user = "labd";
    e.userId = 0;
    e.className = s.holderClass;
    e.action = "booking";
    e.target = "slot " + std::to_string(s.id);
    e.detail = {{"holder", s.holder}, {"from_queue", true}, {"start", db::isoFromUnix(s.starts)}};
    access_.audit.record(e);
  }
  // The slot under way changes: tell (audit) who holds it now.
  const auto slot = access_.bookings.at(now);
  const long long current = slot ? slot->id : 0;
  if (current != lastSlot_) {
    lastSlot_ = current;
    if (slot && slot->holderId) {
      db::AuditEntry e;
      e.user = "labd";
      e.className = slot->holderClass;
      e.action = "slot_start";
      e.target = "slot " + std::to_string(slot->id);
      e.detail = {{"holder", slot->holder}, {"end", db::isoFromUnix(slot->ends)}};
      access_.audit.record(e);
    }
  }
  // The run on the arm: may its owner still drive?
  const long long run = armRun(svc_);
  if (run <= 0) return;
  auto live = svc_.runs.find(run);
  if (!live || live->ended()) return;
  if (live->meta.ownerId <= 0) return;  // started in single-user mode
  auto owner = access_.accounts.userById(live->meta.ownerId);
  Principal p;
  if (owner) {
    p.kind = Principal::Kind::user;
    p.id = owner->id;
    p.name = owner->name;
    p.role = owner->role;
    p.className = owner->className;
  } else {
    p.kind = Principal::Kind::anonymous;
  }
  const Decision d = access_.decide(p, Action::start_hardware, nullptr);
  if (!d.allowed) stopSafely(run, "the driver's hardware slot is over: " + d.reason);
}

json ArmSchedule::status(const RouteContext& ctx) const {
  const double now = db::unixNow();
  json out;
  const auto slot = access_.bookings.at(now);
  out["slot"] = slot ? slotBrief(*slot, now) : json();
  // The next slot with a holder after the one under way.
  json next = nullptr;
  for (const auto& s : access_.bookings.list(slot ? slot->ends : now, now + 14 * 86400.0))
    if (s.holderId && s.starts >= now) {
      next = slotBrief(s, now);
      break;
    }
  out["next"] = next;
  const long long run = armRun(svc_);
  out["run"] = run > 0 ? json(run) : json();
  json driver = nullptr;
  json left = nullptr;
  if (run > 0) {
    if (auto live = svc_.runs.find(run)) {
      driver = live->meta.ownerId > 0 ? json{{"name", live->meta.owner},
                                            {"display_name", live->meta.owner}}
                                      : json{{"name", nullptr}, {"display_name", "local user"}};
      if (auto u = live->meta.ownerId > 0 ? access_.accounts.userById(live->meta.ownerId) : std::nullopt)
        driver["display_name"] = u->displayName;
      const auto snap = live->snapshot(false);
      double l = std::max(0.0, live->meta.duration - snap.tEnd);
      if (slot && live->meta.ownerId > 0 && slot->holderId == live->meta.ownerId) l = std::min(l, slot->ends - now);
      left = l;
    }
  }
  out["driver"] = driver;
  out["left_s"] = left;
  json watchers = json::array();
  if (run > 0)
    for (const auto& w : access_.presence.watchers(run))
      watchers.push_back({{"name", w.name.empty() ? json() : json(w.name)}, {"display_name", w.displayName}, {"role", w.role}});
  out["watchers"] = watchers;
  const Decision drive = ctx.decide(Action::start_hardware);
  const Decision estop = ctx.decide(Action::estop);
  json you = {{"drive", {{"allowed", drive.allowed}}}, {"estop", {{"allowed", estop.allowed}}},
              {"holds_slot", slot && ctx.principal.signedIn() && slot->holderId == ctx.principal.id}};
  if (!drive.allowed) you["drive"]["reason"] = drive.reason;
  if (!estop.allowed) you["estop"]["reason"] = estop.reason;
  if (const auto* l = limitsFor(ctx.principal)) {
    json params = json::object();
    for (const auto& [k, r] : l->params) params[k] = {r.first, r.second};
    you["limits"] = {{"max_duration", l->maxDuration ? json(l->maxDuration) : json()},
                     {"torque_limit", l->torqueLimit ? json(l->torqueLimit) : json()},
                     {"speed_limit", l->speedLimit ? json(l->speedLimit) : json()},
                     {"params", params}};
  }
  if (you["holds_slot"].get<bool>()) you["notice"] = "your slot is under way until " + hhmm(slot->ends) + ": you can drive the arm";
  out["you"] = you;
  return out;
}

}  // namespace rl::server
