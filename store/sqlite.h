// The SQLite backend (store/backend.h): Tabula's default, one file, nothing to
// install or run. RAII over the C API after SQLiteCpp's design: a statement is
// prepared once and bound/reset per row; errors name the file, and a failed
// write says whether the disk or the file size limit was the cause.
//
// Opening checks the file before anything is written: a missing file (read),
// a missing directory, a directory, a read-only file (write) are one-line
// errors naming the file, and the file is left untouched.
#pragma once

#include <memory>
#include <string>

#include "store/backend.h"

namespace tabula::store {

Result<std::unique_ptr<Connection>> open_sqlite(const std::string& path, Access access);

// What a write-mode connection sets once the file is known to be Tabula's:
// write-ahead logging (readers never wait for the writer), foreign keys.
Result<Unit> start_sqlite_writes(Connection& connection);

}  // namespace tabula::store
