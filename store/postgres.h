// The PostgreSQL backend (store/backend.h), through libpq.
#pragma once

#include <memory>
#include <string>

#include "store/backend.h"

namespace tabula::store {

// `conninfo` as libpq takes it (a URL or a keyword string); `where` names the
// database in messages.
Result<std::unique_ptr<Connection>> open_postgres(const std::string& conninfo,
                                                  const std::string& where, Access access);

}  // namespace tabula::store
