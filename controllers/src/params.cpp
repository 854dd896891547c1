#include "robustlab/controllers/params.hpp"

#include <charconv>
#include <cmath>

namespace rl::ctrl {

namespace {
// Shortest decimal form that reads back as the same double: 100000.0001 stays
// 100000.0001 (an ostream's default 6 digits would print 100000).
std::string number(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  // Plain digits for everyday magnitudes (100000, not 1e+05), as lab::numparse::format.
  char buf[400];
  const double a = std::abs(v);
  const auto fmt = (a != 0 && (a < 1e-4 || a >= 1e16)) ? std::chars_format::scientific : std::chars_format::fixed;
  const auto res = std::to_chars(buf, buf + sizeof buf, v, fmt);
  return std::string(buf, res.ptr);
}
std::string rangeText(const ParamSpec& s) {
  return std::string(s.minExclusive ? "(" : "[") + number(s.min) + ", " + number(s.max) + "]";
}
}  // namespace

std::optional<std::string> checkRange(const ParamSpec& spec, double value, std::string_view typed) {
  const std::string shown = typed.empty() ? number(value) : std::string(typed);
  const bool low = spec.minExclusive ? value <= spec.min : value < spec.min;
  const std::string range = (spec.kind == ParamKind::integer ? "whole numbers in " : "") + rangeText(spec) +
                            (spec.unit.empty() ? "" : " " + spec.unit);
  if (!std::isfinite(value) || low || value > spec.max)
    return "parameter '" + spec.name + "' = " + shown + " is out of range; allowed: " + range;
  if (spec.kind == ParamKind::integer && value != std::floor(value))
    return "parameter '" + spec.name + "' = " + shown + " is not a whole number; allowed: " + range;
  return std::nullopt;
}

const ParamSpec* findSpec(const std::vector<ParamSpec>& specs, const std::string& name) {
  for (const auto& s : specs)
    if (s.name == name) return &s;
  return nullptr;
}

int indexOf(const std::vector<ParamSpec>& specs, const std::string& name) {
  for (std::size_t i = 0; i < specs.size(); ++i)
    if (specs[i].name == name) return static_cast<int>(i);
  return -1;
}

std::optional<ParamError> validate(const std::vector<ParamSpec>& specs, int dof, const ParamValues& values) {
  for (const auto& [name, vals] : values) {
    const ParamSpec* spec = findSpec(specs, name);
    if (!spec) {
      std::vector<std::string> allowed;
      std::string list;
      for (const auto& s : specs) {
        allowed.push_back(s.name);
        list += (list.empty() ? "" : ", ") + s.name;
      }
      return ParamError{"", "unknown parameter '" + name + "'; allowed: " + list, allowed};
    }
    const std::size_t n = vals.size();
    if (spec->shape == Shape::scalar && n != 1)
      return ParamError{name, "parameter '" + name + "' is a scalar; got " + std::to_string(n) + " values", {}};
    if (spec->shape == Shape::per_joint && n != 1 && n != static_cast<std::size_t>(dof))
      return ParamError{name,
                        "parameter '" + name + "' takes 1 value or one per joint (" + std::to_string(dof) + "); got " +
                            std::to_string(n),
                        {}};
    for (double v : vals)
      if (auto err = checkRange(*spec, v)) return ParamError{name, *err, {}};
  }
  return std::nullopt;
}

std::vector<double> expand(const ParamSpec& spec, int dof, const std::vector<double>& values) {
  if (spec.shape == Shape::per_joint && values.size() == 1) return std::vector<double>(static_cast<std::size_t>(dof), values[0]);
  return values;
}

}  // namespace rl::ctrl
