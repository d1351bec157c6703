#include "store/copy.h"

#include <openssl/evp.h>

#include <array>
#include <cstring>

#include "store/catalog.h"
#include "store/database.h"
#include "store/migrations.h"

namespace tabula::store {
namespace {

std::string select_all(const TableInfo& table) {
  std::string sql = "SELECT ";
  for (std::size_t i = 0; i < table.columns.size(); ++i) {
    sql += (i ? ", " : "") + std::string(table.columns[i].name);
  }
  return sql + " FROM " + table.name;
}

void put_u64(std::string& out, std::uint64_t v) {
  for (int shift = 56; shift >= 0; shift -= 8) out += static_cast<char>((v >> shift) & 0xFF);
}

// A row as the checksum sees it: per column a tag (null, or the kind) and its
// value: integers and doubles as 8 bytes, text and blobs with their length.
void encode_row(const Statement& row, const TableInfo& table, std::string& out) {
  out.clear();
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    const int column = static_cast<int>(c);
    if (row.column_is_null(column)) {
      out += 'N';
      continue;
    }
    switch (table.columns[c].kind) {
      case ColumnKind::kInt:
        out += 'I';
        put_u64(out, static_cast<std::uint64_t>(row.column_int(column)));
        break;
      case ColumnKind::kReal: {
        const double value = row.column_double(column);
        std::uint64_t bits;
        std::memcpy(&bits, &value, sizeof bits);
        out += 'R';
        put_u64(out, bits);
        break;
      }
      case ColumnKind::kText:
      case ColumnKind::kBlob: {
        const std::string_view bytes = table.columns[c].kind == ColumnKind::kText
                                           ? row.column_text(column)
                                           : row.column_blob(column);
        out += table.columns[c].kind == ColumnKind::kText ? 'T' : 'B';
        put_u64(out, bytes.size());
        out.append(bytes.data(), bytes.size());
        break;
      }
    }
  }
}

// Order-independent: the sum of the rows' digests.
class TableDigest {
 public:
  TableDigest() : context_(EVP_MD_CTX_new()) {}
  ~TableDigest() { EVP_MD_CTX_free(context_); }
  TableDigest(const TableDigest&) = delete;
  TableDigest& operator=(const TableDigest&) = delete;

  void add(const std::string& row) {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int size = 0;
    EVP_DigestInit_ex(context_, EVP_sha256(), nullptr);
    EVP_DigestUpdate(context_, row.data(), row.size());
    EVP_DigestFinal_ex(context_, digest, &size);
    for (int half = 0; half < 2; ++half) {
      std::uint64_t word = 0;
      for (int i = 0; i < 8; ++i) word = word << 8 | digest[half * 8 + i];
      sums_[half] += word;
    }
  }
  std::string hex() const {
    static const char* digits = "0123456789abcdef";
    std::string out;
    for (std::uint64_t word : sums_) {
      for (int shift = 60; shift >= 0; shift -= 4) out += digits[(word >> shift) & 0xF];
    }
    return out;
  }

 private:
  EVP_MD_CTX* context_;
  std::array<std::uint64_t, 2> sums_{};
};

Result<TableSummary> summarize_table(Connection& connection, const TableInfo& table) {
  auto statement = connection.prepare(select_all(table));
  if (!statement) return statement.failure();
  TableSummary summary;
  summary.table = table.name;
  TableDigest digest;
  std::string row;
  auto read = for_each_row(**statement, [&](const Statement& r) {
    encode_row(r, table, row);
    digest.add(row);
    ++summary.rows;
  });
  if (!read) return read.failure();
  summary.checksum = digest.hex();
  return summary;
}

// Copies one table's rows, column by column as the catalogue says.
Result<Unit> copy_table(Connection& from, Connection& to, const TableInfo& table) {
  auto rows = from.prepare(select_all(table));
  if (!rows) return rows.failure();
  auto bulk = to.bulk({table.name, table.columns, table.key_columns, BulkSpec::OnConflict::kFail});
  if (!bulk) return bulk.failure();
  BulkWriter& out = **bulk;
  auto copied = for_each_row(**rows, [&](const Statement& row) {
    for (std::size_t c = 0; c < table.columns.size(); ++c) {
      const int column = static_cast<int>(c);
      if (row.column_is_null(column)) {
        out.add_null();
        continue;
      }
      switch (table.columns[c].kind) {
        case ColumnKind::kInt:
          out.add(row.column_int(column));
          break;
        case ColumnKind::kReal:
          out.add(row.column_double(column));
          break;
        case ColumnKind::kText:
          out.add_text(row.column_text(column));
          break;
        case ColumnKind::kBlob:
          out.add_blob(row.column_blob(column));
          break;
      }
    }
    return out.end_row();
  });
  if (!copied) return copied;
  return out.finish();
}

// Runs `sql` and adds what its rows say (the first column) to `problems`,
// each line prefixed with `what`.
Result<Unit> collect(Connection& connection, const std::string& what, const std::string& sql,
                     std::vector<std::string>& problems, std::size_t limit = 10) {
  auto statement = connection.prepare(sql);
  if (!statement) return statement.failure();
  std::size_t found = 0;
  auto read = for_each_row(**statement, [&](const Statement& row) {
    if (++found <= limit) problems.push_back(what + std::string(row.column_text(0)));
  });
  if (!read) return read;
  if (found > limit) {
    problems.push_back(what + "... and " + std::to_string(found - limit) + " more");
  }
  return Unit{};
}

}  // namespace

