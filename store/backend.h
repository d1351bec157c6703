// The store's ground floor: one small interface to a database connection, with
// two implementations, SQLite (store/sqlite.h, the embedded default) and
// PostgreSQL (store/postgres.h, for servers that outgrow one machine). The
// migrations and the repositories above use only this; nothing above the
// store names a backend.
//
// SQL is written once, in the dialect both understand (upserts with ON
// CONFLICT, RETURNING, `?` parameters: PostgreSQL's connection numbers them),
// with times bound as unix seconds from C++ rather than computed by the
// database. Where the two really differ (DDL, bulk loads, the schema's
// version stamp) the connection does it or the migration says both.
//
// Errors are Results whose code is a Fault when the caller can act on it: a
// busy database, a full disk, a constraint, a lost connection.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "engine/result.h"

namespace tabula::store {

enum class Backend { kSqlite, kPostgres };
std::string_view backend_name(Backend backend);  // "sqlite", "postgresql"

// kRead: the database must exist and is not changed (play, eval, export,
// listings). kWrite: created when missing, migrated to the current schema.
enum class Access { kRead, kWrite };

// The failures that matter to a caller (Error::code); kNone for the rest.
enum class Fault : int {
  kNone = 0,
  kBusy,            // another writer holds the database longer than we wait
  kFull,            // the disk (or the file size limit) is full
  kConstraint,      // a unique key or a foreign key refused the row
  kConnectionLost,  // the database server went away; reconnect() and retry
  kCorrupt,         // the file is damaged or not a database
  kReadOnly,        // the file or the database may not be written
};
Error fault_error(Fault fault, std::string message);
template <class T>
Fault fault_of(const Result<T>& result) {
  return static_cast<Fault>(result.code());
}

enum class ColumnType { kNull, kInt, kReal, kText, kBlob };

// A prepared statement: prepare once, bind and run (or step) per row. Not
// shared between threads; lives no longer than its connection.
class Statement {
 public:
  virtual ~Statement() = default;
  // Parameters by 1-based index; they stay bound until reset().
  virtual void bind(int index, std::int64_t value) = 0;
  virtual void bind(int index, double value) = 0;
  virtual void bind_text(int index, std::string_view text) = 0;
  virtual void bind_blob(int index, std::string_view bytes) = 0;
  virtual void bind_null(int index) = 0;
  void bind(int index, int value) { bind(index, static_cast<std::int64_t>(value)); }
  void bind(int index, std::optional<std::int64_t> value) {
    value ? bind(index, *value) : bind_null(index);
  }

  // true while a row is available, false when done.
  virtual Result<bool> step() = 0;
  // Runs to completion (INSERT, UPDATE, DELETE) and is ready to run again with
  // new bindings. Inside a transaction PostgreSQL may only queue it and report
  // a failure at the next read or at commit, which fails the transaction.
  virtual Result<Unit> run() = 0;
  // Ends the current rows and clears the bindings.
  virtual void reset() = 0;

  // Columns of the current row, 0-based. NULL reads as 0 or "".
  virtual ColumnType column_type(int column) const = 0;
  bool column_is_null(int column) const { return column_type(column) == ColumnType::kNull; }
  virtual std::int64_t column_int(int column) const = 0;
  virtual double column_double(int column) const = 0;
  virtual std::string_view column_text(int column) const = 0;
  virtual std::string_view column_blob(int column) const = 0;
  std::optional<std::int64_t> column_optional_int(int column) const {
    return column_is_null(column) ? std::nullopt : std::optional(column_int(column));
  }
};

// A column of a bulk write (and of the table catalogue, store/catalog.h).
enum class ColumnKind { kInt, kReal, kText, kBlob };
struct BulkColumn {
  const char* name;
  ColumnKind kind;
};

// Many rows of one table in one go: the Q-table checkpoint, a batch of moves,
// `tabula db copy`. SQLite binds a prepared INSERT per row (in-process, as fast
// as it gets); PostgreSQL streams the rows with COPY and, for an upsert,
// merges them with one INSERT ... SELECT ... ON CONFLICT.
struct BulkSpec {
  std::string table;
  std::vector<BulkColumn> columns;
  // The first `key_columns` columns are the table's key. With `on_conflict`
  // kUpdate a row whose key exists replaces the other columns; kIgnore keeps the
  // stored row (a write replayed after a lost connection); kFail is a
  // constraint error.
  int key_columns = 0;
  enum class OnConflict { kFail, kUpdate, kIgnore } on_conflict = OnConflict::kFail;
};

class BulkWriter {
 public:
  virtual ~BulkWriter() = default;
  // The next column of the current row, in the spec's order.
  virtual void add(std::int64_t value) = 0;
  virtual void add(double value) = 0;
  virtual void add_text(std::string_view text) = 0;
  virtual void add_blob(std::string_view bytes) = 0;
  virtual void add_null() = 0;
  void add(int value) { add(static_cast<std::int64_t>(value)); }
  void add(std::optional<std::int64_t> value) { value ? add(*value) : add_null(); }
  virtual Result<Unit> end_row() = 0;
  // Writes what is left; the rows are in the table once the transaction commits.
  virtual Result<Unit> finish() = 0;
};

// A NOTIFY heard on a channel the connection LISTENs to.
struct Notification {
  std::string channel;
  std::string payload;
};

// One connection. Used by one thread at a time.
class Connection {
 public:
  virtual ~Connection() = default;
  // The statement for `sql`, prepared on first use and kept (keyed by the
  // pointer: pass a string literal), reset and unbound; dropped on reconnect.
  Result<Statement*> cached(const char* sql);
  virtual Backend backend() const = 0;
  // The database as messages name it: the file, or the URL (never a password).
  virtual const std::string& where() const = 0;

