// A run as a MATLAB file (MAT 5, compressed; read by MATLAB's and Octave's
// `load`), written with matio:
//   t, q1, qd1, e1, tau1, s1, …   every channel (task-space runs: x1, xd1, ex1, f1, …) as a named double column vector
//   run         struct: id, scenario, controller, status, backend, mode, seed,
//               duration, Ts, created_at, ended_at, t_end, cause, notes,
//               labd_version, git_revision
//   params      struct of the starting gains (double row vectors, one per joint)
//   params_end  the gains at the end (every change applied)
//   events      1×N struct array: t, kind, name, old, new, what, by
//   metrics     struct per joint: metric → double (NaN when undefined), and
//               undefined.<metric> → the reason
//   axes        (task-space runs) the same per axis of the tool position x:
//               errors in m, the contact force as the axis's effort in N
//   conditions  1×N struct array: id, equation, statement, holds, margin, detail
//   channels    struct per channel: unit, group, joint (1-based, 0 for none), description
//   scenario    struct: id, title, thesis, description
// Names that are not MATLAB identifiers are made into ones (non-alphanumerics
// → '_', a leading digit gets 'x'); channels keep their CSV names otherwise.
#pragma once

#include "robustlab/server/report.hpp"

#include <filesystem>
#include <string>

namespace rl::server {

// Throws std::runtime_error when matio cannot write the file.
void writeRunMat(const std::filesystem::path& file, const ReportRun& run, const lab::Scenario* scenario);
// The same file's bytes.
std::string runMatBytes(const ReportRun& run, const lab::Scenario* scenario);

// "q1" → "q1", "s_x.." → "s_x__", "1a" → "x1a".
std::string matlabName(const std::string& name);

}  // namespace rl::server
