// One server per database: `tabula serve` holds an exclusive lock on
// DB.serve-lock beside the database for as long as it runs, so a second server
// started on the same file is refused with a message that names the first
// (its pid), instead of two servers each restoring, playing and finishing the
// same games. flock(2) locks die with the process, so a killed server leaves
// nothing to clean up. Other tabula commands (train, bot add) may share the
// database with a server: SQLite's own locking keeps them apart.
#pragma once

#include <string>

#include "engine/result.h"

namespace tabula::server {

class ServeLock {
 public:
  static Result<ServeLock> acquire(const std::string& db_path);
  ServeLock(ServeLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  ServeLock& operator=(ServeLock&&) = delete;
  ServeLock(const ServeLock&) = delete;
  ~ServeLock();

 private:
  explicit ServeLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace tabula::server
