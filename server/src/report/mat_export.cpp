// MATLAB export with matio (mat_export.hpp).
#include "robustlab/server/mat_export.hpp"

#include "model.hpp"
#include "text.hpp"
#include "robustlab/server/build_info.hpp"

#include <matio.h>

#include <cctype>
#include <cstdio>

#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

namespace rl::server {

namespace fs = std::filesystem;
using nlohmann::json;

std::string matlabName(const std::string& name) {
  std::string out;
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) || c == '_' ? c : '_';
  if (out.empty() || !std::isalpha(static_cast<unsigned char>(out.front()))) out = "x" + out;
  if (out.size() > 63) out.resize(63);
  return out;
}

namespace {

// matio variables own their data (copied at creation) and free their fields.
struct VarDeleter {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using Var = std::unique_ptr<matvar_t, VarDeleter>;

Var doubles(const char* name, const std::vector<double>& v, bool column) {
  size_t dims[2] = {column ? v.size() : 1, column ? 1 : v.size()};
  return Var(Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(v.data()), 0));
}

Var scalar(const char* name, double x) { return doubles(name, {x}, false); }

// UTF-8 → UTF-16 code units: MATLAB's own character data.
std::vector<std::uint16_t> utf16(const std::string& s) {
  std::vector<std::uint16_t> out;
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    std::uint32_t cp = 0xFFFD;
    std::size_t n = 1;
    if (c < 0x80) cp = c;
    else if ((c >> 5) == 0x6 && i + 1 < s.size()) cp = ((c & 0x1Fu) << 6) | (s[i + 1] & 0x3Fu), n = 2;
    else if ((c >> 4) == 0xE && i + 2 < s.size()) cp = ((c & 0x0Fu) << 12) | ((s[i + 1] & 0x3Fu) << 6) | (s[i + 2] & 0x3Fu), n = 3;
    else if ((c >> 3) == 0x1E && i + 3 < s.size())
      cp = ((c & 0x07u) << 18) | ((s[i + 1] & 0x3Fu) << 12) | ((s[i + 2] & 0x3Fu) << 6) | (s[i + 3] & 0x3Fu), n = 4;
    if (cp >= 0x10000) {
      cp -= 0x10000;
      out.push_back(static_cast<std::uint16_t>(0xD800 + (cp >> 10)));
      out.push_back(static_cast<std::uint16_t>(0xDC00 + (cp & 0x3FF)));
    } else {
      out.push_back(static_cast<std::uint16_t>(cp));
    }
    i += n;
  }
  return out;
}

Var text(const char* name, const std::string& s) {
  auto u = utf16(s);
  size_t dims[2] = {1, u.size()};
  return Var(Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT16, 2, dims, u.empty() ? nullptr : u.data(), 0));
}

std::vector<double> numbers(const json& v) {
  std::vector<double> out;
  if (v.is_number()) out.push_back(v.get<double>());
  else if (v.is_array())
    for (const auto& x : v) out.push_back(x.is_number() ? x.get<double>() : std::numeric_limits<double>::quiet_NaN());
  return out;
}

// A 1×1 struct from (field, value) pairs; unique MATLAB field names.
class StructBuilder {
 public:
  void add(const std::string& field, Var v) {
    std::string f = matlabName(field);
    while (!names_.insert(f).second) f += "_";
    fields_.push_back(f);
    vars_.push_back(std::move(v));
  }
  Var build(const char* name) {
    std::vector<const char*> f;
    for (auto& s : fields_) f.push_back(s.c_str());
    f.push_back(nullptr);
    size_t dims[2] = {1, 1};
    Var s(Mat_VarCreateStruct2(name, 2, dims, f.data()));
    for (std::size_t i = 0; i < vars_.size(); ++i) Mat_VarSetStructFieldByIndex(s.get(), i, 0, vars_[i].release());
    return s;
  }

 private:
  std::vector<std::string> fields_;
  std::set<std::string> names_;
  std::vector<Var> vars_;
};

