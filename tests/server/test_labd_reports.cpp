// Reports through labd and labctl, end to end: the HTML page with the
// author's notes (the run's annotations), the PDF (printed by Chromium where
// it is installed, a clear 503 where it is not), the MATLAB file, comparison
// reports, and `labctl report --db` writing the same report from the database.
#include "labd_client.hpp"

#include "robustlab/server/pdf.hpp"

#include <gtest/gtest.h>
#include <matio.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

using namespace labd_test;

namespace {

namespace fs = std::filesystem;

long long startFast(unsigned short port, json body) {
  body["mode"] = "fast";
  if (!body.contains("scenario")) body["scenario"] = "ch2-regulation";
  if (!body.contains("duration")) body["duration"] = 0.5;
  const auto r = post(port, "/api/runs", body);
  EXPECT_EQ(r.status, 201) << r.body;
  return r.j().value("id", 0LL);
}

json waitStored(unsigned short port, long long id) {
  json j;
  for (int i = 0; i < 1500; ++i) {
    j = get(port, "/api/runs/" + std::to_string(id)).j();
    if (j.value("stored", false)) return j;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return j;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

void writeFile(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

bool have(const char* tool) { return std::system((std::string("command -v ") + tool + " >/dev/null 2>&1").c_str()) == 0; }

std::string pdfText(const fs::path& pdf) {
  const fs::path txt = pdf.string() + ".txt";
  std::system(("pdftotext -layout '" + pdf.string() + "' '" + txt.string() + "' 2>/dev/null").c_str());
  return readFile(txt);
}

std::string pdfInfo(const fs::path& pdf) {
  const fs::path txt = pdf.string() + ".info";
  std::system(("pdfinfo '" + pdf.string() + "' > '" + txt.string() + "' 2>/dev/null").c_str());
  return readFile(txt);
}

struct Fixture {
  fs::path db = tempDb("reports");
  fs::path dir = db.parent_path();
};

TEST(LabdReports, HtmlReportWithNotesAndEveryPart) {
  Fixture f;
  Labd d(f.db);
  const auto p = d.port();
  const long long id = startFast(p, {{"controller", "ibsmc"}});
  waitStored(p, id);
  const std::string base = "/api/runs/" + std::to_string(id);
  // The author's notes (the run's annotations) are printed, escaped, in the report; so are its tags.
  auto set = request(p, http::verb::put, base + "/annotations",
                     json{{"notes", "Settles in 0.4 s; k <= 8 chatters less."}, {"tags", {"lab 1"}}}.dump());
  ASSERT_EQ(set.status, 200) << set.body;
  const auto r = get(p, base + "/report.html");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.contentType, "text/html; charset=utf-8");
  const auto& h = r.body;
  EXPECT_NE(h.find("<h1>Run " + std::to_string(id) + ": Integral backstepping sliding mode control</h1>"), std::string::npos);
  EXPECT_NE(h.find("k &lt;= 8 chatters less."), std::string::npos);
  EXPECT_NE(h.find("<th scope=\"row\">Tags</th><td>lab 1</td>"), std::string::npos);
  EXPECT_NE(h.find("Sections 2.2.4.2 and 2.3.4.1"), std::string::npos);
  EXPECT_NE(h.find("(2.19)"), std::string::npos);
  EXPECT_NE(h.find("labd 0.1.0, revision"), std::string::npos);
  EXPECT_NE(h.find("data-figure=\"signal:"), std::string::npos);
  EXPECT_NE(h.find("@page { size: A4"), std::string::npos);
  EXPECT_NE(get(p, base + "/report.html?paper=letter").body.find("@page { size: Letter"), std::string::npos);
  const auto badPaper = get(p, base + "/report.html?paper=a5");
  EXPECT_EQ(badPaper.status, 400);
  EXPECT_NE(badPaper.body.find("a4, letter"), std::string::npos);
  // The metric definitions the report uses are served to the dashboard.
  const auto defs = get(p, "/api/metrics").j();
  ASSERT_TRUE(defs["metrics"].is_array());
  EXPECT_EQ(defs["metrics"][0]["name"], "rise_time");
  const auto health = get(p, "/api/health").j();
  EXPECT_EQ(health["version"], "0.1.0");
  EXPECT_TRUE(health["revision"].is_string());
}

// Chromium's start and print take seconds on a quiet machine, a minute or more on a loaded one:
// labd and the client wait up to five minutes, and the test asserts what is printed, not how fast.
constexpr int kPdfSeconds = 300;

// What a student hands in: an IBSMC run on labd, a gain changed while it runs, notes written
// before the export; the report carries every part the lab report needs.
TEST(LabdReports, StudentReportOfAnIbsmcRunHasEveryPart) {
  Fixture f;
  Labd d(f.db);
  const auto p = d.port();
  const auto start = post(p, "/api/runs", json{{"scenario", "ch2-regulation"}, {"controller", "ibsmc"}, {"mode", "realtime"},
                                               {"duration", 3.0}, {"params", {{"k", {8, 8}}}}});
  ASSERT_EQ(start.status, 201) << start.body;
  const long long id = start.j().value("id", 0LL);
  const std::string base = "/api/runs/" + std::to_string(id);
  const auto patch = request(p, http::verb::patch, base + "/params", json{{"W", {80, 90}}}.dump());
  ASSERT_EQ(patch.status, 200) << patch.body;
  const auto ended = waitEnded(p, id, 120);
  ASSERT_EQ(ended.value("status", ""), "completed") << ended.dump();
  waitStored(p, id);
  ASSERT_EQ(request(p, http::verb::put, base + "/annotations",
                    json{{"notes", "The overshoot falls after W is lowered."}, {"tags", {"lab 2"}}}.dump())
                .status,
            200);
  const auto r = get(p, base + "/report.html");
  ASSERT_EQ(r.status, 200) << r.body;
  const auto& h = r.body;
  auto has = [&](const std::string& s) { return h.find(s) != std::string::npos; };
  // Title, date, software, backend.
  EXPECT_TRUE(has("<h1>Run " + std::to_string(id) + ": Integral backstepping sliding mode control</h1>"));
  EXPECT_TRUE(std::regex_search(h, std::regex("20[0-9]{2}-[0-9]{2}-[0-9]{2} [0-9]{2}:[0-9]{2} UTC")));
  EXPECT_TRUE(has("labd 0.1.0, revision"));
  EXPECT_TRUE(has("simulation"));
  // The preset with its thesis reference; the set-up table; the law with its equation numbers.
  EXPECT_TRUE(has("Sections 2.2.4.2 and 2.3.4.1"));
  EXPECT_TRUE(has("<h2>Set-up</h2>"));
  EXPECT_TRUE(has("Nominal model"));
  EXPECT_TRUE(has("Sensing"));
  EXPECT_TRUE(has("control period Ts"));
  EXPECT_TRUE(has("<pre class=\"law\">"));
  EXPECT_TRUE(has("(2.19)"));
  // The gains at the start (k as asked) and the change, with its time, old → new, tagged G1 in the plots.
  EXPECT_TRUE(has("<td><code>k</code></td>"));
  const auto g1 = h.find("<tr><td>G1</td>");
  ASSERT_NE(g1, std::string::npos) << "no G1 row in the events table";
  const std::string row = h.substr(g1, h.find("</tr>", g1) - g1);
  EXPECT_NE(row.find("W: 100, 100 → 80, 90"), std::string::npos) << row;
  EXPECT_TRUE(has(">G1</text>"));
  EXPECT_TRUE(has("<b>80, 90</b>"));  // W at the end
  // Stability conditions with verdict and margin; metrics with units and definitions, per joint.
  EXPECT_TRUE(has("<h2>Stability conditions</h2>"));
  EXPECT_TRUE(has("✓ holds") || has("✗ fails"));
  EXPECT_TRUE(has("<th class=\"num\">margin</th>"));
  EXPECT_TRUE(has("data-metric=\"rmse\""));
  EXPECT_TRUE(has("RMS error e_rms [rad]") || has("[rad]"));
  EXPECT_TRUE(has("joint q1") && has("joint q2"));
  // Plots: q against q_d per joint, e, τ and the sliding variable s.
  EXPECT_TRUE(has("data-figure=\"q:0\""));
  EXPECT_TRUE(has("data-figure=\"q:1\""));
  EXPECT_TRUE(has("data-figure=\"e:"));
  EXPECT_TRUE(has("data-figure=\"tau:"));
  EXPECT_TRUE(has("data-figure=\"signal:"));
  EXPECT_TRUE(has("sliding"));
  // The notes and tags.
  EXPECT_TRUE(has("The overshoot falls after W is lowered."));
  EXPECT_TRUE(has("<td>lab 2</td>"));
}

TEST(LabdReports, PdfOfARunAndOfAComparisonOrAClearReason) {
  Fixture f;
  Labd d(f.db, {"--pdf-timeout", std::to_string(kPdfSeconds)});
  const auto p = d.port();
  const long long a = startFast(p, {{"controller", "ibsmc"}}), b = startFast(p, {{"controller", "smc"}});
  waitStored(p, a);
  waitStored(p, b);
  const auto r = getWithin(p, "/api/runs/" + std::to_string(a) + "/report.pdf?paper=letter", kPdfSeconds + 30);
  if (!rl::server::findChromium()) {
    ASSERT_EQ(r.status, 503) << r.body;
    EXPECT_EQ(r.j()["error"], "pdf_unavailable");
    EXPECT_NE(r.body.find("apt-get install chromium"), std::string::npos);
    GTEST_SKIP() << "Chromium is not installed: the 503 and its reason were checked";
  }
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.contentType, "application/pdf");
  ASSERT_EQ(r.body.rfind("%PDF-", 0), 0u);
  const fs::path pdf = f.dir / "run.pdf";
  writeFile(pdf, r.body);
  if (have("pdftotext")) {
    EXPECT_NE(pdfText(pdf).find("Run " + std::to_string(a) + ": Integral backstepping sliding mode control"), std::string::npos);
    EXPECT_NE(pdfInfo(pdf).find("(letter)"), std::string::npos) << pdfInfo(pdf);
  }
  const auto c = getWithin(p, "/api/compare/report.pdf?ids=" + std::to_string(a) + "," + std::to_string(b), kPdfSeconds + 30);
  ASSERT_EQ(c.status, 200) << c.body;
  const fs::path cpdf = f.dir / "compare.pdf";
  writeFile(cpdf, c.body);
  if (have("pdftotext")) {
    EXPECT_NE(pdfText(cpdf).find("Comparison of runs " + std::to_string(a) + " and " + std::to_string(b)), std::string::npos);
    EXPECT_NE(pdfInfo(cpdf).find("(A4)"), std::string::npos);
  }
}

TEST(LabdReports, ComparisonNeedsTwoToEightRuns) {
  Fixture f;
  Labd d(f.db);
  const auto p = d.port();
  const long long a = startFast(p, {}), b = startFast(p, {{"controller", "smc"}});
  waitStored(p, a);
  waitStored(p, b);
  const auto one = get(p, "/api/compare/report.html?ids=" + std::to_string(a));
  EXPECT_EQ(one.status, 400);
  EXPECT_NE(one.body.find("2 to 8 runs"), std::string::npos);
  const auto two = get(p, "/api/compare/report.html?ids=" + std::to_string(a) + "," + std::to_string(b));
  ASSERT_EQ(two.status, 200);
  EXPECT_NE(two.body.find("<h2>Gains</h2>"), std::string::npos);
  EXPECT_NE(two.body.find("★"), std::string::npos);
  EXPECT_EQ(get(p, "/api/compare/report.html?ids=1,2,3,4,5,6,7,8,9").status, 400);
}

TEST(LabdReports, MatlabFileHoldsTheStoredSamples) {
  Fixture f;
  Labd d(f.db);
  const auto p = d.port();
  const long long id = startFast(p, {{"controller", "ibsmc"}});
  waitStored(p, id);
  const auto r = get(p, "/api/runs/" + std::to_string(id) + "/export.mat");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.contentType, "application/x-matlab-data");
  const fs::path file = f.dir / "run.mat";
  writeFile(file, r.body);
  const auto series = get(p, "/api/runs/" + std::to_string(id) + "/export.json").j();
  mat_t* mat = Mat_Open(file.c_str(), MAT_ACC_RDONLY);
  ASSERT_NE(mat, nullptr);
  const auto& channels = series["channels"];
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const std::string name = channels[c]["name"];
    matvar_t* v = Mat_VarRead(mat, name.c_str());
    ASSERT_NE(v, nullptr) << name;
    const auto& col = series["data"][c];
    ASSERT_EQ(v->dims[0], col.size()) << name;
    const auto* x = static_cast<const double*>(v->data);
    for (std::size_t i = 0; i < col.size(); i += 97) ASSERT_EQ(x[i], col[i].get<double>()) << name << "[" << i << "]";
    Mat_VarFree(v);
  }
  Mat_Close(mat);
}

