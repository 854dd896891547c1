// Run reports and comparison reports: one template (server/src/report/) used
// by the page (GET /api/runs/{id}/report.html), the PDF (report.pdf, the same
// HTML printed by headless Chromium, pdf.hpp) and `labctl report`.
//
// A report is self-contained HTML (no scripts, no external resources) with a
// print stylesheet: who ran it, when, with which labd, on which backend; the
// preset with its thesis reference; plant, nominal model, sensing and timing;
// the controller's law as its header states it; gains and every change;
// stability conditions; metrics with units and definitions per joint; vector
// plots of q against q_d, e, τ and the controller's signals with the run's
// events labelled; the grade and the author's notes where there are.
#pragma once

#include "robustlab/lab/recorder.hpp"
#include "robustlab/lab/scenario.hpp"

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rl::server {

struct ReportRun {
  // detailJson() of the run, plus what other features store with it, read
  // when present: "notes" (the author's, a string), "owner"/"user", "course",
  // "exercise", "task", "grade", "hardware" (bus health), events with a "kind".
  nlohmann::json detail;
  const lab::Recorder* series = nullptr;  // its samples
  std::size_t rows = 0;                   // rows to use; 0: every published row
};

enum class Paper { a4, letter };
// "a4" / "letter" (any case); nullopt otherwise.
std::optional<Paper> parsePaper(std::string_view s);
std::string_view paperName(Paper p);

struct ReportOptions {
  Paper paper = Paper::a4;      // the printed page size (@page)
  std::string generatedAt;      // ISO 8601 UTC; empty: now
};

using ScenarioLookup = std::function<const lab::Scenario*(const std::string& id)>;

std::string runReportHtml(const ReportRun& run, const lab::Scenario* scenario, const ReportOptions& options = {});
// 2 to 8 runs, the first is the reference of the ratios.
std::string compareReportHtml(const std::vector<ReportRun>& runs, const ScenarioLookup& scenarios,
                              const ReportOptions& options = {});

// The report's title as it appears on its first page.
std::string runReportTitle(const nlohmann::json& detail);
std::string compareReportTitle(const std::vector<ReportRun>& runs);

}  // namespace rl::server
