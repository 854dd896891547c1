// The report of one run: the sections in the order a lab report reads.
#include "robustlab/controllers/registry.hpp"
#include "robustlab/server/report.hpp"
#include "sections.hpp"
#include "text.hpp"

#include <cctype>

namespace rl::server {

using nlohmann::json;

std::optional<Paper> parsePaper(std::string_view s) {
  std::string l;
  for (char c : s) l += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (l == "a4") return Paper::a4;
  if (l == "letter") return Paper::letter;
  return std::nullopt;
}

std::string_view paperName(Paper p) { return p == Paper::letter ? "letter" : "a4"; }

std::string runReportTitle(const json& detail) {
  const std::string id = detail.value("controller", std::string());
  const auto* c = ctrl::findController(id);
  return "Run " + std::to_string(detail.value("id", 0LL)) + ": " + (c ? c->info.name : id);
}

std::string runReportHtml(const ReportRun& run, const lab::Scenario* scenario, const ReportOptions& opt) {
  using namespace report;
  const RunView v = makeView(run, scenario);
  const std::string title = runReportTitle(run.detail);
  std::string out = pageStart("RobustLab — " + title, opt.paper);
  out += "<h1>" + esc(title) + "</h1>";
  out += "<p class=\"subtitle\">" + txt(scenario ? scenario->title : run.detail.value("scenario", std::string())) + "</p>";
  out += summarySection(v, opt);
  out += notesSection(v);
  out += gradeSection(v);
  out += presetSection(scenario, run.detail.value("scenario", std::string()));
  out += setupSection(scenario, &v);
  out += controllerSection(v);
  out += eventsSection(v);
  out += "<h2>Stability conditions</h2><p>Evaluated for the gains the run started with.</p>" +
         conditionsTable(run.detail.value("conditions", json::array()));
  out += metricsSection(v);
  out += plotsSection(v);
  out += hardwareSection(v);
  out += footer(opt, "Every number in this report comes from the stored run; the preset and the controller's law are those "
                     "of this labd.");
  return out + pageEnd();
}

}  // namespace rl::server
