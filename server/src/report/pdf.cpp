// Headless Chromium as a PDF printer (pdf.hpp).
#include "robustlab/server/pdf.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace rl::server {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

bool executable(const fs::path& p) { return !p.empty() && access(p.c_str(), X_OK) == 0 && fs::is_regular_file(p); }

// At most two Chromium processes at once (each takes a few hundred MB).
class Turns {
 public:
  bool acquire(Clock::time_point deadline) {
    std::unique_lock lock(m_);
    if (!cv_.wait_until(lock, deadline, [&] { return busy_ < kMax; })) return false;
    ++busy_;
    return true;
  }
  void release() {
    {
      std::lock_guard lock(m_);
      --busy_;
    }
    cv_.notify_one();
  }

 private:
  static constexpr int kMax = 2;
  std::mutex m_;
  std::condition_variable cv_;
  int busy_ = 0;
};

Turns& turns() {
  static Turns t;
  return t;
}

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "robustlab-pdf-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw PdfError(PdfError::Kind::failed, "cannot create a temporary directory for the PDF");
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A PDF that ends with its end-of-file marker (trailing white space allowed).
bool completePdf(const std::string& pdf) {
  if (pdf.rfind("%PDF-", 0) != 0) return false;
  const auto end = pdf.find_last_not_of(" \r\n\t");
  return end != std::string::npos && end >= 4 && pdf.compare(end - 4, 5, "%%EOF") == 0;
}

// How long a complete PDF must stay unchanged before a Chromium that has not exited is ended.
constexpr auto kSettled = std::chrono::milliseconds(1500);

std::string tail(const std::string& s, std::size_t n) {
  std::string t = s.size() > n ? s.substr(s.size() - n) : s;
  for (auto& c : t)
    if (c == '\n' || c == '\r') c = ' ';
  return t;
}

}  // namespace

namespace {
std::atomic<long long> gDefaultTimeoutMs{90000};
}  // namespace

std::chrono::milliseconds defaultPdfTimeout() { return std::chrono::milliseconds(gDefaultTimeoutMs.load()); }
void setDefaultPdfTimeout(std::chrono::milliseconds timeout) { gDefaultTimeoutMs.store(timeout.count()); }

std::optional<fs::path> findChromium() {
  if (const char* env = std::getenv("ROBUSTLAB_CHROMIUM"); env && *env) {
    if (executable(env)) return fs::path(env);
    return std::nullopt;
  }
  if (executable("/usr/bin/chromium")) return fs::path("/usr/bin/chromium");
  if (const char* path = std::getenv("PATH")) {
    std::stringstream ss(path);
    std::string dir;
    while (std::getline(ss, dir, ':'))
      for (const char* name : {"chromium", "chromium-browser", "google-chrome", "google-chrome-stable"})
        if (executable(fs::path(dir) / name)) return fs::path(dir) / name;
  }
  return std::nullopt;
}

std::string chromiumHowTo() {
  return "PDF reports are printed by headless Chromium, which this machine does not have: install Debian's chromium "
         "package (apt-get install chromium), or set ROBUSTLAB_CHROMIUM to a Chromium or Chrome executable. The HTML "
         "report prints to PDF from any browser meanwhile.";
}

