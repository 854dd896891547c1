// The sections of the reports, each a piece of HTML, shared by the run report
// (run_report.cpp) and the comparison report (compare_report.cpp).
#pragma once

#include "model.hpp"

#include <string>

namespace rl::server::report {

// The document around the sections, with the screen and print stylesheets (style.cpp).
std::string pageStart(const std::string& title, Paper paper);
std::string pageEnd();
std::string isoNowUtc();
// "2026-12-14 18:41 UTC" from ISO 8601; the input as given when it is not.
std::string readableTime(const std::string& iso);

// sections_run.cpp: who, when, software, backend, status; notes, grade, hardware.
std::string summarySection(const RunView& v, const ReportOptions& opt);
std::string notesSection(const RunView& v);
std::string gradeSection(const RunView& v);
std::string hardwareSection(const RunView& v);
std::string footer(const ReportOptions& opt, const std::string& extra);

// sections_setup.cpp: the preset, its set-up table, the controller with its law and gains.
std::string presetSection(const lab::Scenario* s, const std::string& scenarioId);
std::string setupSection(const lab::Scenario* s, const RunView* v);
std::string lawBlock(const ctrl::ControllerEntry* c);
std::string controllerSection(const RunView& v);
// A parameter's symbol and unit for table headings ("σ1 [1/s²]"), or the name.
std::string paramHeading(const ctrl::ControllerEntry* c, const std::string& name);

// sections_results.cpp: gain changes and other events, conditions, metrics.
std::string eventsSection(const RunView& v);
std::string conditionsTable(const nlohmann::json& conditions);
std::string metricsSection(const RunView& v);
// The metric rows present in any of the tables, in the declared order, then unknown ones.
std::vector<std::string> metricKeys(const std::vector<const nlohmann::json*>& metricsTables);

// plots.cpp: the figures of a run and the overlaid figures of a comparison.
std::string plotsSection(const RunView& v);
std::string comparePlotsSection(const std::vector<RunView>& runs);

}  // namespace rl::server::report
