// The control law of each controller exactly as its header states it, with
// the equation numbers (the headers are embedded at build time, see
// controllers/law_text.cmake). The registry copies it into
// ControllerInfo::lawText; reports print it.
//
// What is taken from a header's leading comment: the paragraph (lines between
// empty `//` lines) that has a line beginning "Control law", keeping that
// line, the indented lines (the equations) and the lines that introduce them
// (a line directly followed by an indented one); running prose is left out.
// A new controller's header needs such a paragraph (test_conformance checks it).
#pragma once

#include <string>
#include <string_view>

namespace rl::ctrl {

// The law block of a header's text; empty when it has none.
std::string lawFromHeaderText(std::string_view header);

// The law block of controllers/include/robustlab/controllers/<id>.hpp; empty
// when there is no such header or it states no law.
const std::string& headerLaw(std::string_view controllerId);

}  // namespace rl::ctrl