Result<std::vector<TableSummary>> summarize(Connection& connection) {
  std::vector<TableSummary> tables;
  for (const TableInfo& table : catalog()) {
    auto summary = summarize_table(connection, table);
    if (!summary) return summary.failure();
    tables.push_back(std::move(summary).value());
  }
  return tables;
}

Result<CopyReport> copy_database(const std::string& from_url, const std::string& to_url) {
  auto from = open_database(from_url, Access::kRead);
  if (!from) return from.failure();
  auto to = open_database(to_url, Access::kWrite);
  if (!to) return to.failure();
  CopyReport report;
  report.from = (*from)->where();
  report.to = (*to)->where();
  if ((*from)->backend() == (*to)->backend() && report.from == report.to) {
    return make_error("db copy: " + report.from + " is both FROM and TO");
  }
  for (const TableInfo& table : catalog()) {
    auto rows = query_int(**to, std::string("SELECT count(*) FROM ") + table.name);
    if (!rows) return rows.failure();
    if (*rows > 0) {
      return make_error("db copy: " + report.to + " is not empty (table " + table.name + " has " +
                        std::to_string(*rows) +
                        " rows); copy into a new database, nothing was written");
    }
  }
  {
    auto transaction = Transaction::begin(**to);
    if (!transaction) return transaction.failure();
    // The source is read in one transaction too, so the copy is of one moment.
    if (auto begun = (*from)->begin(); !begun) return begun.failure();
    for (const TableInfo& table : catalog()) {
      if (auto copied = copy_table(**from, **to, table); !copied) {
        (*from)->rollback();
        return make_error("db copy: table " + std::string(table.name) + ": " + copied.error(),
                          copied.code());
      }
    }
    if ((*to)->backend() == Backend::kPostgres) {
      // Identity columns continue after the copied ids.
      for (const char* table : {"models", "training_runs", "distributed_runs",
                                "distributed_workers", "distributed_games"}) {
        const std::string sql = std::string("SELECT setval(pg_get_serial_sequence('") + table +
                                "', 'id'), coalesce(max(id), 0) + 1, false) FROM " + table;
        if (auto set = (*to)->exec(sql); !set) return set.failure();
      }
    }
    auto source = summarize(**from);
    (*from)->rollback();  // read-only: nothing to keep
    if (!source) return source.failure();
    report.source = std::move(source).value();
    if (auto committed = (*transaction)->commit(); !committed) return committed.failure();
  }
  auto copied = summarize(**to);
  if (!copied) return copied.failure();
  report.copied = std::move(copied).value();
  return report;
}

