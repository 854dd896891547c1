// Text helpers of the reports: HTML escaping, numbers as a reader wants them
// (no "-8.718e-04"), names of statuses, and labels of loosely shaped JSON.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <string_view>

namespace rl::server::report {

std::string esc(std::string_view s);

// Text from presets and controllers in plain words for readers: references to
// the project's internal specification ("(SPEC 2.1)", "corrected per SPEC 3")
// are left out. Not for what users wrote (notes), which is printed as written.
std::string plain(std::string_view s);
// esc(plain(s)).
std::string txt(std::string_view s);

// A measured value with `digits` significant digits: 0.0123, 1.25, 2.5×10⁻⁴;
// "–" when not finite. Unicode minus.
std::string num(double v, int digits = 4);
// A set value exactly as given (shortest round trip), with a Unicode minus.
std::string exact(double v);
// A gain: a number or [numbers] (per joint) as "8" or "8, 12".
std::string values(const nlohmann::json& v);
// "10⁻³" style superscript of an integer.
std::string superscript(int n);

// Plain words for a run status ("completed", "diverged", "estopped", …);
// unknown statuses as given.
std::string statusWords(std::string_view status);
// Whether the status means the run did not do what it was asked.
bool statusIsBad(std::string_view status);

// A name for a loosely shaped value: a string, or an object's display_name,
// name, title, username, login or id; "" when none.
std::string labelOf(const nlohmann::json& v);

}  // namespace rl::server::report
