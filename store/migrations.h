// The one versioned list of schema changes for every table Tabula keeps
// (store/migrations.cc), applied the same way on both backends: step N takes a
// database from version N-1 to N in a transaction of its own, with the
// version stamped in the same transaction, so a crash leaves a database at a
// version, never between two. An older database is upgraded in place when
// opened for writing; one at a newer version than this build knows is refused
// with a message that says so, and left alone.
#pragma once

#include "store/backend.h"

namespace tabula::store {

// The schema version this build reads and writes.
inline constexpr int kSchemaVersion = 9;

// Checks what `connection` holds and, for kWrite, brings it to kSchemaVersion.
// Refused (nothing written): not a Tabula database, a newer version, a missing
// table; for kRead also an empty or an older database.
Result<Unit> check_and_migrate(Connection& connection, Access access);

}  // namespace tabula::store
