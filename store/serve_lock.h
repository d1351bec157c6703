// One server per database, or on PostgreSQL one per instance name (several
// instances are one server there, docs/deploy.md): `tabula serve` holds an exclusive lock for as
// long as it runs, so a second server started on the same database is refused with a message that
// names the first (its pid), instead of two servers each restoring, playing and finishing the same
// games. On SQLite the lock is flock(2) on DB.serve-lock beside the file; on PostgreSQL an advisory
// lock held by a connection of its own. Both die with the process, so a killed server leaves
// nothing to clean up. Other tabula commands (train, bot add) may share the database with a server.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "engine/result.h"

namespace tabula::store {

class Connection;

// PostgreSQL: pg_advisory_lock(kServeLockKey, hashtext(instance)) is held by
// a running instance's own connection, so it is free once that process has
// gone (its session ends with it).
inline constexpr std::int32_t kServeLockKey = 0x54425356;  // "TBSV"

class ServeLock {
 public:
  // `instance`: the name a PostgreSQL server of several runs under.
  static Result<ServeLock> acquire(const std::string& url, const std::string& instance = "");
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
