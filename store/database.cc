#include "store/database.h"

#include "store/migrations.h"
#include "store/postgres.h"
#include "store/sqlite.h"

namespace tabula::store {

Result<std::unique_ptr<Connection>> connect(const DatabaseUrl& url, Access access) {
  if (url.backend == Backend::kPostgres) return open_postgres(url.conninfo, url.text, access);
  return open_sqlite(url.path, access);
}

Result<std::unique_ptr<Connection>> open_database(const DatabaseUrl& url, Access access) {
  auto connection = connect(url, access);
  if (!connection) return connection.failure();
  if (auto checked = check_and_migrate(**connection, access); !checked) return checked.failure();
  if (url.backend == Backend::kSqlite && access == Access::kWrite) {
    if (auto started = start_sqlite_writes(**connection); !started) return started.failure();
  }
  return connection;
}

Result<std::unique_ptr<Connection>> open_database(const std::string& url, Access access) {
  auto parsed = parse_database_url(url);
  if (!parsed) return parsed.failure();
  return open_database(*parsed, access);
}

}  // namespace tabula::store
