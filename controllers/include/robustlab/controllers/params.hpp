// Declare-once controller parameters.
//
// A controller declares its parameters in one table of ParamField entries
// (name, symbol, unit, default, range, scalar or per-joint, tunable during a
// run, description with the equation) bound to members of its Params struct.
// Validation, the JSON schema for the UI, CLI --set, storage and docs all
// derive from that table.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace rl::ctrl {

using Vec = Eigen::VectorXd;

enum class Shape { scalar, per_joint };
// real: any value in the range; integer: whole numbers only (counts such as
// a delay in control periods). The schema says which ("kind").
enum class ParamKind { real, integer };

struct ParamSpec {
  std::string name;         // machine name, e.g. "k"
  std::string symbol;       // e.g. "k"
  std::string unit;         // e.g. "N·m"
  Shape shape = Shape::scalar;
  double defaultValue = 0;  // broadcast to every joint for per-joint params
  double min = 0;           // inclusive unless minExclusive
  double max = 0;           // inclusive
  bool minExclusive = false;
  bool tunable = true;      // may change while a run goes on
  std::string description;  // meaning, with the thesis equation
  std::string equation;     // e.g. "(2.34)"
  ParamKind kind = ParamKind::real;
};

// Values as exchanged with users: name → one value (scalar) or one per joint.
using ParamValues = std::map<std::string, std::vector<double>>;

struct ParamError {
  std::string name;     // offending parameter ("" for unknown-name errors)
  std::string message;  // full sentence naming what is wrong and what is allowed
  std::vector<std::string> allowed;  // valid names, where the name was unknown
};

// Checks one value against its spec (finite, inside the range, whole for
// integer parameters). The message shows `typed` (the value as the user wrote
// it) when given, else the shortest decimal form of `value`.
std::optional<std::string> checkRange(const ParamSpec& spec, double value, std::string_view typed = {});
// Validates a partial assignment: every name known, sizes 1 (scalar) or 1/dof
// (per-joint; a single value is broadcast), values in range.
std::optional<ParamError> validate(const std::vector<ParamSpec>& specs, int dof, const ParamValues& values);
// Expands a validated value list to the stored size (broadcasts per-joint scalars).
std::vector<double> expand(const ParamSpec& spec, int dof, const std::vector<double>& values);
const ParamSpec* findSpec(const std::vector<ParamSpec>& specs, const std::string& name);
int indexOf(const std::vector<ParamSpec>& specs, const std::string& name);

// A parameter table entry binding a spec to a member of the Params struct P.
template <class P>
struct ParamField {
  ParamSpec spec;
  std::variant<double P::*, Vec P::*> member;
};

template <class P>
ParamField<P> scalarParam(double P::*m, ParamSpec s) {
  s.shape = Shape::scalar;
  return {std::move(s), m};
}
template <class P>
ParamField<P> jointParam(Vec P::*m, ParamSpec s) {
  s.shape = Shape::per_joint;
  return {std::move(s), m};
}

template <class P>
std::vector<ParamSpec> specsOf(const std::vector<ParamField<P>>& table) {
  std::vector<ParamSpec> out;
  out.reserve(table.size());
  for (const auto& f : table) out.push_back(f.spec);
  return out;
}

// Default-initialised Params for `dof` joints.
template <class P>
P defaultsOf(const std::vector<ParamField<P>>& table, int dof) {
  P p{};
  for (const auto& f : table) {
    if (auto* ms = std::get_if<double P::*>(&f.member)) p.*(*ms) = f.spec.defaultValue;
    else p.*(std::get<Vec P::*>(f.member)) = Vec::Constant(dof, f.spec.defaultValue);
  }
  return p;
}

// Copies `values` (already expanded to the stored size) into field `index`.
// Real-time safe: storage sizes never change, nothing allocates.
template <class P>
void writeField(const std::vector<ParamField<P>>& table, P& p, int index, std::span<const double> values) noexcept {
  const auto& f = table[static_cast<std::size_t>(index)];
  if (auto* ms = std::get_if<double P::*>(&f.member)) {
    if (!values.empty()) p.*(*ms) = values[0];
  } else {
    Vec& v = p.*(std::get<Vec P::*>(f.member));
    const auto n = std::min<std::size_t>(static_cast<std::size_t>(v.size()), values.size());
    for (std::size_t i = 0; i < n; ++i) v[static_cast<Eigen::Index>(i)] = values[i];
  }
}

// Reads field `index` into `out` (size 1 or dof); returns the count written.
template <class P>
std::size_t readField(const std::vector<ParamField<P>>& table, const P& p, int index, std::span<double> out) noexcept {
  const auto& f = table[static_cast<std::size_t>(index)];
  if (auto* ms = std::get_if<double P::*>(&f.member)) {
    if (out.empty()) return 0;
    out[0] = p.*(*ms);
    return 1;
  }
  const Vec& v = p.*(std::get<Vec P::*>(f.member));
  const auto n = std::min<std::size_t>(static_cast<std::size_t>(v.size()), out.size());
  for (std::size_t i = 0; i < n; ++i) out[i] = v[static_cast<Eigen::Index>(i)];
  return n;
}

}  // namespace rl::ctrl
