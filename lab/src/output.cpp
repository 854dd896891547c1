#include "robustlab/lab/output.hpp"

#include "robustlab/lab/metrics.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <string_view>

namespace rl::lab {

std::string formatNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

void writeCsvHeader(const Recorder& rec, std::ostream& out) {
  const auto& ch = rec.channels();
  for (std::size_t i = 0; i < ch.size(); ++i) out << (i ? "," : "") << ch[i].name;
  out << '\n';
}

void writeCsvRows(const Recorder& rec, std::ostream& out, std::size_t first, std::size_t last) {
  const std::size_t end = std::min(last, rec.published());
  std::string line;
  char buf[32];
  for (std::size_t r = first; r < end; ++r) {
    line.clear();
    const auto row = rec.row(r);
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (i) line += ',';
      if (std::isfinite(row[i])) {
        auto res = std::to_chars(buf, buf + sizeof buf, row[i]);
        line.append(buf, res.ptr);
      } else {
        line += formatNumber(row[i]);
      }
    }
    line += '\n';
    out << line;
  }
}

void writeCsv(const Recorder& rec, std::ostream& out, std::size_t first, std::size_t last) {
  writeCsvHeader(rec, out);
  writeCsvRows(rec, out, first, last ? std::min(last, rec.published()) : rec.published());
}

nlohmann::json paramSpecJson(const ctrl::ParamSpec& s) {
  return {{"name", s.name},
          {"symbol", s.symbol},
          {"unit", s.unit},
          {"shape", s.shape == ctrl::Shape::scalar ? "scalar" : "per_joint"},
          {"kind", s.kind == ctrl::ParamKind::integer ? "integer" : "real"},
          {"default", s.defaultValue},
          {"min", s.min},
          {"max", s.max},
          {"min_exclusive", s.minExclusive},
          {"tunable", s.tunable},
          {"description", s.description},
          {"equation", s.equation}};
}

nlohmann::json controllerJson(const ctrl::ControllerInfo& info) {
  nlohmann::json params = nlohmann::json::array();
  for (const auto& p : info.params) params.push_back(paramSpecJson(p));
  return {{"id", info.id},
          {"name", info.name},
          {"equations", info.equations},
          {"law", info.law},
          {"reference", info.reference == ctrl::ReferenceSpace::task ? "task" : "joint"},
          {"params", params}};
}

nlohmann::json conditionsJson(const std::vector<ctrl::ConditionResult>& conditions) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& c : conditions)
    out.push_back({{"id", c.id}, {"equation", c.equation}, {"statement", c.statement}, {"holds", c.holds},
                   {"margin", c.margin}, {"detail", c.detail}});
  return out;
}

namespace {
std::string cell(const nlohmann::json& v) {
  if (v.is_null()) return "–";
  std::ostringstream os;
  const double x = v.get<double>();
  if (x != 0 && (std::abs(x) >= 1e4 || std::abs(x) < 1e-3)) os << std::scientific << std::setprecision(4) << x;
  else os << std::fixed << std::setprecision(4) << x;
  return os.str();
}
}  // namespace

void printConditionWarnings(const nlohmann::json& run, std::ostream& out) {
  for (const auto& c : run.value("conditions", nlohmann::json::array()))
    if (!c.value("holds", true))
      out << "warning: " << run.value("controller", "") << ": stability condition " << c.value("equation", "") << " "
          << c.value("statement", "") << " fails for these gains (margin " << c.value("margin", 0.0) << "; "
          << c.value("detail", "") << ")\n";
}

namespace {
struct Col {
  const char* key;
  const char* title;
};
constexpr Col kCols[] = {{"rise_time", "t_r (s)"},   {"overshoot", "M_p"},   {"peak_time", "t_p (s)"},
                         {"settling_time", "t_s (s)"}, {"e_ss", "e_ss"},     {"rmse", "RMSE"},
                         {"masse", "MASSE"},         {"e_peak", "max|e|"},   {"u_norm", "‖u‖"},
                         {"u_max", "max|u|"},        {"tv", "TV"}};

std::string rowController(const nlohmann::json& r) {
  const std::string controller = r.value("controller", ""), variant = r.value("variant", "");
  return variant.empty() || variant == controller ? controller : variant;
}
}  // namespace

void printMetricsMarkdown(const nlohmann::json& doc, std::ostream& out) {
  out << "| joint | controller | status | units |";
  for (const auto& c : kCols) {
    std::string title;  // "max|e|" → "max\|e\|": a bare | would split the cell
    for (const char ch : std::string_view(c.title)) {
      if (ch == '|') title += '\\';
      title += ch;
    }
    out << " " << title << " |";
  }
  out << "\n|---|---|---|---|";
  for (std::size_t i = 0; i < std::size(kCols); ++i) out << "---:|";
  out << "\n";
  const auto& runs = doc.at("runs");
  if (runs.empty()) return;
  for (const char* key : {"joints", "axes"}) {
    const std::size_t n = runs[0].value(key, nlohmann::json::array()).size();
    for (std::size_t j = 0; j < n; ++j)
      for (const auto& r : runs) {
        const auto& jm = r.at(key).at(j);
        out << "| " << jm.value("name", "") << " | " << rowController(r) << " | " << r.value("status", "") << " | "
            << jm.value("unit", "") << ", " << jm.value("effort_unit", "") << " |";
        for (const auto& c : kCols) out << " " << cell(jm.at("metrics").value(c.key, nlohmann::json())) << " |";
        out << "\n";
      }
  }
}

void printMetricsTable(const nlohmann::json& doc, std::ostream& out) {
  const auto& cols = kCols;
  out << "scenario " << doc.value("scenario", std::string()) << "\n";
  // Errors (e_ss … max|e|) are in the row's unit, efforts (‖u‖, max|u|, TV) in its effort unit:
  // rad and N·m for revolute joints, m and N (the contact force) for task axes.
  out << std::left << std::setw(8) << "joint" << std::setw(20) << "controller" << std::setw(11) << "status"
      << std::setw(9) << "units";
  for (const auto& c : cols) out << std::right << std::setw(12) << c.title;
  out << "\n";
  const auto& runs = doc.at("runs");
  if (runs.empty()) return;
  auto rows = [&](const char* key) {
    const std::size_t n = runs[0].value(key, nlohmann::json::array()).size();
    for (std::size_t j = 0; j < n; ++j) {
      for (const auto& r : runs) {
        const auto& jm = r.at(key).at(j);
        const std::string units = jm.value("unit", "") + "," + jm.value("effort_unit", "");
        // Column widths count bytes; the units hold one multi-byte character at most (N·m).
        const int unitWidth = 9 + (units.find("·") != std::string::npos ? 1 : 0);
        out << std::left << std::setw(8) << jm.value("name", "") << std::setw(20)
            << rowController(r) << std::setw(11)
            << r.value("status", "") << std::setw(unitWidth) << units;
        for (const auto& c : cols) out << std::right << std::setw(12) << cell(jm.at("metrics").value(c.key, nlohmann::json()));
        out << "\n";
      }
    }
  };
  rows("joints");
  rows("axes");
  for (const auto& r : runs) {
    for (const auto& note : r.value("notes", nlohmann::json::array())) out << "note: " << note.get<std::string>() << "\n";
    const std::string status = r.value("status", "");
    if (status != "completed")
      out << r.value("controller", "") << ": " << status << " at t = " << r.value("t_end", 0.0) << " s ("
          << r.value("cause", "") << ")\n";
  }
}

}  // namespace rl::lab
