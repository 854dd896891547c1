// Shared helpers of the study tests: the shipped presets, a temporary directory.
#pragma once

#include "robustlab/studies/study.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace rl::studies::test {

inline const lab::ScenarioLibrary& library() {
  static const lab::ScenarioLibrary lib;
  return lib;
}

inline nlohmann::json parse(const char* text) { return nlohmann::json::parse(text); }

// A fresh directory under the system's temporary folder, removed at scope exit.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "rl-study-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// The message of the StudyError that parsing `j` throws ("" when it parses).
inline std::string errorOf(const nlohmann::json& j) {
  try {
    (void)parseStudy(j, library());
  } catch (const StudyError& e) {
    return e.what();
  }
  return "";
}

}  // namespace rl::studies::test
