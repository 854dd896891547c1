// Option parsing shared by the `labctl hw …` commands (internal).
#pragma once

#include "robustlab/hardware/control_table.hpp"
#include "robustlab/hardware/protocol.hpp"

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rl::hw::cli {

// Bad input: exit code 2, the message names the option and what is allowed.
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// --name value / --flag parsing against a list of allowed options.
struct Args {
  std::map<std::string, std::string> values;
  Args(int argc, char** argv, const std::vector<std::string>& withValue, const std::vector<std::string>& flags) {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--help" || a == "-h") {
        values["--help"].assign(1, '1');
        continue;
      }
      if (std::find(flags.begin(), flags.end(), a) != flags.end()) {
        values[a].assign(1, '1');
        continue;
      }
      if (std::find(withValue.begin(), withValue.end(), a) != withValue.end()) {
        if (i + 1 >= argc) throw BadInput(a + " needs a value");
        values[a] = argv[++i];
        continue;
      }
      std::string allowed;
      for (const auto& w : withValue) allowed += " " + w;
      for (const auto& f : flags) allowed += " " + f;
      throw BadInput("unknown option '" + a + "' (allowed:" + allowed + ")");
    }
  }
  bool has(const std::string& k) const { return values.count(k) != 0; }
  std::string get(const std::string& k, const std::string& d = "") const {
    auto it = values.find(k);
    return it == values.end() ? d : it->second;
  }
  double number(const std::string& k, double d, double lo, double hi) const {
    if (!has(k)) return d;
    const std::string s = get(k);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0' || !(v >= lo && v <= hi))
      throw BadInput(k + " " + s + ": expected a number in [" + fmt(lo) + ", " + fmt(hi) + "]");
    return v;
  }
  int integer(const std::string& k, int d, int lo, int hi) const {
    if (!has(k)) return d;
    const std::string s = get(k);
    char* end = nullptr;
    const long v = std::strtol(s.c_str(), &end, 10);
    if (end == s.c_str() || *end != '\0' || v < lo || v > hi)
      throw BadInput(k + " " + s + ": expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }
  static std::string fmt(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  }
};

inline std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

inline double parseBaud(const std::string& s, const std::string& option = "baud") {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !units::baudValueFor(v))
    throw BadInput(option + " '" + s +
                   "' is not a Dynamixel rate (2,000,000 / (v + 1) within 3 %, e.g. 1000000, 500000, 115200, 57600)");
  return units::baudFromValue(*units::baudValueFor(v));
}

inline std::vector<std::uint8_t> parseIds(const std::string& s, const std::string& option = "--ids") {
  std::vector<std::uint8_t> ids;
  if (s.empty()) return ids;
  for (const auto& p : split(s, ',')) {
    char* end = nullptr;
    const long v = std::strtol(p.c_str(), &end, 10);
    if (end == p.c_str() || *end != '\0' || v < 0 || v > proto::kMaxId)
      throw BadInput(option + ": '" + p + "' is not a servo ID (0..253)");
    ids.push_back(static_cast<std::uint8_t>(v));
  }
  return ids;
}

// A port that does not exist is bad input (exit 2), not a bus failure.
void requirePort(const std::string& port);

// Runs fn; exit code 2 for bad input, 1 for everything else that failed.
int guarded(const char* name, const std::function<int()>& fn);

}  // namespace rl::hw::cli
