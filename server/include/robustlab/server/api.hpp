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

// What the handlers work with.
struct ApiServices {
  const lab::ScenarioLibrary& lib;
  RunManager& runs;
  db::Database& db;
  std::filesystem::path webDir;
  hw::HardwareBackend* hw;  // the arm of `labd --hardware`; null: simulation only
  ExerciseService* exercises = nullptr;  // `labd --exercises` (exercise_service.hpp); null: none
};

// Decides whether a matched request may go on: nullopt lets it through, a
// response refuses it (401, 403, …). Runs after routing, before the handler.
using Guard = std::function<std::optional<Response>(ApiServices&, RouteContext&)>;

class Api {
 public:
  // `hardware` must outlive the RunManager's runs.
  Api(const lab::ScenarioLibrary& library, RunManager& runs, db::Database& db, std::filesystem::path webDir,
      hw::HardwareBackend* hardware = nullptr);

  Response handle(const Request& request) noexcept;

  // Whether the request's route answers on the I/O thread (Exec::io).
  bool answersInline(const Request& request) const;

  // The run id of a WebSocket target "/ws/runs/{id}", if the run exists.
  std::optional<long long> streamTarget(const std::string& target);

  // Replaces the guard (default: everything allowed, the single-user mode).
  void setGuard(Guard guard) { guard_ = std::move(guard); }
  // The cross-site checks run on every request before routing (request_policy.hpp);
  // the transport sets them once it listens.
  void setPolicy(RequestPolicy policy) { policy_ = std::move(policy); }
  const RequestPolicy& policy() const { return policy_; }
  ApiServices& services() { return s_; }

 private:
  Response route(const Request& request, const std::string& path, const Query& query);

  ApiServices s_;
  Guard guard_;
  RequestPolicy policy_;
};

Response errorResponse(int status, const std::string& code, const std::string& detail,
                       const std::vector<std::string>& allowed = {});

}  // namespace rl::server