// A 1×N struct array with fixed fields; rows[i][j] is field j of element i.
Var structArray(const char* name, const std::vector<const char*>& fields, std::vector<std::vector<Var>> rows) {
  std::vector<const char*> f(fields);
  f.push_back(nullptr);
  size_t dims[2] = {1, rows.size()};
  Var s(Mat_VarCreateStruct2(name, 2, dims, f.data()));
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = 0; j < fields.size(); ++j) Mat_VarSetStructFieldByIndex(s.get(), j, i, rows[i][j].release());
  return s;
}

void write(mat_t* mat, Var v, const std::string& what) {
  if (!v || Mat_VarWrite(mat, v.get(), MAT_COMPRESSION_ZLIB) != 0)
    throw std::runtime_error("cannot write '" + what + "' into the MATLAB file");
}

}  // namespace

void writeRunMat(const fs::path& file, const ReportRun& run, const lab::Scenario* scenario) {
  const json& d = run.detail;
  struct MatCloser {
    void operator()(mat_t* m) const { Mat_Close(m); }
  };
  std::unique_ptr<mat_t, MatCloser> mat(
      Mat_CreateVer(file.c_str(), "MATLAB 5.0 MAT-file, written by RobustLab labd", MAT_FT_MAT5));
  if (!mat) throw std::runtime_error("cannot create the MATLAB file '" + file.string() + "'");

  // The samples, one column vector per channel.
  const lab::Recorder* rec = run.series;
  const std::size_t rows = rec ? (run.rows ? std::min(run.rows, rec->published()) : rec->published()) : 0;
  std::set<std::string> used;
  StructBuilder channels;
  if (rec) {
    std::vector<double> col(rows);
    for (std::size_t c = 0; c < rec->channelCount(); ++c) {
      const auto& ch = rec->channels()[c];
      std::string name = matlabName(ch.name);
      while (!used.insert(name).second) name += "_";
      for (std::size_t r = 0; r < rows; ++r) col[r] = rec->at(r, c);
      write(mat.get(), doubles(name.c_str(), col, true), name);
      StructBuilder info;
      info.add("unit", text("unit", ch.unit));
      info.add("group", text("group", ch.group));
      info.add("joint", scalar("joint", ch.joint + 1));
      info.add("description", text("description", ch.description));
      channels.add(name, info.build(name.c_str()));
    }
  }
  write(mat.get(), channels.build("channels"), "channels");

  StructBuilder r;
  r.add("id", scalar("id", static_cast<double>(d.value("id", 0LL))));
  for (const char* k : {"scenario", "controller", "status", "backend", "mode", "created_at"})
    r.add(k, text(k, d.value(k, std::string())));
  r.add("ended_at", text("ended_at", d.contains("ended_at") && d["ended_at"].is_string() ? d["ended_at"].get<std::string>() : ""));
  r.add("seed", scalar("seed", static_cast<double>(d.value("seed", 0ULL))));
  for (const char* k : {"duration", "Ts", "speed"}) r.add(k, scalar(k, d.value(k, 0.0)));
  const json end = d.value("end", json());
  r.add("t_end", scalar("t_end", end.is_object() ? end.value("t", 0.0) : d.value("t", 0.0)));
  r.add("cause", text("cause", end.is_object() ? end.value("cause", std::string()) : std::string()));
  r.add("notes", text("notes", d.contains("report_notes") && d["report_notes"].is_string() ? d["report_notes"].get<std::string>() : ""));
  r.add("labd_version", text("labd_version", std::string(labdVersion())));
  r.add("git_revision", text("git_revision", std::string(gitRevision())));
  write(mat.get(), r.build("run"), "run");

  const json params = d.value("params", json::object());
  json last = params;
  StructBuilder p, pEnd;
  for (const auto& e : d.value("events", json::array()))
    if (report::isGainChange(e)) last[e["name"].get<std::string>()] = e["new"];
  for (const auto& [k, v] : params.items()) p.add(k, doubles(k.c_str(), numbers(v), false));
  for (const auto& [k, v] : last.items()) pEnd.add(k, doubles(k.c_str(), numbers(v), false));
  write(mat.get(), p.build("params"), "params");
  write(mat.get(), pEnd.build("params_end"), "params_end");

  std::vector<std::vector<Var>> evRows;
  for (const auto& e : d.value("events", json::array())) {
    if (!e.is_object()) continue;
    const bool gain = report::isGainChange(e);
    std::vector<Var> row;
    row.push_back(scalar("t", e.value("t", 0.0)));
    row.push_back(text("kind", gain ? "gain" : e.value("kind", std::string("event"))));
    row.push_back(text("name", e.value("name", e.value("type", std::string()))));
    row.push_back(doubles("old", numbers(e.value("old", json())), false));
    row.push_back(doubles("new", numbers(e.value("new", json())), false));
    row.push_back(text("what", e.value("message", e.value("detail", std::string()))));
    row.push_back(text("by", report::labelOf(e.value("by", e.value("user", json())))));
    evRows.push_back(std::move(row));
  }
  write(mat.get(), structArray("events", {"t", "kind", "name", "old", "new", "what", "by"}, std::move(evRows)), "events");

  // metrics.<joint>.<metric> and, for task-space runs, axes.<axis>.<metric>
  // (undefined values NaN, their reasons in .undefined).
  const auto entries = report::metricEntries(d);
  auto metricsStruct = [](const json& list, const char* structName) {
    StructBuilder all;
    for (const auto& j : list) {
      StructBuilder entry, undefined;
      const json values = j.value("metrics", json::object());
      for (const auto& [k, v] : values.items()) {
        entry.add(k, scalar(k.c_str(), v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN()));
        if (!v.is_number()) undefined.add(k, text(k.c_str(), j.value("reasons", json::object()).value(k, std::string())));
      }
      entry.add("undefined", undefined.build("undefined"));
      const std::string jn = j.value("name", std::string("joint"));
      all.add(jn, entry.build(matlabName(jn).c_str()));
    }
    return all.build(structName);
  };
  write(mat.get(), metricsStruct(entries.joints, "metrics"), "metrics");
  if (!entries.axes.empty()) write(mat.get(), metricsStruct(entries.axes, "axes"), "axes");

  std::vector<std::vector<Var>> cRows;
  for (const auto& c : d.value("conditions", json::array())) {
    std::vector<Var> row;
    row.push_back(text("id", c.value("id", std::string())));
    row.push_back(text("equation", c.value("equation", std::string())));
    row.push_back(text("statement", c.value("statement", std::string())));
    row.push_back(scalar("holds", c.value("holds", false) ? 1.0 : 0.0));
    row.push_back(scalar("margin", c.value("margin", 0.0)));
    row.push_back(text("detail", c.value("detail", std::string())));
    cRows.push_back(std::move(row));
  }
  write(mat.get(), structArray("conditions", {"id", "equation", "statement", "holds", "margin", "detail"}, std::move(cRows)),
        "conditions");

  StructBuilder s;
  s.add("id", text("id", d.value("scenario", std::string())));
  s.add("title", text("title", scenario ? scenario->title : ""));
  s.add("thesis", text("thesis", scenario ? scenario->thesis : ""));
  s.add("description", text("description", scenario ? scenario->description : ""));
  write(mat.get(), s.build("scenario"), "scenario");
}

std::string runMatBytes(const ReportRun& run, const lab::Scenario* scenario) {
  std::string tmpl = (fs::temp_directory_path() / "robustlab-mat-XXXXXX").string();
  const int fd = mkstemp(tmpl.data());
  if (fd < 0) throw std::runtime_error("cannot create a temporary file for the MATLAB export");
  close(fd);
  struct Remove {
    std::string p;
    ~Remove() { std::remove(p.c_str()); }
  } remove{tmpl};
  writeRunMat(tmpl, run, scenario);
  std::ifstream in(tmpl, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace rl::server
