// An exclusive lock that one labd holds on a resource for as long as it runs
// (the database; the arm's serial port may use the same): a lock file beside
// it, flock()ed and naming the holder's pid. The kernel releases the lock
// when the process ends, however it ends (kill -9 included), so a stale file
// never blocks a new start.
#pragma once

#include "robustlab/db/error.hpp"

#include <filesystem>
#include <string>

namespace rl::db {

class InstanceLock {
 public:
  // Locks `lockFile` (created if missing). Throws DbError "<what> is already
  // used by labd pid N (lock file …)" when another process holds it.
  InstanceLock(const std::filesystem::path& lockFile, const std::string& what);
  ~InstanceLock();
  InstanceLock(const InstanceLock&) = delete;
  InstanceLock& operator=(const InstanceLock&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

// The lock file of a database: "<db>.lock".
std::filesystem::path lockFileOf(const std::filesystem::path& database);

}  // namespace rl::db
