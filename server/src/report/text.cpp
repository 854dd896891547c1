#include "text.hpp"

#include <charconv>
#include <regex>
#include <cmath>
#include <cstdio>

namespace rl::server::report {

using nlohmann::json;

std::string esc(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string plain(std::string_view in) {
  std::string s(in);
  if (s.find("SPEC") == std::string::npos) return s;
  static const std::regex rules[] = {
      std::regex(R"(\s*\(SPEC [0-9]+(\.[0-9]+)?\))"),             // " (SPEC 2.1)"
      std::regex(R"(\s*[,;]\s*SPEC [0-9]+(\.[0-9]+)?(?=\)))"),    // "…; SPEC 2.4)"
      std::regex(R"(SPEC [0-9]+(\.[0-9]+)?[:,;]\s*)"),             // "(SPEC 2.6: P loop…"
      std::regex(R"(\s+(as )?(corrected )?(per|by|in) SPEC [0-9]+(\.[0-9]+)?( row `[^`]*`)?)"),
      std::regex(R"(\s*,\s*SPEC [0-9]+(\.[0-9]+)?)"),              // "(A.76), SPEC 3"
      std::regex(R"(\s*SPEC [0-9]+(\.[0-9]+)?( row `[^`]*`)?)"),   // anything left
  };
  for (const auto& r : rules) s = std::regex_replace(s, r, "");
  // What the removals may leave: "()", " )", "( ", leading ", ".
  s = std::regex_replace(s, std::regex(R"(\(\s*\))"), "");
  s = std::regex_replace(s, std::regex(R"(\s+\))"), ")");
  s = std::regex_replace(s, std::regex(R"(\(\s+)"), "(");
  s = std::regex_replace(s, std::regex(R"(^[,;]\s*)"), "");
  s = std::regex_replace(s, std::regex(R"(  +)"), " ");
  return s;
}

std::string txt(std::string_view s) { return esc(plain(s)); }

namespace {
std::string minus(std::string s) {
  if (!s.empty() && s.front() == '-') s.replace(0, 1, "−");
  return s;
}
}  // namespace

std::string superscript(int n) {
  static const char* digits[] = {"⁰", "¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"};
  std::string out = n < 0 ? "⁻" : "";
  const std::string d = std::to_string(n < 0 ? -n : n);
  for (char c : d) out += digits[c - '0'];
  return out;
}

std::string num(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  if (v == 0) return "0";
  const double a = std::abs(v);
  char buf[64];
  if (a >= 1e-3 && a < 1e6) {
    // Fixed point with `digits` significant digits, trailing zeros dropped.
    const int intDigits = static_cast<int>(std::floor(std::log10(a))) + 1;
    const int decimals = std::max(0, digits - intDigits);
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    std::string s = buf;
    if (s.find('.') != std::string::npos) {
      while (s.back() == '0') s.pop_back();
      if (s.back() == '.') s.pop_back();
    }
    return minus(s);
  }
  int e = static_cast<int>(std::floor(std::log10(a)));
  double m = v / std::pow(10.0, e);
  std::snprintf(buf, sizeof buf, "%.*f", std::max(0, digits - 1), m);
  std::string s = buf;
  if (std::abs(std::stod(s)) >= 10) {  // rounding carried over: 9.9996 → 10.000
    ++e;
    std::snprintf(buf, sizeof buf, "%.*f", std::max(0, digits - 1), v / std::pow(10.0, e));
    s = buf;
  }
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  return minus(s) + "×10" + superscript(e);
}

std::string exact(double v) {
  if (std::isnan(v)) return "–";
  if (std::isinf(v)) return v > 0 ? "∞" : "−∞";
  char buf[400];
  const double a = std::abs(v);
  const bool fixed = v == 0 || (a >= 1e-4 && a < 1e9);
  auto res = fixed ? std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed)
                   : std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
  std::string s(buf, res.ptr);
  const auto e = s.find('e');
  if (e != std::string::npos) {
    const int ex = std::stoi(s.substr(e + 1));
    s = minus(s.substr(0, e)) + "×10" + superscript(ex);
    return s;
  }
  return minus(s);
}

std::string values(const json& v) {
  if (v.is_number()) return exact(v.get<double>());
  if (v.is_array()) {
    std::string out;
    for (const auto& x : v) out += (out.empty() ? "" : ", ") + (x.is_number() ? exact(x.get<double>()) : std::string("–"));
    return out;
  }
  if (v.is_null()) return "–";
  if (v.is_string()) return v.get<std::string>();
  return v.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string statusWords(std::string_view s) {
  if (s == "completed") return "completed";
  if (s == "running") return "still running (the report shows the samples so far)";
  if (s == "stopped") return "stopped before the end";
  if (s == "diverged") return "diverged";
  if (s == "failed") return "failed";
  if (s == "aborted") return "aborted (labd stopped during the run)";
  if (s == "interrupted") return "interrupted (labd stopped during the run; the samples up to then were kept)";
  if (s == "degraded") return "completed degraded (the arm could not do all that was commanded)";
  if (s == "estopped") return "ended by an emergency stop";
  return std::string(s);
}

bool statusIsBad(std::string_view s) { return s != "completed" && s != "running" && s != "stopped"; }

std::string labelOf(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (!v.is_object()) return {};
  for (const char* k : {"display_name", "name", "title", "username", "login", "id"}) {
    if (!v.contains(k)) continue;
    const auto& x = v[k];
    if (x.is_string() && !x.get<std::string>().empty()) return x.get<std::string>();
    if (x.is_number_integer()) return std::to_string(x.get<long long>());
  }
  return {};
}

}  // namespace rl::server::report