TEST(LabctlReport, WritesTheReportFromTheDatabase) {
  Fixture f;
  long long id = 0, id2 = 0;
  {
    Labd d(f.db);
    id = startFast(d.port(), {{"controller", "ibsmc"}});
    id2 = startFast(d.port(), {{"controller", "smc"}});
    waitStored(d.port(), id);
    waitStored(d.port(), id2);
    request(d.port(), http::verb::put, "/api/runs/" + std::to_string(id) + "/annotations", json{{"notes", "from labctl"}}.dump());
  }
  const fs::path html = f.dir / "cli.html", mat = f.dir / "cli.mat", pdf = f.dir / "cli.pdf", out = f.dir / "cli.out";
  const std::string labctl = LABCTL_PATH;
  auto run = [&](const std::string& args) {
    return std::system((labctl + " report " + args + " > '" + out.string() + "' 2>&1").c_str());
  };
  ASSERT_EQ(run(std::to_string(id) + " --db '" + f.db.string() + "' --html '" + html.string() + "' --mat '" + mat.string() + "'"), 0)
      << readFile(out);
  const std::string h = readFile(html);
  EXPECT_NE(h.find("<h1>Run " + std::to_string(id) + ": Integral backstepping sliding mode control</h1>"), std::string::npos);
  EXPECT_NE(h.find("from labctl"), std::string::npos);
  EXPECT_EQ(readFile(mat).substr(0, 6), "MATLAB");
  // Bad input: exit 2 with the reason.
  EXPECT_EQ(WEXITSTATUS(run("999 --db '" + f.db.string() + "'")), 2);
  EXPECT_NE(readFile(out).find("there is no run 999"), std::string::npos);
  EXPECT_EQ(WEXITSTATUS(run(std::to_string(id) + " --db '" + f.db.string() + "' --paper a5")), 2);
  EXPECT_EQ(WEXITSTATUS(run(std::to_string(id) + " --db '" + (f.dir / "nope.db").string() + "'")), 2);
  // The PDF, A4 by default; a comparison from two ids.
  const int rc = run(std::to_string(id) + " " + std::to_string(id2) + " --db '" + f.db.string() + "' --pdf '" + pdf.string() +
                    "' --pdf-timeout " + std::to_string(kPdfSeconds));
  if (!rl::server::findChromium()) {
    EXPECT_EQ(WEXITSTATUS(rc), 2);
    EXPECT_NE(readFile(out).find("apt-get install chromium"), std::string::npos);
    GTEST_SKIP() << "Chromium is not installed: the reason was checked";
  }
  ASSERT_EQ(rc, 0) << readFile(out);
  EXPECT_EQ(readFile(pdf).substr(0, 5), "%PDF-");
  if (have("pdftotext")) {
    EXPECT_NE(pdfText(pdf).find("Comparison of runs " + std::to_string(id) + " and " + std::to_string(id2)), std::string::npos);
  }
}

}  // namespace
