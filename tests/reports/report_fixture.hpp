// Test helpers for the reports: a short run of a preset, its detail as labd
// stores it, and checks of PDF files with poppler's pdftotext/pdftoppm (pages as PGM).
#pragma once

#include "robustlab/db/database.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/lab/run.hpp"
#include "robustlab/server/frames.hpp"
#include "robustlab/server/report.hpp"
#include "robustlab/server/run_manager.hpp"


#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace report_test {

namespace fs = std::filesystem;
using nlohmann::json;

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "rl-report-XXXXXX").string();
    path = mkdtemp(tmpl.data());
  }
  ~TempDir() { fs::remove_all(path); }
};

// A finished run of `scenario` (its first controller unless given), as labd would store it.
struct StoredRun {
  std::unique_ptr<rl::lab::Run> run;
  json detail;
  rl::server::ReportRun report() const { return {detail, &run->recorder(), 0}; }
};

inline StoredRun runPreset(const rl::lab::Scenario& s, long long id, double duration, const std::string& controller = "",
                           rl::ctrl::ParamValues params = {}) {
  rl::lab::RunOptions opt;
  opt.duration = duration;
  opt.controller = controller;
  opt.params = std::move(params);
  StoredRun out;
  auto ex = rl::lab::buildExperiment(s, opt);
  rl::db::RunRecord r;
  r.id = id;
  r.scenario = s.id;
  r.controller = ex.controllerId;
  r.mode = "fast";
  r.Ts = ex.plant->controlPeriod();
  r.duration = ex.duration;
  r.seed = ex.seed;
  r.createdAt = "2026-12-14T18:41:26.123Z";
  r.channels = rl::server::channelsJson(rl::lab::channelLayout(ex));
  r.joints = s.jointNames;
  r.conditions = rl::lab::conditionsJson(ex.controller->conditions());
  r.params = ex.controller->params();
  out.run = std::make_unique<rl::lab::Run>(std::move(ex));
  out.run->runToEnd();
  const auto metrics = rl::lab::runMetrics(*out.run);
  const json doc = rl::lab::runJson(*out.run, metrics);
  r.status = rl::lab::toString(out.run->status());
  r.endedAt = "2026-12-14T18:41:27.000Z";
  r.tEnd = out.run->end().t;
  r.steps = out.run->end().steps;
  r.cause = out.run->end().cause;
  r.rows = static_cast<long long>(out.run->recorder().published());
  r.events = doc.at("events");
  r.metrics = rl::server::storedMetrics(doc);
  out.detail = rl::server::detailJson(r);
  return out;
}

inline std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

inline bool haveTool(const char* name) { return sh(std::string("command -v ") + name + " >/dev/null 2>&1") == 0; }

// The text of page `page` (1-based) of a PDF, by pdftotext.
inline std::string pdfPageText(const fs::path& pdf, int page) {
  const fs::path out = pdf.string() + ".p" + std::to_string(page) + ".txt";
  sh("pdftotext -layout -f " + std::to_string(page) + " -l " + std::to_string(page) + " '" + pdf.string() + "' '" +
     out.string() + "' 2>/dev/null");
  return readFile(out);
}

inline int pdfPages(const fs::path& pdf) {
  const fs::path out = pdf.string() + ".info";
  sh("pdfinfo '" + pdf.string() + "' > '" + out.string() + "' 2>/dev/null");
  std::istringstream in(readFile(out));
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("Pages:", 0) == 0) return std::stoi(line.substr(6));
  return 0;
}

inline std::string pdfInfo(const fs::path& pdf) {
  const fs::path out = pdf.string() + ".info";
  sh("pdfinfo '" + pdf.string() + "' > '" + out.string() + "' 2>/dev/null");
  return readFile(out);
}

// A page as 8-bit grey levels.
struct Gray {
  int width = 0, height = 0;
  std::vector<unsigned char> px;
};

// A binary PGM (P5, maxval 255), as pdftoppm -gray writes it; empty when it is not one.
inline Gray decodePgm(const std::string& file) {
  Gray g;
  std::istringstream in(file);
  std::string magic;
  int maxval = 0;
  in >> magic >> g.width >> g.height >> maxval;
  if (magic != "P5" || maxval != 255 || g.width <= 0 || g.height <= 0) return {};
  in.get();  // the single white-space byte before the raster
  const std::size_t n = static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height);
  const auto at = static_cast<std::size_t>(in.tellg());
  if (file.size() < at + n) return {};
  g.px.assign(file.begin() + static_cast<std::ptrdiff_t>(at), file.begin() + static_cast<std::ptrdiff_t>(at + n));
  return g;
}

// The share of pixels darker than light grey.
inline double inkShare(const Gray& g) {
  if (g.px.empty()) return 0;
  std::size_t dark = 0;
  for (auto v : g.px) dark += v < 200;
  return static_cast<double>(dark) / static_cast<double>(g.px.size());
}

// Every page of a PDF rendered by pdftoppm to grey levels (PGM) at `dpi`.
inline std::vector<Gray> renderPages(const fs::path& pdf, int dpi = 30) {
  const fs::path prefix = pdf.string() + "-page";
  sh("pdftoppm -gray -r " + std::to_string(dpi) + " '" + pdf.string() + "' '" + prefix.string() + "' 2>/dev/null");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(pdf.parent_path()))
    if (e.path().string().rfind(prefix.string(), 0) == 0 && e.path().extension() == ".pgm") files.push_back(e.path());
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return a.string().size() != b.string().size() ? a.string().size() < b.string().size() : a < b;
  });
  std::vector<Gray> out;
  for (const auto& f : files) out.push_back(decodePgm(readFile(f)));
  return out;
}

}  // namespace report_test
