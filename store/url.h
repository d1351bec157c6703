// `--db` as the commands take it: a database URL.
//   FILE, sqlite:FILE               a SQLite file (the default, data/tabula.db)
//   postgresql://user@host:port/db  a PostgreSQL database (also postgres://)
//   host=... dbname=... user=...    a libpq keyword string
// The password never comes from the command line, where `ps` shows it: a URL
// or keyword string with one is refused, and libpq takes it from PGPASSWORD or
// ~/.pgpass as usual.
#pragma once

#include <string>

#include "engine/result.h"
#include "store/backend.h"

namespace tabula::store {

struct DatabaseUrl {
  Backend backend = Backend::kSqlite;
  std::string path;      // SQLite: the file
  std::string conninfo;  // PostgreSQL: what libpq connects with
  std::string text;      // as given; names the database in messages
};

Result<DatabaseUrl> parse_database_url(const std::string& text);

}  // namespace tabula::store
