// PDF from a report's HTML, printed by headless Chromium (the same HTML and
// its print stylesheet: @page sets A4 or Letter, figures are never split).
// Chromium is found at $ROBUSTLAB_CHROMIUM, else /usr/bin/chromium, else
// chromium, chromium-browser or google-chrome on PATH. Each conversion runs in
// its own temporary profile and directory, in its own process group, killed
// at the timeout; at most two run at once (the others wait their turn within
// the timeout). The caller's thread blocks: run it off I/O threads.
#pragma once

#include <chrono>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

namespace rl::server {

class PdfError : public std::runtime_error {
 public:
  enum class Kind { unavailable, busy, timeout, failed };
  PdfError(Kind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

struct PdfOptions {
  std::filesystem::path chromium;           // empty: found as above
  std::chrono::milliseconds timeout{90000};  // waiting for a turn included
};

// The Chromium executable, or nullopt.
std::optional<std::filesystem::path> findChromium();
// How to get Chromium, in one sentence for users.
std::string chromiumHowTo();

// The PDF's bytes. Throws PdfError.
std::string htmlToPdf(const std::string& html, const PdfOptions& options = {});

}  // namespace rl::server
