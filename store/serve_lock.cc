#include "store/serve_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "store/database.h"

namespace tabula::store {
namespace {}  // namespace

ServeLock::ServeLock(int fd, std::unique_ptr<Connection> connection)
    : fd_(fd), connection_(std::move(connection)) {}

ServeLock::ServeLock(ServeLock&& other) noexcept
    : fd_(other.fd_), connection_(std::move(other.connection_)) {
  other.fd_ = -1;
}

ServeLock::~ServeLock() {
  if (fd_ >= 0) ::close(fd_);
}

Result<ServeLock> ServeLock::acquire(const std::string& url_text, const std::string& instance) {
  auto url = parse_database_url(url_text);
  if (!url) return url.failure();
  if (url->backend == Backend::kPostgres) {
    auto connection = connect(*url, Access::kWrite);
    if (!connection) return connection.failure();
    // The key of "the server of this database" and the instance's name.
    auto statement = (*connection)->prepare("SELECT pg_try_advisory_lock(?, hashtext(?))");
    if (!statement) return statement.failure();
    (*statement)->bind(1, static_cast<std::int64_t>(kServeLockKey));
    (*statement)->bind_text(2, instance);
    auto row = (*statement)->step();
    if (!row) return row.failure();
    const bool locked = *row && (*statement)->column_text(0) == "t";
    (*statement)->reset();
    if (!locked) {
      return make_error("database " + url->text +
                        " is in use by another tabula serve as instance '" + instance +
                        "': stop it first, or give this one another --instance (or another --db)");
    }
    return ServeLock(-1, std::move(connection).value());
  }
  const std::string& db_path = url->path;
  const std::string path = db_path + ".serve-lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    return make_error("cannot open " + path + " (the server's lock beside " + db_path +
                      "): " + std::strerror(errno));
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    char pid[32] = {};
    const auto n = ::pread(fd, pid, sizeof pid - 1, 0);
    ::close(fd);
    if (error != EWOULDBLOCK) {
      return make_error("cannot lock " + path + ": " + std::strerror(error));
    }
    std::string holder = n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : "";
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    return make_error("database " + db_path + " is in use by another tabula serve" +
                      (holder.empty() ? "" : " (pid " + holder + ")") +
                      ": stop it first, or give this one another --db");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) < 0) {
    // The pid is only for the message above; the lock is what counts.
  }
  return ServeLock(fd, nullptr);
}

}  // namespace tabula::store
