// What this labd is: its version and the git revision it was built from
// (server/build_info.cmake writes them at every build). Reports and
// GET /api/health state them.
#pragma once

#include <string_view>

namespace rl::server {

std::string_view labdVersion();  // "0.1.0", the project's version in CMakeLists.txt
std::string_view gitRevision();  // `git describe --always --dirty`, or ROBUSTLAB_GIT_REVISION, or "unknown"

}  // namespace rl::server
