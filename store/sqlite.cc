#include "store/sqlite.h"

#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>

namespace tabula::store {
namespace {

// "TABL" in PRAGMA application_id marks a Tabula file.
constexpr std::int64_t kApplicationId = 0x5441424C;

// Why a write to `path` may have failed, as "; ..." words, or "".
std::string write_failure_cause(const std::string& path) {
  std::string cause;
  const std::filesystem::path file(path);
  struct statvfs disk {};
  const std::string dir = file.has_parent_path() ? file.parent_path().string() : ".";
  if (statvfs(dir.c_str(), &disk) == 0) {
    const auto free_bytes = static_cast<std::uint64_t>(disk.f_bavail) * disk.f_frsize;
    if (free_bytes < (std::uint64_t{1} << 20)) {
      cause += "; the disk holding it is full (" + std::to_string(free_bytes / 1024) + " KiB free)";
    }
  }
  rlimit limit{};
  if (getrlimit(RLIMIT_FSIZE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
    cause += "; this process may not write files past " + std::to_string(limit.rlim_cur) +
             " bytes (the file size limit, ulimit -f)";
  }
  return cause;
}

class SqliteConnection;

class SqliteStatement final : public Statement {
 public:
  SqliteStatement(SqliteConnection& connection, sqlite3_stmt* stmt)
      : connection_(connection), stmt_(stmt) {}
  ~SqliteStatement() override { sqlite3_finalize(stmt_); }

  void bind(int index, std::int64_t value) override { sqlite3_bind_int64(stmt_, index, value); }
  void bind(int index, double value) override { sqlite3_bind_double(stmt_, index, value); }
  void bind_text(int index, std::string_view text) override {
    sqlite3_bind_text(stmt_, index, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT);
  }
  void bind_blob(int index, std::string_view bytes) override {
    bind_blob_as(index, bytes, SQLITE_TRANSIENT);
  }
  // SQLITE_STATIC: the bytes stay valid until the statement has run (no copy).
  void bind_blob_as(int index, std::string_view bytes, sqlite3_destructor_type lifetime) {
    // A zero-length blob must not bind as NULL: pass a non-null pointer.
    static const char kEmpty = 0;
    sqlite3_bind_blob(stmt_, index, bytes.empty() ? &kEmpty : bytes.data(),
                      static_cast<int>(bytes.size()), lifetime);
  }
  void bind_null(int index) override { sqlite3_bind_null(stmt_, index); }

  Result<bool> step() override;
  Result<Unit> run() override {
    auto stepped = step();
    sqlite3_reset(stmt_);
    if (!stepped) return stepped.failure();
    return Unit{};
  }
  void reset() override {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }

  ColumnType column_type(int column) const override {
    switch (sqlite3_column_type(stmt_, column)) {
      case SQLITE_INTEGER:
        return ColumnType::kInt;
      case SQLITE_FLOAT:
        return ColumnType::kReal;
      case SQLITE_TEXT:
        return ColumnType::kText;
      case SQLITE_BLOB:
        return ColumnType::kBlob;
      default:
        return ColumnType::kNull;
    }
  }
  std::int64_t column_int(int column) const override { return sqlite3_column_int64(stmt_, column); }
  double column_double(int column) const override { return sqlite3_column_double(stmt_, column); }
  std::string_view column_text(int column) const override {
    const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
    return text ? std::string_view(text, sqlite3_column_bytes(stmt_, column)) : std::string_view();
  }
  std::string_view column_blob(int column) const override {
    const auto* bytes = static_cast<const char*>(sqlite3_column_blob(stmt_, column));
    return bytes ? std::string_view(bytes, sqlite3_column_bytes(stmt_, column))
                 : std::string_view();
  }

 private:
  SqliteConnection& connection_;
  sqlite3_stmt* stmt_;
};

class SqliteConnection final : public Connection {
 public:
  SqliteConnection(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  ~SqliteConnection() override {
    forget_statements();  // finalized before the close
    sqlite3_close(db_);
  }

  Backend backend() const override { return Backend::kSqlite; }
  const std::string& where() const override { return path_; }
  sqlite3* handle() const { return db_; }

  // "<path>: <what>: <sqlite's message>", with the Fault it is.
  Error error(std::string_view what) const {
    const int code = sqlite3_errcode(db_) & 0xFF;
    std::string why = sqlite3_errmsg(db_);
    // A damaged file is the same problem whatever statement met it.
    if (code == SQLITE_NOTADB) {
      return fault_error(Fault::kCorrupt,
                         path_ + ": not a SQLite database (corrupt, or another kind of file)");
    }
    if (code == SQLITE_CORRUPT) {
      return fault_error(Fault::kCorrupt, path_ + ": database file is corrupt (" + why + ")");
    }
    Fault fault = Fault::kNone;
    if (code == SQLITE_READONLY) {
      why = "file is read-only (" + why + ")";
      fault = Fault::kReadOnly;
    }
    if (code == SQLITE_BUSY || code == SQLITE_LOCKED) fault = Fault::kBusy;
    if (code == SQLITE_CONSTRAINT) fault = Fault::kConstraint;
    // A failed write: SQLite says "database or disk is full" or a bare "disk I/O
    // error" (a write past `ulimit -f`, EFBIG), and its errno is often gone by
    // now; so look at the disk and the limit and say which one it was.
    if (code == SQLITE_FULL || code == SQLITE_IOERR) {
      const std::string cause = write_failure_cause(path_);
      if (code == SQLITE_FULL || !cause.empty()) fault = Fault::kFull;
      why += cause;
    }
    return fault_error(fault, path_ + ": " + std::string(what) + ": " + why);
  }

  Result<std::unique_ptr<Statement>> prepare(std::string_view sql) override {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v3(db_, sql.data(), static_cast<int>(sql.size()), SQLITE_PREPARE_PERSISTENT,
                           &stmt, nullptr) != SQLITE_OK) {
      return error("preparing " + statement_excerpt(sql));
    }
    return std::unique_ptr<Statement>(std::make_unique<SqliteStatement>(*this, stmt));
  }

  Result<Unit> exec(std::string_view sql) override {
    const std::string text(sql);
    if (sqlite3_exec(db_, text.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) {
      return error(statement_excerpt(text));
    }
    return Unit{};
  }

  Result<std::unique_ptr<BulkWriter>> bulk(const BulkSpec& spec) override;

  Result<Unit> begin() override { return exec("BEGIN IMMEDIATE"); }
  Result<Unit> commit() override { return exec("COMMIT"); }
  void rollback() override { sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr); }

  Result<int> schema_version() override {
    auto version = query_int(*this, "PRAGMA user_version");
    if (!version) return version.failure();
    return static_cast<int>(*version);
  }
  Result<Unit> set_schema_version(int version) override {
    return exec("PRAGMA user_version = " + std::to_string(version) +
                "; PRAGMA application_id = " + std::to_string(kApplicationId));
  }
  Result<bool> has_foreign_tables() override {
    // The first read fails on a file that is not SQLite; nothing has been written.
    auto tables = query_int(*this, "SELECT count(*) FROM sqlite_master");
    if (!tables) return tables.failure();
    auto app = query_int(*this, "PRAGMA application_id");
    if (!app) return app.failure();
    return *tables > 0 && *app != kApplicationId;
  }
  Result<bool> has_table(std::string_view table) override {
    auto statement =
        prepare("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?");
    if (!statement) return statement.failure();
    (*statement)->bind_text(1, table);
    auto row = (*statement)->step();
    if (!row) return row.failure();
    return (*statement)->column_int(0) > 0;
  }
  Result<Unit> lock_schema() override { return Unit{}; }  // BEGIN IMMEDIATE holds the file
  Result<Unit> reconnect() override { return Unit{}; }
  std::int64_t memory_used() const override { return sqlite3_memory_used(); }

 private:
  sqlite3* db_;
  std::string path_;
};

Result<bool> SqliteStatement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  auto failed = connection_.error(statement_excerpt(sqlite3_sql(stmt_)));
  sqlite3_reset(stmt_);
  return failed;
}

// One prepared INSERT, bound column by column and run per row.
class SqliteBulkWriter final : public BulkWriter {
 public:
  explicit SqliteBulkWriter(std::unique_ptr<Statement> insert)
      : insert_(std::move(insert)), statement_(static_cast<SqliteStatement&>(*insert_)) {}
  void add(std::int64_t value) override { statement_.bind(++column_, value); }
  void add(double value) override { statement_.bind(++column_, value); }
  void add_text(std::string_view text) override { statement_.bind_text(++column_, text); }
  // The rows of a checkpoint are bound from the table itself: no copy.
  void add_blob(std::string_view bytes) override {
    statement_.bind_blob_as(++column_, bytes, SQLITE_STATIC);
  }
  void add_null() override { statement_.bind_null(++column_); }
  Result<Unit> end_row() override {
    column_ = 0;
    return statement_.run();
  }
  Result<Unit> finish() override { return Unit{}; }

