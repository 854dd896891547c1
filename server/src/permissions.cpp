// THE permission table of labd (permissions.hpp): role × action → relations and
// condition. Change who may do what here and nowhere else; docs/api.md's
// "Who may do what" block is generated from it (labd --print-permissions) and
// tests/server/test_permissions.cpp walks every route of the table × every role.
#include "robustlab/server/permissions.hpp"

#include <array>
#include <sstream>
#include <strings.h>

namespace rl::server {

namespace {

constexpr std::uint8_t own = rel_own, cls = rel_class, shr = rel_shared, any = rel_any, none = 0;
using C = Condition;

struct Row {
  Action action;
  // admin, instructor, student, observer, anonymous
  std::array<Permission, 5> by;
  const char* verb;  // for refusals: "you may not <verb>"
};

// clang-format off
const std::array kTable = {
  //   action                 admin                  instructor                     student                         observer                        anonymous
  Row{Action::public_,        {{{any}, {any}, {any}, {any}, {any}}}, "use this"},
  Row{Action::catalogue,      {{{any}, {any}, {any}, {any}, {none}}}, "read the catalogue"},
  Row{Action::start_run,      {{{any}, {any}, {any}, {none}, {none}}}, "start runs"},
  Row{Action::read_run,       {{{any}, {own | cls | shr}, {own | shr}, {shr}, {none}}}, "read this run"},
  Row{Action::control_run,    {{{any}, {own | cls}, {own}, {none}, {none}}}, "change the gains of or stop this run"},
  Row{Action::delete_run,     {{{any}, {own | cls}, {own}, {none}, {none}}}, "delete this run"},
  Row{Action::share_run,      {{{any}, {own | cls}, {own}, {none}, {none}}}, "share this run"},
  Row{Action::start_hardware, {{{any, C::slot_free_or_held}, {any, C::slot_free_or_held}, {any, C::holds_slot}, {none}, {none}}}, "drive the arm"},
  Row{Action::read_hardware,  {{{any}, {any}, {any}, {any}, {none}}}, "see the arm's status"},
  Row{Action::estop,          {{{any}, {any}, {any, C::watching_hardware}, {any, C::watching_hardware}, {none}}}, "stop the arm"},
  Row{Action::watch_camera,   {{{any}, {any}, {any}, {any}, {none}}}, "watch the camera"},
  Row{Action::read_bookings,  {{{any}, {any}, {any}, {any}, {none}}}, "see the arm's calendar"},
  Row{Action::book_hardware,  {{{any}, {own | cls}, {own}, {none}, {none}}}, "book or cancel this slot"},
  Row{Action::manage_slots,   {{{any}, {any}, {none}, {none}, {none}}}, "publish or delete slots"},
  Row{Action::own_account,    {{{any}, {own}, {own}, {own}, {none}}}, "manage this account or token"},
  Row{Action::manage_users,   {{{any}, {cls}, {none}, {none}, {none}}}, "manage this user"},
  Row{Action::manage_classes, {{{any}, {none}, {none}, {none}, {none}}}, "create classes"},
  Row{Action::read_audit,     {{{any}, {cls}, {none}, {none}, {none}}}, "read the audit log"},
  // A study runs many runs on the server's cores (they would slow a class's live runs): staff start them;
  // their results are the lab's, readable by everyone signed in.
  Row{Action::run_study,      {{{any}, {any}, {none}, {none}, {none}}}, "run, cancel or delete studies"},
  Row{Action::read_study,     {{{any}, {any}, {any}, {any}, {none}}}, "read studies"},
  Row{Action::submit_exercise, {{{any}, {any}, {own}, {none}, {none}}}, "submit exercises"},
  Row{Action::grade_exercise, {{{any}, {cls}, {none}, {none}, {none}}}, "see or change the grades of this class"},
};
// clang-format on

constexpr std::array kActions = {
    Action::public_,      Action::catalogue,     Action::start_run,    Action::read_run,       Action::control_run,
    Action::delete_run,   Action::share_run,     Action::start_hardware, Action::read_hardware, Action::estop,
    Action::watch_camera, Action::read_bookings, Action::book_hardware, Action::manage_slots,  Action::own_account,
    Action::manage_users, Action::manage_classes, Action::read_audit,   Action::run_study,      Action::read_study,
    Action::submit_exercise, Action::grade_exercise,
};
static_assert(kActions.size() == kTable.size(), "every action has one row");

const Row& rowOf(Action a) {
  for (const auto& r : kTable)
    if (r.action == a) return r;
  return kTable[0];
}

std::size_t column(std::optional<db::Role> role) {
  if (!role) return 4;
  switch (*role) {
    case db::Role::admin: return 0;
    case db::Role::instructor: return 1;
    case db::Role::student: return 2;
    case db::Role::observer: return 3;
  }
  return 4;
}

std::string cell(const Permission& p) {
  if (!p.allowed()) return "–";
  std::string out;
  if (p.relations == any) {
    out = "✓";
  } else {
    auto add = [&](std::uint8_t bit, const char* word) {
      if (p.relations & bit) out += (out.empty() ? "" : " + ") + std::string(word);
    };
    add(own, "own");
    add(cls, "their class");
    add(shr, "shared");
  }
  switch (p.condition) {
    case C::none: break;
    case C::holds_slot: out += ", in their booked slot"; break;
    case C::slot_free_or_held: out += ", unless another holds the slot"; break;
    case C::watching_hardware: out += ", while watching the arm's run"; break;
  }
  return out;
}

}  // namespace

std::span<const Action> allActions() { return kActions; }

std::string_view actionName(Action a) {
  switch (a) {
    case Action::public_: return "public";
    case Action::catalogue: return "catalogue";
    case Action::start_run: return "start_run";
    case Action::read_run: return "read_run";
    case Action::control_run: return "control_run";
    case Action::delete_run: return "delete_run";
    case Action::share_run: return "share_run";
    case Action::start_hardware: return "start_hardware";
    case Action::read_hardware: return "read_hardware";
    case Action::estop: return "estop";
    case Action::watch_camera: return "watch_camera";
    case Action::read_bookings: return "read_bookings";
    case Action::book_hardware: return "book_hardware";
    case Action::manage_slots: return "manage_slots";
    case Action::own_account: return "own_account";
    case Action::run_study: return "run_study";
    case Action::read_study: return "read_study";
    case Action::manage_users: return "manage_users";
    case Action::manage_classes: return "manage_classes";
    case Action::read_audit: return "read_audit";
    case Action::submit_exercise: return "submit_exercise";
    case Action::grade_exercise: return "grade_exercise";
  }
  return "?";
}

std::string_view conditionName(Condition c) {
  switch (c) {
    case C::none: return "none";
    case C::holds_slot: return "holds_slot";
    case C::slot_free_or_held: return "slot_free_or_held";
    case C::watching_hardware: return "watching_hardware";
  }
  return "?";
}

Permission permissionFor(Action a, std::optional<db::Role> role) { return rowOf(a).by[column(role)]; }

std::string Principal::label() const {
  switch (kind) {
    case Kind::local: return "local user";
    case Kind::anonymous: return "anonymous";
    case Kind::user: return name;
  }
  return "?";
}

std::uint8_t relationsOf(const Principal& p, const ResourceOwner& r) {
  std::uint8_t out = rel_other;
  if (p.kind == Principal::Kind::user && r.ownerId > 0 && r.ownerId == p.id) out |= rel_own;
  if (p.kind == Principal::Kind::user && !p.className.empty() && !r.className.empty() &&
      strcasecmp(p.className.c_str(), r.className.c_str()) == 0)
    out |= rel_class;
  if (r.shared) out |= rel_shared;
  return out;
}

std::string permissionsMarkdown() {
  std::ostringstream os;
  os << "| action | admin | instructor | student | observer | anonymous |\n|---|---|---|---|---|---|\n";
  for (const auto& r : kTable) {
    os << "| `" << actionName(r.action) << "` ";
    for (const auto& p : r.by) os << "| " << cell(p) << " ";
    os << "|\n";
  }
  return os.str();
}

// The verb of an action, for refusals (access.cpp).
std::string_view actionVerb(Action a) { return rowOf(a).verb; }

}  // namespace rl::server