  virtual Result<std::unique_ptr<Statement>> prepare(std::string_view sql) = 0;
  // Statements without parameters or rows (DDL), several separated by ';'.
  virtual Result<Unit> exec(std::string_view sql) = 0;
  // A bulk write of `spec`'s rows; only inside a transaction.
  virtual Result<std::unique_ptr<BulkWriter>> bulk(const BulkSpec& spec) = 0;

  // BEGIN (SQLite: IMMEDIATE, the write lock at once) ... COMMIT.
  virtual Result<Unit> begin() = 0;
  virtual Result<Unit> commit() = 0;
  virtual void rollback() = 0;

  // The schema version stamped in the database (0: none), and whether the
  // database holds anything that is not Tabula's.
  virtual Result<int> schema_version() = 0;
  virtual Result<Unit> set_schema_version(int version) = 0;
  virtual Result<bool> has_foreign_tables() = 0;
  virtual Result<bool> has_table(std::string_view table) = 0;
  // Serializes schema changes between processes (PostgreSQL: an advisory lock
  // held to the end of the transaction; SQLite: BEGIN IMMEDIATE already does).
  virtual Result<Unit> lock_schema() = 0;

  // After Fault::kConnectionLost: a new session to the same database (what was
  // prepared is gone; repositories prepare again). SQLite never loses one.
  virtual Result<Unit> reconnect() = 0;
  // PostgreSQL: waits up to `timeout_ms` for NOTIFYs on the channels this
  // connection has LISTENed to (exec("LISTEN ...")) and returns those that
  // came (none on a timeout); Fault::kConnectionLost when the server is gone.
  // SQLite has no other process to hear from: an error.
  virtual Result<std::vector<Notification>> wait_notifications(int timeout_ms);
  // Bytes the backend's library holds on the heap in this process (SQLite's
  // page caches), for /healthz; 0 when it does not say.
  virtual std::int64_t memory_used() const { return 0; }

 protected:
  // Implementations call this before closing their handle and on reconnect.
  void forget_statements() { cache_.clear(); }

 private:
  std::vector<std::pair<const char*, std::unique_ptr<Statement>>> cache_;
};

// The store as /healthz shows it.
struct StoreHealth {
  Backend backend = Backend::kSqlite;
  bool connected = true;
  bool accepting_new_games = true;
  std::int64_t queued_writes = 0;
  std::int64_t reconnects = 0;      // times the connection came back
  std::int64_t write_failures = 0;  // batches that failed for another reason
  std::int64_t memory_bytes = 0;    // the backend library's heap (SQLite's caches)
};

// BEGIN ... COMMIT; rolls back when destroyed uncommitted.
class Transaction {
 public:
  static Result<std::unique_ptr<Transaction>> begin(Connection& connection);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  Result<Unit> commit();

 private:
  explicit Transaction(Connection& connection) : connection_(connection) {}
  Connection& connection_;
  bool done_ = false;
};

// A statement as errors name it: its first 60 characters, in quotes.
std::string statement_excerpt(std::string_view sql);

// Runs `sql` with no parameters and returns the first column of its first row
// (0 when there is none): counts, versions.
Result<std::int64_t> query_int(Connection& connection, std::string_view sql);

// Steps through every row of `s`, calling `visit(row)` on each; a `visit` that
// returns Result<Unit> stops the walk with its error. `s` is reset at the end
// and on an error, so a cached statement is ready to run again.
template <class Visit>
Result<Unit> for_each_row(Statement& s, Visit&& visit) {
  for (;;) {
    auto row = s.step();
    if (!row) {
      s.reset();
      return row.failure();
    }
    if (!*row) break;
    const Statement& current = s;
    if constexpr (std::is_void_v<std::invoke_result_t<Visit&, const Statement&>>) {
      visit(current);
    } else if (Result<Unit> visited = visit(current); !visited) {
      s.reset();
      return visited;
    }
  }
  s.reset();
  return Unit{};
}

// Every row of `s` made into a value by `make(row)`, in order.
template <class Make>
auto read_rows(Statement& s, Make&& make)
    -> Result<std::vector<std::invoke_result_t<Make&, const Statement&>>> {
  std::vector<std::invoke_result_t<Make&, const Statement&>> rows;
  auto read = for_each_row(s, [&](const Statement& row) { rows.push_back(make(row)); });
  if (!read) return read.failure();
  return rows;
}

}  // namespace tabula::store
