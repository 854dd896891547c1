// Test helpers for the reports: a short run of a preset, its detail as labd
// stores it, and checks of PDF files with poppler's pdftotext/pdftoppm.
#pragma once

#include "robustlab/db/database.hpp"
#include "robustlab/lab/output.hpp"
#include "robustlab/lab/run.hpp"
#include "robustlab/server/frames.hpp"
#include "robustlab/server/report.hpp"
#include "robustlab/server/run_manager.hpp"

#include <zlib.h>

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

// An 8-bit grayscale PNG (as pdftoppm -png -gray writes it) decoded with zlib.
struct Gray {
  int width = 0, height = 0;
  std::vector<unsigned char> px;
};

inline std::uint32_t be32(const unsigned char* p) {
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) | p[3];
}

inline Gray decodeGrayPng(const std::string& file) {
  Gray g;
  const auto* d = reinterpret_cast<const unsigned char*>(file.data());
  if (file.size() < 8 || file.compare(1, 3, "PNG") != 0) return g;
  std::string idat;
  int bitDepth = 0, colorType = -1;
  for (std::size_t i = 8; i + 8 <= file.size();) {
    const std::uint32_t len = be32(d + i);
    const std::string type = file.substr(i + 4, 4);
    if (i + 12 + len > file.size()) break;
    if (type == "IHDR") {
      g.width = static_cast<int>(be32(d + i + 8));
      g.height = static_cast<int>(be32(d + i + 12));
      bitDepth = d[i + 16];
      colorType = d[i + 17];
    } else if (type == "IDAT") {
      idat.append(file, i + 8, len);
    }
    i += 12 + len;
  }
  if (bitDepth != 8 || colorType != 0 || g.width <= 0) return {};
  const std::size_t stride = static_cast<std::size_t>(g.width) + 1;
  std::vector<unsigned char> raw(stride * static_cast<std::size_t>(g.height));
  uLongf n = raw.size();
  if (uncompress(raw.data(), &n, reinterpret_cast<const Bytef*>(idat.data()), idat.size()) != Z_OK || n != raw.size()) return {};
  g.px.assign(static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height), 0);
  const std::size_t w = static_cast<std::size_t>(g.width);
  for (std::size_t y = 0; y < static_cast<std::size_t>(g.height); ++y) {
    const unsigned char f = raw[y * stride];
    for (std::size_t x = 0; x < w; ++x) {
      const int a = x ? g.px[y * w + x - 1] : 0, b = y ? g.px[(y - 1) * w + x] : 0, c = x && y ? g.px[(y - 1) * w + x - 1] : 0;
      int v = raw[y * stride + 1 + x];
      switch (f) {
        case 1: v += a; break;
        case 2: v += b; break;
        case 3: v += (a + b) / 2; break;
        case 4: {
          const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
          v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
          break;
        }
        default: break;
      }
      g.px[y * w + x] = static_cast<unsigned char>(v & 0xFF);
    }
  }
  return g;
}

// The share of pixels darker than light grey.
inline double inkShare(const Gray& g) {
  if (g.px.empty()) return 0;
  std::size_t dark = 0;
  for (auto v : g.px) dark += v < 200;
  return static_cast<double>(dark) / static_cast<double>(g.px.size());
}

// Every page of a PDF rendered by pdftoppm to grayscale PNG at `dpi`.
inline std::vector<Gray> renderPages(const fs::path& pdf, int dpi = 30) {
  const fs::path prefix = pdf.string() + "-page";
  sh("pdftoppm -png -gray -r " + std::to_string(dpi) + " '" + pdf.string() + "' '" + prefix.string() + "' 2>/dev/null");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(pdf.parent_path()))
    if (e.path().string().rfind(prefix.string(), 0) == 0 && e.path().extension() == ".png") files.push_back(e.path());
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return a.string().size() != b.string().size() ? a.string().size() < b.string().size() : a < b;
  });
  std::vector<Gray> out;
  for (const auto& f : files) out.push_back(decodeGrayPng(readFile(f)));
  return out;
}

}  // namespace report_test
