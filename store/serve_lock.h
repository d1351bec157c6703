// One server per database: `tabula serve` holds an exclusive lock for as long
// as it runs, so a second server started on the same database is refused with
// a message that names the first (its pid), instead of two servers each
// restoring, playing and finishing the same games. On SQLite the lock is
// flock(2) on DB.serve-lock beside the file; on PostgreSQL an advisory lock
// held by a connection of its own. Both die with the process, so a killed
// server leaves nothing to clean up. Other tabula commands (train, bot add)
// may share the database with a server.
#pragma once

#include <memory>
#include <string>

#include "engine/result.h"

namespace tabula::store {

class Connection;

class ServeLock {
 public:
  static Result<ServeLock> acquire(const std::string& url);
  ServeLock(ServeLock&& other) noexcept;
  ServeLock& operator=(ServeLock&&) = delete;
  ServeLock(const ServeLock&) = delete;
  ~ServeLock();

 private:
  ServeLock(int fd, std::unique_ptr<Connection> connection);
  int fd_ = -1;
  std::unique_ptr<Connection> connection_;  // PostgreSQL: holds the advisory lock
};

}  // namespace tabula::store
