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

Result<std::int64_t> database_now_ms(Connection& connection) {
  auto statement = connection.cached(
      connection.backend() == Backend::kPostgres
          ? "SELECT (extract(epoch FROM clock_timestamp()) * 1000)::bigint"
          : "SELECT CAST((julianday('now') - 2440587.5) * 86400000.0 AS INTEGER)");
  if (!statement) return statement.failure();
  auto row = (*statement)->step();
  if (!row) return row.failure();
  const std::int64_t now = *row ? (*statement)->column_int(0) : 0;
  (*statement)->reset();
  return now;
}

}  // namespace tabula::store
