// PDF from a report's HTML, printed by headless Chromium (the same HTML and
// its print stylesheet: @page sets A4 or Letter, figures are never split).
// Chromium is found at $ROBUSTLAB_CHROMIUM, else /usr/bin/chromium, else
// chromium, chromium-browser or google-chrome on PATH. Each conversion runs in
// its own temporary profile and directory, in its own process group, killed
// at the timeout, or once the PDF is complete and unchanged for 1.5 s when
// Chromium lingers after printing; at most two run at once (the others wait
// their turn within the timeout). The caller's thread blocks: run it off I/O
// threads.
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

// The timeout of conversions that do not set one: 90 s unless set (labd --pdf-timeout).
std::chrono::milliseconds defaultPdfTimeout();
void setDefaultPdfTimeout(std::chrono::milliseconds timeout);

struct PdfOptions {
  std::filesystem::path chromium;                        // empty: found as above
  std::chrono::milliseconds timeout = defaultPdfTimeout();  // waiting for a turn included
  // How long to wait for a turn when two conversions already run (negative:
  // within the timeout). A server keeps it short so that waiting requests do
  // not hold its workers: PdfError busy past it.
  std::chrono::milliseconds turnWait{-1};
};

// The Chromium executable, or nullopt.
std::optional<std::filesystem::path> findChromium();
// How to get Chromium, in one sentence for users.
std::string chromiumHowTo();

// The PDF's bytes. Throws PdfError.
std::string htmlToPdf(const std::string& html, const PdfOptions& options = {});

}  // namespace rl::server
