// The SQLite store: the one layer through which Tabula reads and writes its
// database file (default data/tabula.db). Two levels:
//  - sql::Database / sql::Statement / sql::Transaction: RAII over the SQLite C API
//    (after SQLiteCpp's design). A statement is prepared once and bound/reset per
//    row; a transaction rolls back in its destructor unless committed;
//    destructors never throw. Failures are Result errors naming the file.
//  - Store: the learner's tables (models, q_values, training_runs; data/schema.sql,
//    embedded at build time). Opening checks the file before anything is written:
//    a missing, read-only, corrupt or foreign/wrong-schema file is a one-line error
//    naming the file and the problem, and the file is left untouched. An older
//    Tabula schema is migrated on open for writing. Write access uses WAL mode.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/qtable.h"
#include "engine/result.h"

namespace tabula {

namespace sql {

struct Unit {};  // the value of a Result that has nothing to return

class Database {
 public:
  enum class Access { kRead, kWrite };
  // Opens an existing file, or (kWrite) creates it; no checks of the contents.
  static Result<std::unique_ptr<Database>> open(const std::string& path, Access access);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  sqlite3* handle() const { return db_; }
  const std::string& path() const { return path_; }
  // Runs statements without results.
  Result<Unit> exec(std::string_view sql);
  // "<path>: <what>: <sqlite's message>".
  Error error(std::string_view what) const;

 private:
  Database(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  sqlite3* db_;
  std::string path_;
};

class Statement {
 public:
  static Result<std::unique_ptr<Statement>> prepare(Database& db, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Binding by 1-based index.
  void bind(int index, std::int64_t value);
  void bind(int index, double value);
  void bind_text(int index, std::string_view text);
  void bind_null(int index);
  // kStatic: the bytes stay valid until the statement is reset (no copy).
  enum class Lifetime { kCopy, kStatic };
  void bind_blob(int index, std::string_view bytes, Lifetime lifetime = Lifetime::kCopy);
  // true while a row is available, false when done.
  Result<bool> step();
  // Steps to completion (INSERT/UPDATE) and resets.
  Result<Unit> run();
  void reset();

  std::int64_t column_int(int column) const;  // 0 for NULL
  bool column_is_null(int column) const;
  double column_double(int column) const;
  std::string_view column_text(int column) const;
  std::string_view column_blob(int column) const;

 private:
  Statement(Database& db, sqlite3_stmt* stmt) : db_(db), stmt_(stmt) {}
  Database& db_;
  sqlite3_stmt* stmt_;
};

// BEGIN IMMEDIATE ... COMMIT; rolls back when destroyed uncommitted.
class Transaction {
 public:
  static Result<std::unique_ptr<Transaction>> begin(Database& db);
  ~Transaction();
  Result<Unit> commit();

 private:
  explicit Transaction(Database& db) : db_(db) {}
  Database& db_;
  bool done_ = false;
};

}  // namespace sql

// A row of `models`.
struct ModelInfo {
  std::int64_t id = 0;
  std::string name;
  std::string game;
  std::string game_params;  // JSON object of the GameParams
  std::string hyperparams;  // JSON object of the learner's settings
  std::int64_t episodes = 0;
  std::int64_t states = 0;             // rows of the Q-table
  std::int64_t entries = 0;            // (state, move) entries
  std::string created_at, updated_at;  // ISO 8601, UTC
};

// What a checkpoint writes besides the table.
struct Checkpoint {
  std::int64_t model_id = 0;
  std::int64_t run_id = 0;
  std::int64_t episodes = 0;      // the model's total after this checkpoint
  std::int64_t run_episodes = 0;  // episodes of this run so far
  std::string hyperparams;        // JSON
  std::string metrics;            // JSON array, one object per checkpoint of the run
  std::string status;             // running, finished, interrupted
};

class Store {
 public:
  // The Tabula schema version this build reads and writes (PRAGMA user_version).
  static constexpr int kSchemaVersion = 3;

  // kRead: the file must exist (play, eval, export). kWrite: created with the
  // schema if missing; a writable file is migrated to kSchemaVersion.
  static Result<std::unique_ptr<Store>> open(const std::string& path, sql::Database::Access access);

  const std::string& path() const { return db_->path(); }
  sql::Database& database() { return *db_; }

  Result<std::optional<ModelInfo>> find_model(std::string_view name);
  // The model, or an error naming the file and the missing model.
  Result<ModelInfo> require_model(std::string_view name);
  Result<std::vector<ModelInfo>> list_models();
  Result<ModelInfo> create_model(const std::string& name, const std::string& game,
                                 const std::string& game_params, const std::string& hyperparams);

  // A new model holding `table` (import); the model must not exist.
  Result<ModelInfo> import_model(const ModelInfo& info, QTable& table);

  // Reads a model's whole Q-table into `table` (cleared first).
  Result<sql::Unit> load_table(std::int64_t model_id, QTable& table);
  // The entries of one state (lazy reads for play), in ascending move order.
  Result<std::vector<QEntry>> load_state(std::int64_t model_id, std::string_view key);

  Result<std::int64_t> begin_run(std::int64_t model_id, std::int64_t episodes_start,
                                 std::uint64_t seed, int threads, const std::string& opponent);
  // One transaction: the table's dirty rows (upserted), the model's counters and
  // the run's progress. Clears the dirty rows once committed.
  Result<sql::Unit> save_checkpoint(const Checkpoint& checkpoint, QTable& table);

 private:
  explicit Store(std::unique_ptr<sql::Database> db) : db_(std::move(db)) {}
  Result<sql::Unit> check_schema(sql::Database::Access access);
  // save_checkpoint's writes, inside the caller's transaction.
  Result<sql::Unit> write_checkpoint(const Checkpoint& checkpoint, const QTable& table);
  std::unique_ptr<sql::Database> db_;
};

}  // namespace tabula
