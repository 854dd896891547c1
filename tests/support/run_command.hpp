// Test helper: runs a program of the build with arguments (each quoted for
// the shell) and returns {exit code, stderr + stdout}; -1 when it could not run
// or did not exit normally.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace rl::test {

inline std::pair<int, std::string> runCommand(const std::string& program, const std::vector<std::string>& args) {
  std::string cmd = program;
  for (const auto& a : args) cmd += " '" + a + "'";
  cmd += " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  const int status = p ? pclose(p) : -1;
  return {status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace rl::test
