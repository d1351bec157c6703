// `tabula db copy FROM TO` and `tabula db check DB`: a whole database moved
// between backends (SQLite -> PostgreSQL and back), verified table by table,
// and the integrity checks of either backend.
//
// A table's checksum does not depend on the order the backend returns its
// rows in (PostgreSQL sorts text by its collation, SQLite by bytes): it is the
// sum of every row's SHA-256 (its first 16 bytes, as two 64-bit sums), each
// row encoded by its columns' kinds (store/catalog.h) the same way on both
// backends. Equal counts and checksums on both sides mean the same rows.
#pragma once

#include <string>
#include <vector>

#include "engine/result.h"
#include "store/backend.h"

namespace tabula::store {

struct TableSummary {
  std::string table;
  std::int64_t rows = 0;
  std::string checksum;  // 32 hex digits
  friend bool operator==(const TableSummary&, const TableSummary&) = default;
};

// Every table of the catalogue, counted and summed.
Result<std::vector<TableSummary>> summarize(Connection& connection);

struct CopyReport {
  std::string from, to;
  std::vector<TableSummary> source, copied;  // the same tables, in order
  bool identical() const { return source == copied; }
};

// Copies every row of `from` (which must be at the current schema version and
// is only read) into `to` (made or upgraded to it, and empty of Tabula's rows)
// in one transaction, then compares the two table by table. An error, and
// nothing written, when `to` holds rows or the copy fails; a report whose
// identical() is false when the tables differ afterwards.
Result<CopyReport> copy_database(const std::string& from, const std::string& to);

struct CheckReport {
  std::string where;
  Backend backend = Backend::kSqlite;
  int schema_version = 0;
  std::vector<TableSummary> tables;
  std::vector<std::string> problems;  // none: the database is sound
  std::vector<std::string> notes;     // what could not be checked, and why
};

// The backend's own checks (SQLite: integrity_check, foreign_key_check;
// PostgreSQL: amcheck on every index when the extension is installed) and
// Tabula's (every row's parent exists, a game's moves have no gap, a
// Q-table's counters match its rows). Read-only.
Result<CheckReport> check_database(const std::string& url);

}  // namespace tabula::store
