// One parser for the numbers users type: labctl's options and --set values,
// the API's query parameters and request fields, labctl hw's options.
//
// Accepted: decimal numbers only, optional leading '-' (or '+'), digits with
// an optional fraction and an optional exponent: "3", "-0.5", ".5", "2.",
// "1e-3", "1E+4". Refused: empty text, spaces, hexadecimal ("0x10"), "inf",
// "nan", trailing characters. The whole double range is accepted, subnormals
// included ("1e-320"); a number whose magnitude exceeds the largest double
// ("1e400") or is nonzero but below the smallest subnormal ("1e-400") is "out
// of range", not "not a number". Error messages echo the value exactly as
// the user typed it.
//
// Integers (seeds, counts, ids): decimal digits with an optional '-' only, no
// fraction or exponent, checked against [lo, hi] without wrapping: "-1" or
// "99999999999999999999999" for an unsigned seed are refused, never turned
// into 2^64 − 1.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rl::lab::numparse {

enum class Error : std::uint8_t { none, empty, not_a_number, out_of_range, not_an_integer };

struct Parsed {
  double value = 0;
  Error error = Error::none;
  explicit operator bool() const { return error == Error::none; }
};

// Parses `text` as a decimal double (see above). Never throws.
Parsed parseDouble(std::string_view text) noexcept;

struct ParsedInt {
  long long value = 0;
  Error error = Error::none;
  explicit operator bool() const { return error == Error::none; }
};
struct ParsedUint {
  std::uint64_t value = 0;
  Error error = Error::none;
  explicit operator bool() const { return error == Error::none; }
};
// Decimal integers; out_of_range when outside [lo, hi] (or the type's range).
ParsedInt parseInt(std::string_view text, long long lo, long long hi) noexcept;
ParsedUint parseUint(std::string_view text, std::uint64_t hi = UINT64_MAX) noexcept;

// A sentence for an error: "<what> '<text>' is not a number (a decimal number
// such as 2.5 or 1e-3)" / "... is out of range; allowed: <allowed>" …
// `allowed` is the range in words (e.g. "[0, 100000]"); empty: the double range.
std::string describe(Error e, std::string_view what, std::string_view text, std::string_view allowed = {});

// Throwing forms, for callers that report errors as exceptions (labctl, the
// API). The message is describe()'s; ranges are inclusive and `unit` is
// appended to the range in the message ("allowed: [0, 3600] s").
class NumberError : public std::invalid_argument {
 public:
  NumberError(const std::string& message, Error kind) : std::invalid_argument(message), kind_(kind) {}
  Error kind() const { return kind_; }

 private:
  Error kind_;
};
double toDouble(std::string_view text, std::string_view what);
double toDouble(std::string_view text, std::string_view what, double lo, double hi, std::string_view unit = {});
long long toInt(std::string_view text, std::string_view what, long long lo, long long hi);
std::uint64_t toUint(std::string_view text, std::string_view what, std::uint64_t hi = UINT64_MAX);
// "3" or "1,2.5": one or more comma-separated decimal numbers.
std::vector<double> toList(std::string_view text, std::string_view what);

// Shortest decimal text that reads back as the same double ("0.1", "1e-320").
std::string format(double v);

}  // namespace rl::lab::numparse
