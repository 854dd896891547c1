// What a report is made of, read once from a run's record and samples: names,
// units, the controller's description, and every event of the run with the
// tag that labels it in the plots. Generic over the record's shape: fields
// other features add (owner, course, exercise, task, grade, notes, hardware
// health, events with a kind) are used when present and skipped otherwise.
#pragma once

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/scenario.hpp"
#include "robustlab/server/report.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace rl::server::report {

// One thing that happened in a run, as a row of the events table and a tagged
// line in the plots.
struct RunEvent {
  double t = 0;
  double tEnd = -1;      // end of a window (disturbance), −1 for instants
  std::string tag;       // "G1" gain change, "P1" plant (preset), "S1" safety, "E1" other
  std::string kind;      // "gain", "plant", "disturbance", "safety", or the record's own kind
  std::string what;      // plain description
  std::string who;       // who made a gain change, when known
  bool strong = false;   // safety events
};

struct RunView {
  const ReportRun* run = nullptr;
  const nlohmann::json* d = nullptr;  // run->detail
  long long id = 0;
  const lab::Scenario* scenario = nullptr;
  const ctrl::ControllerEntry* controller = nullptr;  // null for a controller this labd does not know
  std::vector<std::string> joints;                    // joint names
  std::vector<std::string> axes;                      // task-space runs: the tool's axes ("x", "y")
  std::size_t rows = 0;
  double t0 = 0, t1 = 0;                              // time span of the samples
  std::vector<RunEvent> events;                       // in time order, tagged

  // The unit of channel `name` ("" when absent).
  std::string channelUnit(const std::string& name) const;
  // Position and effort units of joint (or axis) entry `i` of the metrics.
  std::pair<std::string, std::string> metricUnits(const nlohmann::json& entry, std::size_t i) const;
  std::string controllerName() const;
  std::string title() const;  // "Run 17: Integral backstepping sliding mode control"
};

// The metric entries of a record, per joint and per task-space axis: the
// stored "metrics" holds both (each entry names its "space"); an "axes" array
// beside it (labctl run --json's form) is read too.
struct MetricEntries {
  nlohmann::json joints = nlohmann::json::array();
  nlohmann::json axes = nlohmann::json::array();
};
MetricEntries metricEntries(const nlohmann::json& detail);

// An entry of the record's "events" that is a gain change {t, name, old, new}.
bool isGainChange(const nlohmann::json& event);

RunView makeView(const ReportRun& run, const lab::Scenario* scenario);

// Gain changes and the run's own events carry tags; the preset's plant
// changes and disturbances too (P…). Exposed for the tests.
std::vector<RunEvent> collectEvents(const nlohmann::json& detail, const lab::Scenario* scenario, double tEnd);

}  // namespace rl::server::report
