// Exclusive ownership of a serial port between processes.
//
// Two programs on one servo bus corrupt it (a `labctl hw scan` during a labd
// run changes the line rate under the run). A port is owned through a lock
// file in the lock directory — `LCK..<device>` after the UUCP convention,
// e.g. /run/lock/LCK..ttyUSB0 for /dev/ttyUSB0 or a link to it — that holds
// an flock(2) for as long as the owner lives and names it: line 1 the pid
// (10 columns, as UUCP), line 2 a label such as "labd (pid 1234)". The kernel
// drops the flock when the owner dies, so a file left behind by a crash is
// stale and taken over; a pid that happens to be reused cannot fool it.
//
// The open tty is also put in exclusive mode (TIOCEXCL: later open(2)s fail
// with EBUSY), which guards against programs that do not know the lock file
// (a terminal program, another driver). Root bypasses TIOCEXCL; the lock file
// is what holds there.
//
// Lock directory: $ROBUSTLAB_LOCK_DIR, else /run/lock when writable, else the
// system temporary directory.
#pragma once

#include "robustlab/hardware/transport.hpp"

#include <optional>
#include <string>

namespace rl::hw {

// The port is owned by another process; what() names it ("... is in use by
// labd (pid 1234) ...").
class PortInUse : public TransportError {
 public:
  PortInUse(const std::string& message, long pid, std::string label)
      : TransportError(message), pid_(pid), label_(std::move(label)) {}
  long pid() const { return pid_; }
  const std::string& label() const { return label_; }

 private:
  long pid_;
  std::string label_;
};

struct PortOwner {
  long pid = 0;
  std::string label;
};

class PortLock {
 public:
  // Takes the lock of the device `path` resolves to. Throws PortInUse naming
  // the owner, or TransportError when the lock file cannot be written.
  PortLock(const std::string& path, const std::string& label);
  ~PortLock();
  PortLock(const PortLock&) = delete;
  PortLock& operator=(const PortLock&) = delete;

  const std::string& file() const { return file_; }

  // The lock file of a port (whether or not it exists).
  static std::string lockFileFor(const std::string& path);
  // The live owner of a port, if any.
  static std::optional<PortOwner> owner(const std::string& path);
  // "labctl hw scan (pid 4242)": this program's name and pid.
  static std::string defaultLabel();

 private:
  std::string file_;
  int fd_ = -1;
};

std::string lockDirectory();

}  // namespace rl::hw