 private:
  std::unique_ptr<Statement> insert_;
  SqliteStatement& statement_;
  int column_ = 0;
};

Result<std::unique_ptr<BulkWriter>> SqliteConnection::bulk(const BulkSpec& spec) {
  std::string sql = "INSERT INTO " + spec.table + " (";
  std::string values, keys, updates;
  for (std::size_t i = 0; i < spec.columns.size(); ++i) {
    const std::string name = spec.columns[i].name;
    sql += (i ? ", " : "") + name;
    values += i ? ", ?" : "?";
    if (static_cast<int>(i) < spec.key_columns) {
      keys += (i ? ", " : "") + name;
    } else {
      updates += (updates.empty() ? "" : ", ") + name + " = excluded." + name;
    }
  }
  sql += ") VALUES (" + values + ")";
  if (spec.on_conflict == BulkSpec::OnConflict::kUpdate) {
    sql += " ON CONFLICT (" + keys + ") DO UPDATE SET " + updates;
  } else if (spec.on_conflict == BulkSpec::OnConflict::kIgnore) {
    sql += " ON CONFLICT DO NOTHING";
  }
  auto insert = prepare(sql);
  if (!insert) return insert.failure();
  return std::unique_ptr<BulkWriter>(std::make_unique<SqliteBulkWriter>(std::move(insert).value()));
}

}  // namespace

Result<std::unique_ptr<Connection>> open_sqlite(const std::string& path, Access access) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool exists = fs::exists(path, ec);
  if (!exists) {
    if (access == Access::kRead) return make_error(path + ": no such database file");
    const fs::path parent = fs::path(path).parent_path();
    if (!parent.empty() && !fs::is_directory(parent, ec)) {
      return make_error(path + ": cannot create the database: directory '" + parent.string() +
                        "' does not exist");
    }
  } else {
    if (fs::is_directory(path, ec)) {
      return make_error(path + ": is a directory, not a database file");
    }
    // No write permission bit counts as read-only even for root, who may write
    // anyway: the user marked the file as not to be changed.
    const auto perms = fs::status(path, ec).permissions();
    const bool no_write_bit =
        (perms & (fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write)) ==
        fs::perms::none;
    if (access == Access::kWrite && (no_write_bit || ::access(path.c_str(), W_OK) != 0)) {
      return fault_error(Fault::kReadOnly,
                         path + ": file is read-only (training needs to write it)");
    }
  }
  sqlite3* db = nullptr;
  const int flags =
      access == Access::kRead ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  const int rc = sqlite3_open_v2(path.c_str(), &db, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    std::string message = path + ": cannot open: " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc));
    sqlite3_close(db);
    return make_error(message);
  }
  sqlite3_busy_timeout(db, 5000);
  sqlite3_exec(db, "PRAGMA cache_size = -65536", nullptr, nullptr, nullptr);  // 64 MiB
  sqlite3_extended_result_codes(db, 1);
  return std::unique_ptr<Connection>(std::make_unique<SqliteConnection>(db, path));
}

Result<Unit> start_sqlite_writes(Connection& connection) {
  return connection.exec(
      "PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL; PRAGMA foreign_keys = ON");
}

}  // namespace tabula::store