Result<CheckReport> check_database(const std::string& url_text) {
  auto url = parse_database_url(url_text);
  if (!url) return url.failure();
  auto connection = open_database(*url, Access::kRead);
  if (!connection) return connection.failure();
  Connection& db = **connection;
  CheckReport report;
  report.where = db.where();
  report.backend = db.backend();
  auto version = db.schema_version();
  if (!version) return version.failure();
  report.schema_version = *version;
  std::vector<std::string>& problems = report.problems;
  if (db.backend() == Backend::kSqlite) {
    auto integrity = db.prepare("PRAGMA integrity_check");
    if (!integrity) return integrity.failure();
    auto integrity_read = for_each_row(**integrity, [&](const Statement& row) {
      const std::string line(row.column_text(0));
      if (line != "ok") problems.push_back("integrity_check: " + line);
    });
    if (!integrity_read) return integrity_read.failure();
    if (auto checked =
            collect(db, "foreign key: ",
                    "SELECT \"table\" || ' row ' || rowid || ' refers to a missing ' || parent "
                    "FROM pragma_foreign_key_check",
                    problems);
        !checked) {
      return checked.failure();
    }
  } else {
    auto amcheck = query_int(db, "SELECT count(*) FROM pg_extension WHERE extname = 'amcheck'");
    if (!amcheck) return amcheck.failure();
    if (*amcheck > 0) {
      // Every B-tree index of Tabula's tables against its table
      // (bt_index_check with heapallindexed): a damaged one raises an error.
      auto indexes = db.prepare(
          "SELECT c.relname, bt_index_check(c.oid, true)::text FROM pg_index i JOIN pg_class c "
          "ON c.oid = i.indexrelid JOIN pg_namespace n ON n.oid = c.relnamespace JOIN pg_am a "
          "ON a.oid = c.relam WHERE n.nspname = current_schema() AND a.amname = 'btree'");
      if (!indexes) return indexes.failure();
      while (true) {
        auto row = (*indexes)->step();
        if (!row) {
          problems.push_back("amcheck: " + row.error());
          break;
        }
        if (!*row) break;
      }
    } else {
      report.notes.push_back(
          "the amcheck extension is not installed (CREATE EXTENSION amcheck): index structure "
          "not checked; PostgreSQL's write-ahead log keeps no half-written transaction");
    }
  }
  // Tabula's own: rows whose parent is gone, moves with a gap, counters that
  // disagree with their rows.
  struct Check {
    const char* what;
    const char* sql;
  };
  static const Check kChecks[] = {
      {"q_values of a missing model: model ",
       "SELECT DISTINCT CAST(model_id AS TEXT) FROM q_values q WHERE NOT EXISTS "
       "(SELECT 1 FROM models m WHERE m.id = q.model_id)"},
      {"training_runs of a missing model: run ",
       "SELECT CAST(id AS TEXT) FROM training_runs r WHERE NOT EXISTS "
       "(SELECT 1 FROM models m WHERE m.id = r.model_id)"},
      {"value_checkpoints of a missing model: model ",
       "SELECT DISTINCT CAST(model_id AS TEXT) FROM value_checkpoints v WHERE NOT EXISTS "
       "(SELECT 1 FROM models m WHERE m.id = v.model_id)"},
      {"value_books of a missing model: model ",
       "SELECT DISTINCT CAST(model_id AS TEXT) FROM value_books b WHERE NOT EXISTS "
       "(SELECT 1 FROM models m WHERE m.id = b.model_id)"},
      {"a Q-table whose entries differ from its rows: model ",
       "SELECT m.name FROM models m WHERE m.states > 0 AND m.entries <> "
       "(SELECT count(*) FROM q_values q WHERE q.model_id = m.id)"},
      {"game_moves of a missing game: ",
       "SELECT DISTINCT game_id FROM game_moves mv WHERE NOT EXISTS "
       "(SELECT 1 FROM games g WHERE g.id = mv.game_id)"},
      {"a game whose moves have a gap: ",
       "SELECT game_id FROM game_moves GROUP BY game_id HAVING max(ply) + 1 <> count(*) OR "
       "min(ply) <> 0"},
      {"tournament rows of a missing tournament: tournament ",
       "SELECT DISTINCT CAST(tournament AS TEXT) FROM tournament_games s WHERE NOT EXISTS "
       "(SELECT 1 FROM tournaments t WHERE t.id = s.tournament)"},
      {"a tournament game that does not exist: ",
       "SELECT s.game FROM tournament_games s WHERE s.game IS NOT NULL AND NOT EXISTS "
       "(SELECT 1 FROM games g WHERE g.id = s.game)"},
  };
  for (const Check& check : kChecks) {
    if (auto checked = collect(db, check.what, check.sql, problems); !checked) {
      return checked.failure();
    }
  }
  auto tables = summarize(db);
  if (!tables) return tables.failure();
  report.tables = std::move(tables).value();
  return report;
}

}  // namespace tabula::store
