// Output formats shared by labctl and labd: CSV of a run's samples and the
// thesis-style metrics table.
#pragma once

#include "robustlab/controllers/controller.hpp"
#include "robustlab/lab/recorder.hpp"

#include <nlohmann/json.hpp>

#include <ostream>
#include <string>

namespace rl::lab {

// Shortest round-trip decimal form of a double ("nan"/"inf" spelled out).
std::string formatNumber(double v);

// Header row `t,q1,qd1,e1,tau1,...,<signals>,q_true1,...`, then one row per
// sample, rows [first, last) (last = published() when 0).
void writeCsv(const Recorder& rec, std::ostream& out, std::size_t first = 0, std::size_t last = 0);
// The parts of writeCsv: the header line, and rows [first, last) (for CSV written in pieces).
void writeCsvHeader(const Recorder& rec, std::ostream& out);
void writeCsvRows(const Recorder& rec, std::ostream& out, std::size_t first, std::size_t last);

// JSON forms of the declare-once parameter specs and of a controller's
// description (the schema the UI builds its panel from).
nlohmann::json paramSpecJson(const ctrl::ParamSpec& spec);
nlohmann::json controllerJson(const ctrl::ControllerInfo& info);
nlohmann::json conditionsJson(const std::vector<ctrl::ConditionResult>& conditions);

// One "warning: ..." line per stability condition that fails for the run's gains.
void printConditionWarnings(const nlohmann::json& run, std::ostream& out);

// Thesis-style table of a compare/run JSON document (see runJson()).
void printMetricsTable(const nlohmann::json& doc, std::ostream& out);
// The same as a Markdown table (labctl compare --markdown; docs/reproduction's
// generated tables).
void printMetricsMarkdown(const nlohmann::json& doc, std::ostream& out);

}  // namespace rl::lab
