// labctl report RUN_ID... [--db FILE] [--html FILE] [--pdf FILE] [--mat FILE] [--paper a4|letter] [--pdf-timeout S]:
// the report of a stored run (one id) or the comparison of 2–8 runs, from
// the same template as labd's report pages.
// labctl metrics [--markdown|--json]: what each metric means (lab/metric_defs.hpp).
#include "command.hpp"

#include "robustlab/db/database.hpp"
#include "robustlab/db/history.hpp"
#include "robustlab/lab/metric_defs.hpp"
#include "robustlab/server/mat_export.hpp"
#include "robustlab/server/pdf.hpp"
#include "robustlab/server/report.hpp"
#include "robustlab/server/run_manager.hpp"

#include <filesystem>
#include <fstream>
#include <iostream>

namespace rl::cli {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct ReportArgs {
  std::vector<long long> ids;
  std::string db = "data/robustlab.db", html, pdf, mat, paper = "a4";
  int pdfTimeout = 90;
};

void writeFile(const std::string& path, const std::string& bytes, const char* option) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  out.close();
  if (!out) throw BadInput(std::string(option) + ": cannot write '" + path + "'");
}

}  // namespace

void registerReportCommands(CLI::App& app, Context& ctx, Commands& commands) {
  auto format = std::make_shared<std::string>("text");
  auto* metrics = app.add_subcommand("metrics", "what each metric means: label, symbol, unit, definition");
  auto* md = metrics->add_flag_callback("--markdown", [format] { *format = "markdown"; }, "print the table of docs/metrics.md");
  metrics->add_flag_callback("--json", [format] { *format = "json"; }, "print JSON")->excludes(md);
  commands.add(metrics, [format] {
    if (*format == "markdown") std::cout << lab::metricDefsMarkdown();
    else if (*format == "json") std::cout << lab::metricDefsJson().dump(2) << "\n";
    else
      for (const auto& d : lab::metricDefs())
        std::cout << d.name << " (" << d.symbol << ", " << lab::metricUnitName(d.unit) << "): " << d.definition << "\n";
    return kExitOk;
  });

  auto a = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand("report", "write the report of a stored run (or the comparison of 2–8 runs): HTML, PDF, MATLAB");
  cmd->add_option("run", a->ids, "run id; 2 to 8 ids make a comparison report")->required();
  cmd->add_option("--db", a->db, "labd's database file (labd --db; default data/robustlab.db, labd's default)")
      ->capture_default_str();
  cmd->add_option("--html", a->html, "write the HTML report to FILE");
  cmd->add_option("--pdf", a->pdf, "write the PDF report to FILE (needs Chromium)");
  cmd->add_option("--mat", a->mat, "write the run as a MATLAB file (one run only)");
  cmd->add_option("--paper", a->paper, "paper size of the PDF: a4 or letter")->capture_default_str();
  cmd->add_option("--pdf-timeout", a->pdfTimeout, "seconds Chromium may take to print the PDF")
      ->check(CLI::Range(5, 3600))
      ->capture_default_str();
  cmd->footer("Without --html, --pdf or --mat the HTML report goes to standard output.");
  commands.add(cmd, [&ctx, a] {
    if (a->ids.size() > 8) throw BadInput("at most 8 runs make a comparison report; got " + std::to_string(a->ids.size()));
    for (long long id : a->ids)
      if (id <= 0) throw BadInput("run id " + std::to_string(id) + " is not a run id (a positive integer)");
    const auto paper = server::parsePaper(a->paper);
    if (!paper) throw BadInput("--paper '" + a->paper + "': allowed: a4, letter");
    if (!a->mat.empty() && a->ids.size() != 1) throw BadInput("--mat exports one run; got " + std::to_string(a->ids.size()));
    if (!fs::exists(a->db))
      throw BadInput("--db '" + a->db + "': no such file (give the database labd was started with: labd --db FILE)");
    db::Database database(a->db);

    std::vector<std::unique_ptr<lab::Recorder>> series;
    std::vector<server::ReportRun> runs;
    for (long long id : a->ids) {
      auto rec = database.getRun(id, true);
      if (!rec) throw BadInput("there is no run " + std::to_string(id) + " in '" + a->db + "'");
      series.push_back(database.loadSeries(id));
      json detail = server::detailJson(*rec);
      const auto notes = db::getAnnotations(database, id);
      if (!notes.notes.empty()) detail["report_notes"] = notes.notes;
      if (!notes.tags.empty()) detail["tags"] = notes.tags;
      runs.push_back({std::move(detail), series.back().get(), 0});
    }
    const auto& lib = ctx.library();
    auto lookup = [&](const std::string& id) { return lib.find(id); };
    server::ReportOptions opt;
    opt.paper = *paper;
    const std::string html = runs.size() == 1 ? server::runReportHtml(runs.front(), lookup(runs.front().detail.value("scenario", "")), opt)
                                              : server::compareReportHtml(runs, lookup, opt);
    if (!a->html.empty()) writeFile(a->html, html, "--html");
    if (!a->mat.empty()) server::writeRunMat(a->mat, runs.front(), lookup(runs.front().detail.value("scenario", "")));
    if (!a->pdf.empty()) {
      try {
        server::PdfOptions po;
        po.timeout = std::chrono::seconds(a->pdfTimeout);
        writeFile(a->pdf, server::htmlToPdf(html, po), "--pdf");
      } catch (const server::PdfError& e) {
        std::cerr << "labctl: no PDF: " << e.what() << "\n";
        return e.kind() == server::PdfError::Kind::unavailable ? kExitBadInput : kExitFailure;
      }
    }
    if (a->html.empty() && a->pdf.empty() && a->mat.empty()) std::cout << html;
    return kExitOk;
  });
}

}  // namespace rl::cli
