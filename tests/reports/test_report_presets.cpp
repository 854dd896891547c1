// The report of every shipped preset renders, complete, as HTML; printed by
// headless Chromium (when installed) its pages are A4, not blank and carry
// the title. The presets run for a short time each so the test stays quick;
// the PDF is printed once for all of them (Chromium's start-up is seconds).
#include "report_fixture.hpp"
#include "text.hpp"

#include "robustlab/controllers/registry.hpp"
#include "robustlab/lab/metric_defs.hpp"
#include "robustlab/server/pdf.hpp"

#include <gtest/gtest.h>

#include <regex>
#include <set>

namespace {

using namespace report_test;
using rl::server::ReportRun;

// A few control periods of every preset, at least 0.3 s.
double shortDuration(const rl::lab::Scenario& s) { return std::max(0.3, 12 * s.controlPeriod); }

struct PresetReport {
  std::string id, title, html;
  StoredRun run;
};

std::vector<PresetReport>& presetReports() {
  static std::vector<PresetReport> all = [] {
    std::vector<PresetReport> out;
    rl::lab::ScenarioLibrary lib;
    long long id = 100;
    for (const auto& s : lib.all()) {
      PresetReport p;
      p.id = s.id;
      p.run = runPreset(s, ++id, shortDuration(s));
      // A gain change with its author, so that every report has a labelled event.
      const auto& params = p.run.detail["params"];
      const std::string first = params.begin().key();
      p.run.detail["events"].push_back({{"t", 0.1}, {"name", first}, {"old", params[first]}, {"new", params[first]}, {"by", "ana"}});
      p.run.detail["report_notes"] = "Notes of " + s.id + ": <b>not markup</b>";
      p.title = rl::server::runReportTitle(p.run.detail);
      p.html = rl::server::runReportHtml(p.run.report(), lib.find(s.id), {rl::server::Paper::a4, "2026-12-14T19:00:00Z"});
      out.push_back(std::move(p));
    }
    return out;
  }();
  return all;
}

TEST(PresetReports, EveryShippedPresetRendersTheFullContent) {
  const auto& reports = presetReports();
  ASSERT_GE(reports.size(), 10u);
  rl::lab::ScenarioLibrary lib;
  for (const auto& p : reports) {
    SCOPED_TRACE(p.id);
    const auto& h = p.html;
    const auto* s = lib.find(p.id);
    const auto* c = rl::ctrl::findController(p.run.detail["controller"].get<std::string>());
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(h.rfind("<!doctype html>", 0), 0u);
    EXPECT_NE(h.find("<h1>" + rl::server::report::esc(p.title) + "</h1>"), std::string::npos);
    EXPECT_NE(h.find(rl::server::report::esc(s->thesis)), std::string::npos);     // the thesis reference
    EXPECT_NE(h.find("<h2>Set-up</h2>"), std::string::npos);                       // plant, nominal model, sensing, timing
    EXPECT_NE(h.find("Nominal model"), std::string::npos);
    EXPECT_NE(h.find("Sensing"), std::string::npos);
    EXPECT_NE(h.find("control period Ts"), std::string::npos);
    EXPECT_NE(h.find("<pre class=\"law\">"), std::string::npos);                  // the law as the header writes it
    const auto firstLawLine = c->info.lawText.substr(0, c->info.lawText.find('\n'));
    EXPECT_NE(h.find(rl::server::report::esc(firstLawLine)), std::string::npos);
    EXPECT_NE(h.find("labd 0.1.0, revision"), std::string::npos);                // software and revision
    EXPECT_NE(h.find("simulation"), std::string::npos);                           // backend
    EXPECT_NE(h.find(">ana<"), std::string::npos);                                // who changed the gain
    EXPECT_NE(h.find(">G1</text>"), std::string::npos);                           // the change labelled in the plots
    EXPECT_NE(h.find("&lt;b&gt;not markup&lt;/b&gt;"), std::string::npos);       // the notes, escaped
    EXPECT_NE(h.find("<h2>Stability conditions</h2>"), std::string::npos);
    // Metrics with their definitions.
    EXPECT_NE(h.find(std::string(rl::lab::findMetricDef("rmse")->definition)), std::string::npos);
    EXPECT_NE(h.find("data-metric=\"tv\""), std::string::npos);
    // A figure for every group of channels: q against q_d (or x against x_d) per joint, e, τ,
    // the controller's signals; diagnostics (true state, velocity estimates) only in the exports.
    std::set<std::string> groups;
    for (const auto& ch : p.run.run->recorder().channels()) groups.insert(ch.group);
    EXPECT_TRUE(groups.count("tau"));
    for (const auto& g : groups) {
      if (g == "time" || g == "q_true" || g == "dq" || g == "dq_true" || g == "dq_d" || (g.ends_with("_d") && groups.count(g.substr(0, g.size() - 2))))
        continue;  // not plotted, or a reference drawn with its group
      EXPECT_NE(h.find("data-figure=\"" + g + ":"), std::string::npos) << "no figure of group " << g;
    }
    if (groups.count("q_d")) {
      EXPECT_NE(h.find("data-figure=\"q:0\""), std::string::npos);
    }
    // Plain words: no internal notes, no raw floating-point exponents, no NaN.
    EXPECT_EQ(h.find("SPEC"), std::string::npos);
    EXPECT_FALSE(std::regex_search(h, std::regex(">[-−]?[0-9.]+e[-+][0-9]+<"))) << "an exponent-notation number";
    EXPECT_EQ(h.find(">nan<"), std::string::npos);
    // Absent fields render nothing.
    EXPECT_EQ(h.find("Run by"), std::string::npos);
    EXPECT_EQ(h.find("<h2>Grade</h2>"), std::string::npos);
    EXPECT_EQ(h.find("<script"), std::string::npos);
  }
}

TEST(PresetReports, FieldsOfOtherFeaturesAppearWhenTheRecordHasThem) {
  rl::lab::ScenarioLibrary lib;
  auto run = runPreset(lib.get("ch2-regulation"), 7, 0.3);
  run.detail["owner"] = {{"id", 3}, {"username", "ana"}, {"display_name", "Ana Costa"}};
  run.detail["class"] = "Robust control 2026";
  run.detail["exercise"] = {{"id", "ex1"}, {"title", "Tune IBSMC"}};
  run.detail["task"] = "Step response";
  run.detail["grade"] = {{"score", 8.5}, {"max", 10}, {"passed", true},
                         {"criteria", json::array({{{"name", "settling time below 1 s"}, {"points", 5}, {"max", 5}, {"passed", true}}})}};
  run.detail["status"] = "estopped";
  run.detail["backend"] = "hardware";
  run.detail["hardware"] = {{"port", "/dev/ttyUSB0"}, {"health", {{"overruns", 2}, {"mean_cycle_ms", 4.1}}}};
  run.detail["events"].push_back({{"t", 0.2}, {"kind", "safety"}, {"type", "emergency_stop"}, {"safety", true}});
  const auto h = rl::server::runReportHtml(run.report(), lib.find("ch2-regulation"));
  EXPECT_NE(h.find("Ana Costa"), std::string::npos);
  EXPECT_NE(h.find("Robust control 2026"), std::string::npos);
  EXPECT_NE(h.find("Tune IBSMC"), std::string::npos);
  EXPECT_NE(h.find("Step response"), std::string::npos);
  EXPECT_NE(h.find("<b>8.5</b> of 10"), std::string::npos);
  EXPECT_NE(h.find("settling time below 1 s"), std::string::npos);
  EXPECT_NE(h.find("ended by an emergency stop"), std::string::npos);
  EXPECT_NE(h.find("hardware: the real arm"), std::string::npos);
  EXPECT_NE(h.find("health.overruns"), std::string::npos);
  EXPECT_NE(h.find(">S1</text>"), std::string::npos);
  EXPECT_NE(h.find("emergency stop"), std::string::npos);
}

TEST(PresetReports, ComparisonMarksTheBestAndTheRatioToTheFirst) {
  rl::lab::ScenarioLibrary lib;
  const auto& s = lib.get("ch2-regulation");
  std::vector<StoredRun> runs;
  runs.push_back(runPreset(s, 1, 1.0, "smc"));
  runs.push_back(runPreset(s, 2, 1.0, "ibsmc"));
  runs.push_back(runPreset(s, 3, 1.0, "ibsmc", {{"k", {16}}}));
  std::vector<ReportRun> rr;
  for (const auto& r : runs) rr.push_back(r.report());
  const auto h = rl::server::compareReportHtml(rr, [&](const std::string& id) { return lib.find(id); });
  EXPECT_NE(h.find("<h1>Comparison of runs 1, 2 and 3</h1>"), std::string::npos);
  EXPECT_NE(h.find("★ "), std::string::npos);
  EXPECT_NE(h.find(" <span class=\"muted\">×"), std::string::npos);
  // TV is one row per joint; SMC chatters, so the best TV is one of the IBSMC runs.
  const auto row = h.find("data-metric=\"tv\"");
  ASSERT_NE(row, std::string::npos);
  const auto rowEnd = h.find("</tr>", row);
  const std::string tv = h.substr(row, rowEnd - row);
  const auto star = tv.find("★");
  ASSERT_NE(star, std::string::npos);
  EXPECT_GT(star, tv.find("</td><td class=\"num\">"));  // not in the SMC column
  // Gains side by side, with the differing k in bold, and the three runs overlaid in each figure.
  EXPECT_NE(h.find("<h2>Gains</h2>"), std::string::npos);
  EXPECT_NE(h.find("run 3 (ibsmc)"), std::string::npos);
  EXPECT_NE(h.find("run 1 (smc)"), std::string::npos);
  EXPECT_NE(h.find("qd1 reference"), std::string::npos);
  EXPECT_NE(h.find("Integral backstepping sliding mode control"), std::string::npos);
  EXPECT_NE(h.find("Conventional sliding mode control"), std::string::npos);
}

// One document holding every preset's report, each from a new page.
std::string combined(const std::vector<PresetReport>& reports) {
  const auto& first = reports.front().html;
  std::string out = first.substr(0, first.find("<body>") + 6);
  for (std::size_t i = 0; i < reports.size(); ++i) {
    const auto& h = reports[i].html;
    const auto a = h.find("<body>") + 6, b = h.rfind("</body>");
    out += "<section style=\"break-before: page\">" + h.substr(a, b - a) + "</section>";
  }
  return out + "</body></html>";
}

TEST(PresetReports, PrintedByChromiumThePagesCarryTheTitlesAndAreNotBlank) {
  if (!rl::server::findChromium()) GTEST_SKIP() << rl::server::chromiumHowTo();
  if (!haveTool("pdftotext") || !haveTool("pdftoppm")) GTEST_SKIP() << "needs poppler-utils (pdftotext, pdftoppm)";
  const auto& reports = presetReports();
  TempDir dir;
  const fs::path pdf = dir.path / "presets.pdf";
  {
    std::ofstream f(pdf, std::ios::binary);
    // Every preset in one document: a minute on a quiet machine; the timeout leaves room for a loaded one.
    rl::server::PdfOptions opt;
    opt.timeout = std::chrono::minutes(8);
    f << rl::server::htmlToPdf(combined(reports), opt);
  }
  EXPECT_NE(pdfInfo(pdf).find("(A4)"), std::string::npos) << pdfInfo(pdf);
  const int pages = pdfPages(pdf);
  ASSERT_GE(pages, static_cast<int>(reports.size()));
  // Each report starts on a page whose text holds its title (a long title wraps, at a hyphen too).
  auto flat = [](const std::string& t) {
    return std::regex_replace(std::regex_replace(t, std::regex("-\\s+"), "-"), std::regex("\\s+"), " ");
  };
  std::size_t found = 0;
  for (int p = 1; p <= pages && found < reports.size(); ++p) {
    const std::string text = flat(pdfPageText(pdf, p));
    if (text.find(flat(reports[found].title)) != std::string::npos && text.find("Summary") != std::string::npos) ++found;
  }
  EXPECT_EQ(found, reports.size()) << "titles found in order: " << found << "; looking for '"
                                   << (found < reports.size() ? reports[found].title : "") << "'; page 1 reads: "
                                   << pdfPageText(pdf, 1).substr(0, 400);
  // No figure is split across pages: its last legend entry (at the figure's top) is on the
  // page of its caption (at its bottom), for every figure of every report.
  std::vector<int> startPage;
  for (int p = 1, r = 0; p <= pages && r < static_cast<int>(reports.size()); ++p)
    if (flat(pdfPageText(pdf, p)).find(flat(reports[static_cast<std::size_t>(r)].title)) != std::string::npos)
      startPage.push_back(p), ++r;
  ASSERT_EQ(startPage.size(), reports.size());
  std::vector<std::string> pageText(static_cast<std::size_t>(pages) + 1);
  for (int p = 1; p <= pages; ++p) pageText[static_cast<std::size_t>(p)] = flat(pdfPageText(pdf, p));
  // (The figures found by plain search: std::regex recurses per character on long inputs.)
  const std::regex legend("<text x=\"[0-9.]+\" y=\"[0-9.]+\">([^<]+)</text>"), number("<b>Figure ([0-9]+)\\.</b>");
  int checked = 0;
  for (std::size_t r = 0; r < reports.size(); ++r) {
    const int first = startPage[r], last = r + 1 < reports.size() ? startPage[r + 1] - 1 : pages;
    const auto& h = reports[r].html;
    for (auto a = h.find("<figure "); a != std::string::npos; a = h.find("<figure ", a + 1)) {
      const auto svgEnd = h.find("</svg>", a), end = h.find("</figure>", a);
      if (svgEnd == std::string::npos || end == std::string::npos) break;
      // The legend entries are the SVG's last texts; the caption follows the SVG.
      const auto legendFrom = h.rfind("<line x1=", h.rfind("<text x=", svgEnd));
      const std::string legendPart = h.substr(legendFrom, svgEnd - legendFrom), captionPart = h.substr(svgEnd, end - svgEnd);
      std::smatch lm, nm;
      if (!std::regex_search(legendPart, lm, legend) || !std::regex_search(captionPart, nm, number)) continue;
      const std::string caption = "Figure " + nm[1].str() + ". ", label = flat(lm[1].str());
      int at = 0;
      for (int p = first; p <= last && !at; ++p)
        if (pageText[static_cast<std::size_t>(p)].find(caption) != std::string::npos) at = p;
      ASSERT_NE(at, 0) << reports[r].id << ": no page with '" << caption << "'";
      EXPECT_NE(pageText[static_cast<std::size_t>(at)].find(label), std::string::npos)
          << reports[r].id << ": " << caption << "split: its legend '" << label << "' is not on its page " << at;
      ++checked;
    }
  }
  EXPECT_GT(checked, static_cast<int>(3 * reports.size()));
  const auto images = renderPages(pdf);
  ASSERT_EQ(static_cast<int>(images.size()), pages);
  for (std::size_t i = 0; i < images.size(); ++i) {
    EXPECT_GT(images[i].width, 100) << "page " << i + 1;
    EXPECT_GT(inkShare(images[i]), 0.005) << "page " << i + 1 << " is blank";
  }
}

}  // namespace