std::string htmlToPdf(const std::string& html, const PdfOptions& opt) {
  const auto deadline = Clock::now() + opt.timeout;
  fs::path chromium = opt.chromium;
  if (chromium.empty()) {
    auto found = findChromium();
    if (!found) throw PdfError(PdfError::Kind::unavailable, chromiumHowTo());
    chromium = *found;
  } else if (!executable(chromium)) {
    throw PdfError(PdfError::Kind::unavailable, "'" + chromium.string() + "' is not an executable. " + chromiumHowTo());
  }
  const auto turnDeadline = opt.turnWait.count() < 0 ? deadline : std::min(deadline, Clock::now() + opt.turnWait);
  if (!turns().acquire(turnDeadline))
    throw PdfError(PdfError::Kind::busy, "every PDF printer is busy; try again in a minute");
  struct Release {
    ~Release() { turns().release(); }
  } release;

  TempDir dir;
  const fs::path page = dir.path / "report.html", out = dir.path / "report.pdf", log = dir.path / "chromium.log";
  {
    std::ofstream f(page, std::ios::binary);
    f << html;
    if (!f) throw PdfError(PdfError::Kind::failed, "cannot write the report for Chromium (disk full?)");
  }
  // Flags: a fresh profile, no network chatter (the machine may have no
  // network), no header or footer lines. The report itself forbids scripts
  // and every outside resource (its Content-Security-Policy).
  std::vector<std::string> args = {chromium.string(),
                                   "--headless",
                                   "--no-sandbox",
                                   "--disable-gpu",
                                   "--disable-dev-shm-usage",
                                   "--disable-quic",
                                   "--no-first-run",
                                   "--disable-background-networking",
                                   "--disable-component-update",
                                   "--disable-sync",
                                   "--disable-extensions",
                                   "--disable-default-apps",
                                   "--mute-audio",
                                   "--hide-scrollbars",
                                   "--user-data-dir=" + (dir.path / "profile").string(),
                                   "--no-pdf-header-footer",
                                   "--print-to-pdf=" + out.string(),
                                   "file://" + page.string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // The environment, with HOME and the XDG directories inside the temporary directory.
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string_view kv(*e);
    if (kv.starts_with("HOME=") || kv.starts_with("XDG_CONFIG_HOME=") || kv.starts_with("XDG_CACHE_HOME=")) continue;
    env.emplace_back(kv);
  }
  env.push_back("HOME=" + dir.path.string());
  env.push_back("XDG_CONFIG_HOME=" + (dir.path / "config").string());
  env.push_back("XDG_CACHE_HOME=" + (dir.path / "cache").string());
  std::vector<char*> envp;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);  // its own group: the timeout ends every helper process too
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, chromium.c_str(), &fa, &attr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0)
    throw PdfError(PdfError::Kind::failed, "cannot start Chromium (" + chromium.string() + "): " + std::strerror(rc));

  // Done when Chromium exits, or (some versions linger after printing) when
  // the PDF is complete and has not grown for a while.
  int status = 0;
  bool exited = false, complete = false;
  std::uintmax_t lastSize = 0;
  auto stableSince = Clock::now();
  while (Clock::now() < deadline) {
    const pid_t w = waitpid(pid, &status, WNOHANG);
    if (w == pid) {
      exited = true;
      break;
    }
    std::error_code ec;
    const auto size = fs::file_size(out, ec);
    if (!ec && size != lastSize) {
      lastSize = size;
      stableSince = Clock::now();
    } else if (!ec && size > 0 && Clock::now() - stableSince > kSettled && completePdf(readFile(out))) {
      complete = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(40));
  }
  kill(-pid, SIGKILL);  // the group: what is left of Chromium's helpers, or Chromium itself
  if (!exited) {
    waitpid(pid, &status, 0);
    if (!complete)
      throw PdfError(PdfError::Kind::timeout, "Chromium did not print the report within " +
                                                  std::to_string(opt.timeout.count() / 1000) + " s");
    status = 0;
  }
  std::string pdf = readFile(out);
  if (!completePdf(pdf) && pdf.rfind("%PDF-", 0) == 0)
    throw PdfError(PdfError::Kind::failed, "Chromium wrote an incomplete PDF (" + std::to_string(pdf.size()) + " bytes)");
  if (pdf.rfind("%PDF-", 0) != 0) {
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    throw PdfError(PdfError::Kind::failed, std::string("Chromium printed no PDF (") +
                                               (ok ? "exit 0" : "exit status " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1)) +
                                               "): " + tail(readFile(log), 400));
  }
  return pdf;
}

}  // namespace rl::server
