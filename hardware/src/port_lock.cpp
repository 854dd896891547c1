#include "robustlab/hardware/port_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace rl::hw {

namespace {

std::string deviceName(const std::string& path) {
  char resolved[PATH_MAX];
  std::string dev = realpath(path.c_str(), resolved) ? std::string(resolved) : path;
  // /dev/ttyUSB0 → ttyUSB0, /dev/pts/7 → pts_7 (UUCP names have no slash).
  if (dev.rfind("/dev/", 0) == 0) dev = dev.substr(5);
  for (char& c : dev)
    if (c == '/') c = '_';
  return dev;
}

PortOwner readOwner(int fd) {
  PortOwner o;
  char buf[256] = {};
  const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
  if (n <= 0) return o;
  o.pid = std::strtol(buf, nullptr, 10);
  const char* nl = std::strchr(buf, '\n');
  if (nl) {
    std::string label(nl + 1);
    while (!label.empty() && (label.back() == '\n' || label.back() == ' ')) label.pop_back();
    o.label = label;
  }
  return o;
}

std::string describe(const PortOwner& o) {
  if (!o.label.empty()) return o.label;
  return "another program (pid " + std::to_string(o.pid) + ")";
}

}  // namespace

std::string lockDirectory() {
  if (const char* d = std::getenv("ROBUSTLAB_LOCK_DIR"); d && *d) return d;
  if (access("/run/lock", W_OK | X_OK) == 0) return "/run/lock";
  return std::filesystem::temp_directory_path().string();
}

std::string PortLock::lockFileFor(const std::string& path) { return lockDirectory() + "/LCK.." + deviceName(path); }

std::string PortLock::defaultLabel() {
  std::string name = "a RobustLab program";
  std::ifstream comm("/proc/self/comm");
  std::string c;
  if (comm && std::getline(comm, c) && !c.empty()) name = c;
  return name + " (pid " + std::to_string(getpid()) + ")";
}

std::optional<PortOwner> PortLock::owner(const std::string& path) {
  const std::string file = lockFileFor(path);
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::optional<PortOwner> out;
  if (flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK) out = readOwner(fd);
  ::close(fd);
  return out;
}

PortLock::PortLock(const std::string& path, const std::string& label) : file_(lockFileFor(path)) {
  for (int attempt = 0;; ++attempt) {
    fd_ = ::open(file_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw TransportError("cannot create the lock file '" + file_ + "' for serial port '" + path +
                           "': " + std::strerror(errno) + " (set ROBUSTLAB_LOCK_DIR to a writable directory)");
    if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      PortOwner o = readOwner(fd_);
      ::close(fd_);
      fd_ = -1;
      if (e == EWOULDBLOCK)
        throw PortInUse("serial port '" + path + "' is in use by " + describe(o) +
                            "; only one program may drive the servo bus (lock file " + file_ + ")",
                        o.pid, o.label);
      throw TransportError("cannot lock '" + file_ + "': " + std::strerror(e));
    }
    // The previous owner may have unlinked the file between our open and our
    // flock: then we hold a lock on a file nobody else sees. Start again.
    struct stat mine {}, named {};
    if (fstat(fd_, &mine) == 0 && stat(file_.c_str(), &named) == 0 && mine.st_ino == named.st_ino &&
        mine.st_dev == named.st_dev)
      break;
    ::close(fd_);
    fd_ = -1;
    if (attempt > 10) throw TransportError("cannot lock '" + file_ + "': it keeps being replaced");
  }
  // Ours (a file left by a crashed owner holds no flock: stale, taken over).
  char buf[300];
  const int n = std::snprintf(buf, sizeof buf, "%10ld\n%s\n", static_cast<long>(getpid()), label.c_str());
  if (ftruncate(fd_, 0) != 0 || pwrite(fd_, buf, static_cast<std::size_t>(n), 0) != n) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw TransportError("cannot write the lock file '" + file_ + "': " + std::strerror(e));
  }
}

PortLock::~PortLock() {
  if (fd_ < 0) return;
  // Unlink while still holding the lock, so that nobody locks a file that is gone.
  ::unlink(file_.c_str());
  ::close(fd_);
}

}  // namespace rl::hw
