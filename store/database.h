// The store's one `open`: a database URL (store/url.h) to a connection whose
// database is Tabula's at the current schema version (store/migrations.h).
// Everything above the store opens through here and never names a backend.
#pragma once

#include <memory>
#include <string>

#include "store/backend.h"
#include "store/url.h"

namespace tabula::store {

Result<std::unique_ptr<Connection>> open_database(const std::string& url, Access access);
Result<std::unique_ptr<Connection>> open_database(const DatabaseUrl& url, Access access);

// A connection to the database without the schema checks (tests, `db check`
// of a damaged database).
Result<std::unique_ptr<Connection>> connect(const DatabaseUrl& url, Access access);

// The database's clock now, in unix milliseconds: the one clock every process
// on a shared database agrees on (instances' heartbeats, trainings' progress).
Result<std::int64_t> database_now_ms(Connection& connection);

}  // namespace tabula::store
