// Helpers shared by the handlers (server/src/handlers_*.cpp): JSON responses,
// request-body and query parsing with the API's error codes, experiments from
// a request, a run's record and samples whether live or stored.
#pragma once

#include "robustlab/controllers/params.hpp"
#include "robustlab/lab/recorder.hpp"
#include "robustlab/lab/run.hpp"
#include "robustlab/server/api.hpp"
#include "robustlab/server/api_error.hpp"

#include <nlohmann/json.hpp>

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rl::server {

std::string join(const std::vector<std::string>& v);
std::vector<std::string> splitList(const std::string& s);

// The body as compact JSON (invalid UTF-8 replaced, never a throw).
Response jsonResponse(int status, const nlohmann::json& body);

long long parseId(const std::string& s);
long long intParam(const Query& q, const std::string& name, long long fallback, long long lo, long long hi);
std::optional<double> numberParam(const Query& q, const std::string& name);

// The body as a JSON object (400 bad_json / bad_request otherwise).
nlohmann::json parseBody(const std::string& body);
// 400 on a key not in `allowed`.
void checkKeys(const nlohmann::json& body, const std::vector<std::string>& allowed);
// {name: number | [numbers]} → ParamValues, with types and sizes checked.
ctrl::ParamValues parseParams(const nlohmann::json& j, const std::string& where);
// Maps a ParamError to the API's error codes.
[[noreturn]] void paramError(const ctrl::ParamError& err, const std::vector<ctrl::ParamSpec>& specs, int dof,
                             const ctrl::ParamValues& values);
// Scenario, controller and params of a request, validated; then the experiment.
lab::Experiment experimentOf(const lab::ScenarioLibrary& lib, const nlohmann::json& body, lab::RunOptions opt);
// {conditions, all_hold, params} of a built experiment's controller.
nlohmann::json conditionsAnswer(const lab::Experiment& ex);

// A run's record and samples, live or stored.
struct RunData {
  db::RunRecord record;
  std::shared_ptr<LiveRun> live;  // keeps a live run's recorder alive
  std::shared_ptr<const lab::Recorder> stored;
  const lab::Recorder& series() const { return live ? live->recorder() : *stored; }
  std::size_t rows() const {
    return live ? std::min<std::size_t>(series().published(), static_cast<std::size_t>(record.rows))
                : series().published();
  }
};
// Live first, then stored; 404 when there is no such run.
RunData runData(ApiServices& svc, long long id, bool withSeries);

// The runs of ?ids=3,4 (at most 8), live or stored, with their samples (handlers_series.cpp).
std::vector<RunData> compareRuns(ApiServices& svc, RouteContext& ctx);

// The rows of [from, to] seconds (t is increasing).
std::pair<std::size_t, std::size_t> rowRange(const lab::Recorder& rec, std::size_t rows, std::optional<double> from,
                                             std::optional<double> to);

}  // namespace rl::server
