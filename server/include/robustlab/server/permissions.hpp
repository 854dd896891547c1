// Who may do what: every route declares one Action (server/src/routes.cpp), and
// ONE table (server/src/permissions.cpp, permissionFor) says, per role and
// action, on which resources it is allowed — by the asker's relation to the
// resource — and under which condition. The guard of labd (access.hpp) and the
// handlers' own checks (RouteContext::may / mayOn) both read it; docs/api.md
// ("Who may do what") is generated from it (labd --print-permissions).
//
// Relations of an asker to a resource (a run, a user, a token, a slot):
//   own     they own it (their run, themselves, their token, the slot they hold)
//   class   it belongs to their class (a run of a student of their class, …)
//   shared  its owner shared it with everyone signed in (runs)
//   other   any other (admins: everything)
// An action without a resource (start a run, list users…) is allowed when the
// role has any relation for it.
//
// Conditions beyond the relation:
//   holds_slot          the asker holds the arm's slot that is under way (students driving)
//   slot_free_or_held   no one else holds the slot under way (instructors, admins driving)
//   watching_hardware   the asker watches (or owns) the run that owns the arm (e-stop)
#pragma once

#include "robustlab/db/accounts.hpp"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace rl::server {

enum class Action {
  public_,         // anyone, signed in or not: health, the dashboard's files, sign-in, who am I
  catalogue,       // presets, controllers, stability conditions of a gain set
  start_run,       // start a simulation run
  read_run,        // watch a live run, read a stored one (series, exports, reports)
  control_run,     // change a run's gains, stop it
  delete_run,      // delete a run
  share_run,       // share or unshare a run with everyone signed in
  start_hardware,  // start a run on the real arm
  read_hardware,   // the arm's status: who drives, how long is left, watchers
  estop,           // emergency stop of the arm
  watch_camera,    // the camera feed beside the plots
  read_bookings,   // the arm's calendar and queue
  book_hardware,   // book or cancel a slot, join or leave the queue
  manage_slots,    // publish or delete slots
  own_account,     // one's own password and API tokens
  manage_users,    // users (admins: all; instructors: their class's students and observers)
  manage_classes,  // create classes
  read_audit,      // the audit log (admins: all; instructors: their class's rows)
  run_study,       // start, cancel and delete a study (many runs on the server's cores)
  read_study,      // list studies, read their progress and results
  submit_exercise, // start attempts at an exercise's tasks and submit them (one's own runs)
  grade_exercise,  // the grade table, overrides, regrading, the reference preview (instructors: their class)
};

// Every action, in declaration order (tests walk them).
std::span<const Action> allActions();
// The name used in docs and error messages ("read_run").
std::string_view actionName(Action a);
// What it lets one do, for refusals ("start runs", "read this run").
std::string_view actionVerb(Action a);

enum Relation : std::uint8_t { rel_own = 1, rel_class = 2, rel_shared = 4, rel_other = 8 };
constexpr std::uint8_t rel_any = rel_own | rel_class | rel_shared | rel_other;

enum class Condition { none, holds_slot, slot_free_or_held, watching_hardware };
std::string_view conditionName(Condition c);

struct Permission {
  std::uint8_t relations = 0;  // 0: refused
  Condition condition = Condition::none;
  bool allowed() const { return relations != 0; }
};

// THE table. `role` nullopt: anonymous (not signed in, in the accounts mode).
Permission permissionFor(Action a, std::optional<db::Role> role);

// Who is asking: a signed-in user, an anonymous client, or — with no accounts
// on a loopback-only labd — the local user, who may do everything.
struct Principal {
  enum class Kind { local, user, anonymous };
  Kind kind = Kind::local;
  long long id = 0;  // the user's id (0 unless kind == user)
  std::string name, displayName;
  db::Role role = db::Role::admin;
  std::string className;
  std::string via;     // "session", "token" or "" (local, anonymous)
  std::string remote;  // the peer address

  bool signedIn() const { return kind == Kind::user; }
  std::optional<db::Role> tableRole() const {
    return kind == Kind::user ? std::optional<db::Role>(role) : std::nullopt;
  }
  // "alice" / "local user" / "anonymous": for logs and messages.
  std::string label() const;
};

// What a resource says about its owner, for the relation.
struct ResourceOwner {
  long long ownerId = 0;   // 0: nobody (ownerless runs from the single-user mode)
  std::string className;   // "" : no class
  bool shared = false;
};

// The asker's relations to a resource (a bit set of Relation).
std::uint8_t relationsOf(const Principal& p, const ResourceOwner& r);

struct Decision {
  bool allowed = true;
  int status = 200;       // 401 (sign in first) or 403 when refused
  std::string reason;     // a sentence for the refusal, shown to the user
};

// Decides the conditions of the table (slots, watching): implemented by the
// access layer (access.hpp), which knows the calendar and the arm.
class Authorizer {
 public:
  virtual ~Authorizer() = default;
  virtual Decision decide(const Principal& p, Action a, const ResourceOwner* resource) const = 0;
};

// The table as Markdown (the "Who may do what" block of docs/api.md).
std::string permissionsMarkdown();

}  // namespace rl::server
