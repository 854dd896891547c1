// The JSON API and static files of labd (docs/api.md), independent of the
// transport: a request in, a response out, never an exception. Endpoints are
// rows of the route table (routes.hpp); their handlers live in
// server/src/handlers_<area>.cpp.
#pragma once

#include "robustlab/db/database.hpp"
#include "robustlab/lab/scenario.hpp"
#include "robustlab/server/http_types.hpp"
#include "robustlab/server/request_policy.hpp"
#include "robustlab/server/routes.hpp"
#include "robustlab/server/run_manager.hpp"

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rl::hw {
class HardwareBackend;
}
namespace rl::server {
class ExerciseService;
}

namespace rl::server {

class Access;
class ArmSchedule;
class CameraRelay;
class StudyManager;  // study_manager.hpp

// What a WebSocket streams: a run (/ws/runs/{id}) or a study's progress (/ws/studies/{id}).
struct StreamTarget {
  enum class Kind { run, study };
  Kind kind = Kind::run;
  long long id = 0;
  std::string describe() const { return (kind == Kind::run ? "run " : "study ") + std::to_string(id); }
};

// What the handlers work with.
struct ApiServices {
  const lab::ScenarioLibrary& lib;
  RunManager& runs;
  db::Database& db;
  std::filesystem::path webDir;
  hw::HardwareBackend* hw;  // the arm of `labd --hardware`; null: simulation only
  Access* access = nullptr;  // accounts, sessions, the calendar (access.hpp); null: no accounts
  ArmSchedule* schedule = nullptr;  // hardware sessions (arm_schedule.hpp); null: no rules beyond the table
  CameraRelay* camera = nullptr;    // `labd --camera URL` (camera.hpp); null: no camera
  ExerciseService* exercises = nullptr;  // `labd --exercises` (exercise_service.hpp); null: none
  StudyManager* studies = nullptr;  // POST /api/studies (owned by the Api)
};

// Decides whether a matched request may go on: nullopt lets it through, a
// response refuses it (401, 403, …). Runs after routing, before the handler.
using Guard = std::function<std::optional<Response>(ApiServices&, RouteContext&)>;

class Api {
 public:
  // `hardware` must outlive the RunManager's runs.
  Api(const lab::ScenarioLibrary& library, RunManager& runs, db::Database& db, std::filesystem::path webDir,
      hw::HardwareBackend* hardware = nullptr);
  ~Api();  // stops the studies it runs (their finished runs are kept)

  Response handle(const Request& request) noexcept;

  // Whether the request's route answers on the I/O thread (Exec::io).
  bool answersInline(const Request& request) const;

  // The stream of a WebSocket target "/ws/runs/{id}" or "/ws/studies/{id}", if it exists.
  std::optional<StreamTarget> streamTarget(const std::string& target);
  // Subscribes a WebSocket client to it (may read the database); false if it is gone.
  bool subscribe(const StreamTarget& target, std::shared_ptr<Subscriber> sub);

  // A WebSocket upgrade, decided like a request to its route (GET /ws/runs/{id}
  // or GET /ws/studies/{id}; the same cookie or token, the same guard): either
  // `refused` (401, 403, 404) or what to stream and, for a run, a presence
  // ticket that lists the asker as a watcher for as long as the transport keeps it.
  struct StreamGrant {
    std::optional<Response> refused;
    StreamTarget target;
    std::shared_ptr<void> ticket;
  };
  StreamGrant authorizeStream(const Request& request) noexcept;

  // Replaces the guard (default: everything allowed, the single-user mode).
  void setGuard(Guard guard) { guard_ = std::move(guard); }
  // The cross-site checks run on every request before routing (request_policy.hpp);
  // the transport sets them once it listens.
  void setPolicy(RequestPolicy policy) { policy_ = std::move(policy); }
  const RequestPolicy& policy() const { return policy_; }
  ApiServices& services() { return s_; }

 private:
  Response route(const Request& request, const std::string& path, const Query& query);

  std::unique_ptr<StudyManager> studies_;
  ApiServices s_;
  Guard guard_;
  RequestPolicy policy_;
};

Response errorResponse(int status, const std::string& code, const std::string& detail,
                       const std::vector<std::string>& allowed = {});

}  // namespace rl::server
