// Option parsing shared by the `labctl hw …` commands (internal).
#pragma once

#include "robustlab/hardware/control_table.hpp"
#include "robustlab/hardware/protocol.hpp"
#include "robustlab/lab/numbers.hpp"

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
  // Through the shared number parser (lab/numbers.hpp): decimal only, the value echoed as typed.
  double number(const std::string& k, double d, double lo, double hi) const {
    if (!has(k)) return d;
    try {
      return lab::numparse::toDouble(get(k), k, lo, hi);
    } catch (const lab::numparse::NumberError& e) {
      throw BadInput(e.what());
    }
  }
  int integer(const std::string& k, int d, int lo, int hi) const {
    if (!has(k)) return d;
    try {
      return static_cast<int>(lab::numparse::toInt(get(k), k, lo, hi));
    } catch (const lab::numparse::NumberError& e) {
      throw BadInput(e.what());
    }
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
  const auto p = lab::numparse::parseDouble(s);
  const double v = p.value;
  if (!p || !units::baudValueFor(v))
    throw BadInput(option + " '" + s +
                   "' is not a Dynamixel rate (2,000,000 / (v + 1) within 3 %, e.g. 1000000, 500000, 115200, 57600)");
  return units::baudFromValue(*units::baudValueFor(v));
}

inline std::vector<std::uint8_t> parseIds(const std::string& s, const std::string& option = "--ids") {
  std::vector<std::uint8_t> ids;
  if (s.empty()) return ids;
  for (const auto& p : split(s, ',')) {
    const auto v = lab::numparse::parseInt(p, 0, proto::kMaxId);
    if (!v) throw BadInput(option + ": '" + p + "' is not a servo ID (0..253)");
    ids.push_back(static_cast<std::uint8_t>(v.value));
  }
  return ids;
}

// A port that does not exist is bad input (exit 2), not a bus failure.
void requirePort(const std::string& port);

// Runs fn; exit code 2 for bad input, 1 for everything else that failed.
int guarded(const char* name, const std::function<int()>& fn);

}  // namespace rl::hw::cli
