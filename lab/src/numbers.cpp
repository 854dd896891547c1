#include "robustlab/lab/numbers.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <system_error>

namespace rl::lab::numparse {

namespace {

bool digit(char c) { return c >= '0' && c <= '9'; }

// Checks the decimal grammar [+-]? (d+ (. d*)? | . d+) ([eE] [+-]? d+)? and
// tells whether any mantissa digit is nonzero.
bool decimalSyntax(std::string_view s, bool& nonzero) {
  std::size_t i = 0;
  nonzero = false;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t mant = 0;
  while (i < s.size() && digit(s[i])) nonzero |= s[i++] != '0', ++mant;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && digit(s[i])) nonzero |= s[i++] != '0', ++mant;
  }
  if (mant == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t ex = 0;
    while (i < s.size() && digit(s[i])) ++i, ++ex;
    if (ex == 0) return false;
  }
  return i == s.size();
}

bool integerSyntax(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  if (i == s.size()) return false;
  for (; i < s.size(); ++i)
    if (!digit(s[i])) return false;
  return true;
}

}  // namespace

Parsed parseDouble(std::string_view text) noexcept {
  if (text.empty()) return {0, Error::empty};
  bool nonzero = false;
  if (!decimalSyntax(text, nonzero)) return {0, Error::not_a_number};
  std::string_view body = text[0] == '+' ? text.substr(1) : text;
  double v = 0;
  const auto res = std::from_chars(body.data(), body.data() + body.size(), v, std::chars_format::general);
  if (res.ec == std::errc::result_out_of_range) return {0, Error::out_of_range};
  if (res.ec != std::errc() || res.ptr != body.data() + body.size()) return {0, Error::not_a_number};
  if (!std::isfinite(v) || (v == 0 && nonzero)) return {0, Error::out_of_range};
  return {v, Error::none};
}

ParsedInt parseInt(std::string_view text, long long lo, long long hi) noexcept {
  if (text.empty()) return {0, Error::empty};
  if (!integerSyntax(text)) return {0, parseDouble(text) ? Error::not_an_integer : Error::not_a_number};
  std::string_view body = text[0] == '+' ? text.substr(1) : text;
  long long v = 0;
  const auto res = std::from_chars(body.data(), body.data() + body.size(), v);
  if (res.ec == std::errc::result_out_of_range) return {0, Error::out_of_range};
  if (res.ec != std::errc() || res.ptr != body.data() + body.size()) return {0, Error::not_a_number};
  if (v < lo || v > hi) return {v, Error::out_of_range};
  return {v, Error::none};
}

ParsedUint parseUint(std::string_view text, std::uint64_t hi) noexcept {
  if (text.empty()) return {0, Error::empty};
  if (!integerSyntax(text)) return {0, parseDouble(text) ? Error::not_an_integer : Error::not_a_number};
  if (text[0] == '-') {
    // "-0" is zero; any other negative number is below the range.
    for (char c : text.substr(1))
      if (c != '0') return {0, Error::out_of_range};
    return {0, Error::none};
  }
  std::string_view body = text[0] == '+' ? text.substr(1) : text;
  std::uint64_t v = 0;
  const auto res = std::from_chars(body.data(), body.data() + body.size(), v);
  if (res.ec == std::errc::result_out_of_range) return {0, Error::out_of_range};
  if (res.ec != std::errc() || res.ptr != body.data() + body.size()) return {0, Error::not_a_number};
  if (v > hi) return {v, Error::out_of_range};
  return {v, Error::none};
}

std::string format(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  // Plain digits for everyday magnitudes (1000000, not 1e+06), exponents for the rest; both shortest round-trip.
  char buf[400];
  const double a = std::abs(v);
  const auto fmt = (a != 0 && (a < 1e-4 || a >= 1e16)) ? std::chars_format::scientific : std::chars_format::fixed;
  const auto res = std::to_chars(buf, buf + sizeof buf, v, fmt);
  return std::string(buf, res.ptr);
}

// Built with append: GCC 12 warns (-Wrestrict, a false positive) on "literal" + std::string&&.
std::string describe(Error e, std::string_view what, std::string_view text, std::string_view allowed) {
  std::string m(what);
  if (e == Error::empty) return m.append(": no value given (expected a decimal number)");
  if (!what.empty()) m += ' ';
  m += '\'';
  m.append(text);
  m += '\'';
  switch (e) {
    case Error::none:
    case Error::empty: return {};
    case Error::not_a_number: return m.append(" is not a number (expected a decimal number such as 2.5, -3 or 1e-3)");
    case Error::not_an_integer:
      m.append(" is not a whole number");
      if (!allowed.empty()) m.append("; allowed: ").append(allowed);
      return m;
    case Error::out_of_range:
      m.append(" is out of range; allowed: ");
      if (allowed.empty()) m.append("magnitudes from 4.9e-324 to 1.8e308, or 0");
      else m.append(allowed);
      return m;
  }
  return m;
}

double toDouble(std::string_view text, std::string_view what) {
  const auto p = parseDouble(text);
  if (!p) throw NumberError(describe(p.error, what, text), p.error);
  return p.value;
}

double toDouble(std::string_view text, std::string_view what, double lo, double hi, std::string_view unit) {
  std::string allowed = "[";
  allowed.append(format(lo)).append(", ").append(format(hi)).append("]");
  if (!unit.empty()) allowed.append(" ").append(unit);
  const auto p = parseDouble(text);
  if (!p) throw NumberError(describe(p.error, what, text, p.error == Error::out_of_range ? allowed : ""), p.error);
  if (!(p.value >= lo && p.value <= hi))
    throw NumberError(describe(Error::out_of_range, what, text, allowed), Error::out_of_range);
  return p.value;
}

long long toInt(std::string_view text, std::string_view what, long long lo, long long hi) {
  const std::string allowed = "whole numbers in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  const auto p = parseInt(text, lo, hi);
  if (!p) throw NumberError(describe(p.error, what, text, allowed), p.error);
  return p.value;
}

std::uint64_t toUint(std::string_view text, std::string_view what, std::uint64_t hi) {
  const std::string allowed = "whole numbers in [0, " + std::to_string(hi) + "]";
  const auto p = parseUint(text, hi);
  if (!p) throw NumberError(describe(p.error, what, text, allowed), p.error);
  return p.value;
}

std::vector<double> toList(std::string_view text, std::string_view what) {
  std::vector<double> out;
  if (text.empty()) throw NumberError(describe(Error::empty, what, text), Error::empty);
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string_view item = text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    const auto p = parseDouble(item);
    if (!p) {
      if (p.error == Error::empty)
        throw NumberError(std::string(what) + " '" + std::string(text) +
                              "': an empty item in the list (expected NUMBER or NUMBER,NUMBER,...)",
                          Error::empty);
      throw NumberError(describe(p.error, what, item), p.error);
    }
    out.push_back(p.value);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace rl::lab::numparse
