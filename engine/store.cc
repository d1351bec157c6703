#include "engine/store.h"

#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>

#include "engine/schema_sql.h"  // generated from data/schema.sql

namespace tabula {

namespace sql {
namespace {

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

}  // namespace

Result<std::unique_ptr<Database>> Database::open(const std::string& path, Access access) {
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
  return std::unique_ptr<Database>(new Database(db, path));
}

Database::~Database() {
  sqlite3_close(db_);
}

Result<Unit> Database::exec(std::string_view sql) {
  const std::string text(sql);
  if (sqlite3_exec(db_, text.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) {
    return error("'" + text.substr(0, 60) + "'");
  }
  return Unit{};
}

Error Database::error(std::string_view what) const {
  const int code = sqlite3_errcode(db_) & 0xFF;
  std::string why = sqlite3_errmsg(db_);
  // A damaged file is the same problem whatever statement met it.
  if (code == SQLITE_NOTADB) {
    return make_error(path_ + ": not a SQLite database (corrupt, or another kind of file)");
  }
  if (code == SQLITE_CORRUPT) return make_error(path_ + ": database file is corrupt (" + why + ")");
  if (code == SQLITE_READONLY) why = "file is read-only (" + why + ")";
  // A failed write: SQLite says "database or disk is full" or a bare "disk I/O
  // error" (a write past `ulimit -f`, EFBIG), and its errno is often gone by
  // now; so look at the disk and the limit and say which one it was.
  if (code == SQLITE_FULL || code == SQLITE_IOERR) why += write_failure_cause(path_);
  return make_error(path_ + ": " + std::string(what) + ": " + why);
}

Result<std::unique_ptr<Statement>> Statement::prepare(Database& db, std::string_view sql) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v3(db.handle(), sql.data(), static_cast<int>(sql.size()),
                         SQLITE_PREPARE_PERSISTENT, &stmt, nullptr) != SQLITE_OK) {
    return db.error("preparing '" + std::string(sql.substr(0, 60)) + "'");
  }
  return std::unique_ptr<Statement>(new Statement(db, stmt));
}

Statement::~Statement() {
  sqlite3_finalize(stmt_);
}

void Statement::bind(int index, std::int64_t value) {
  sqlite3_bind_int64(stmt_, index, value);
}
void Statement::bind(int index, double value) {
  sqlite3_bind_double(stmt_, index, value);
}
void Statement::bind_text(int index, std::string_view text) {
  sqlite3_bind_text(stmt_, index, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT);
}
void Statement::bind_null(int index) {
  sqlite3_bind_null(stmt_, index);
}
void Statement::bind_blob(int index, std::string_view bytes, Lifetime lifetime) {
  // A zero-length blob must not bind as NULL: pass a non-null pointer.
  static const char kEmpty = 0;
  sqlite3_bind_blob(stmt_, index, bytes.empty() ? &kEmpty : bytes.data(),
                    static_cast<int>(bytes.size()),
                    lifetime == Lifetime::kStatic ? SQLITE_STATIC : SQLITE_TRANSIENT);
}

Result<bool> Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  const std::string sql = sqlite3_sql(stmt_);
  sqlite3_reset(stmt_);
  return db_.error("'" + sql.substr(0, 60) + "'");
}

Result<Unit> Statement::run() {
  auto stepped = step();
  sqlite3_reset(stmt_);
  if (!stepped) return make_error(stepped.error());
  return Unit{};
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

std::int64_t Statement::column_int(int column) const {
  return sqlite3_column_int64(stmt_, column);
}
bool Statement::column_is_null(int column) const {
  return sqlite3_column_type(stmt_, column) == SQLITE_NULL;
}
double Statement::column_double(int column) const {
  return sqlite3_column_double(stmt_, column);
}
std::string_view Statement::column_text(int column) const {
  const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
  return text ? std::string_view(text, sqlite3_column_bytes(stmt_, column)) : std::string_view();
}
std::string_view Statement::column_blob(int column) const {
  const auto* bytes = static_cast<const char*>(sqlite3_column_blob(stmt_, column));
  return bytes ? std::string_view(bytes, sqlite3_column_bytes(stmt_, column)) : std::string_view();
}

Result<std::unique_ptr<Transaction>> Transaction::begin(Database& db) {
  auto begun = db.exec("BEGIN IMMEDIATE");
  if (!begun) return make_error(begun.error());
  return std::unique_ptr<Transaction>(new Transaction(db));
}

Transaction::~Transaction() {
  if (!done_) sqlite3_exec(db_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

Result<Unit> Transaction::commit() {
  auto committed = db_.exec("COMMIT");
  if (committed) done_ = true;
  return committed;
}

}  // namespace sql

namespace {

using Access = sql::Database::Access;
using sql::Unit;
constexpr std::int64_t kApplicationId = 0x5441424C;  // "TABL": marks a Tabula file

// Migrations[v] takes a file from schema version v to v + 1. Version 0 is an
// empty file. A new version appends its step here and changes data/schema.sql.
// Version 1 to 2 adds value_checkpoints (the same statement as in schema.sql).
constexpr const char* kAddValueCheckpoints = R"sql(
CREATE TABLE IF NOT EXISTS value_checkpoints (
  model_id INTEGER NOT NULL REFERENCES models(id) ON DELETE CASCADE,
  games INTEGER NOT NULL,
  seconds REAL NOT NULL,
  weights BLOB NOT NULL,
  evaluation TEXT NOT NULL DEFAULT '{}',
  created_at TEXT NOT NULL,
  PRIMARY KEY (model_id, games)
) WITHOUT ROWID;)sql";
// Version 2 to 3 adds value_books.
constexpr const char* kAddValueBooks = R"sql(
CREATE TABLE IF NOT EXISTS value_books (
  model_id INTEGER NOT NULL REFERENCES models(id) ON DELETE CASCADE,
  games INTEGER NOT NULL,
  positions INTEGER NOT NULL,
  book BLOB NOT NULL,
  created_at TEXT NOT NULL,
  PRIMARY KEY (model_id, games)
) WITHOUT ROWID;)sql";
const std::array<const char*, Store::kSchemaVersion> kMigrations = {
    kSchemaSql, kAddValueCheckpoints, kAddValueBooks};

Result<std::int64_t> query_int(sql::Database& db, const char* query) {
  auto statement = sql::Statement::prepare(db, query);
  if (!statement) return make_error(statement.error());
  auto row = (*statement)->step();
  if (!row) return make_error(row.error());
  return *row ? (*statement)->column_int(0) : 0;
}

constexpr const char* kModelColumns =
    "id, name, game, game_params, hyperparams, episodes, states, entries, created_at, updated_at";

ModelInfo read_model(const sql::Statement& row) {
  ModelInfo info;
  info.id = row.column_int(0);
  info.name = row.column_text(1);
  info.game = row.column_text(2);
  info.game_params = row.column_text(3);
  info.hyperparams = row.column_text(4);
  info.episodes = row.column_int(5);
  info.states = row.column_int(6);
  info.entries = row.column_int(7);
  info.created_at = row.column_text(8);
  info.updated_at = row.column_text(9);
  return info;
}

}  // namespace

Result<std::unique_ptr<Store>> Store::open(const std::string& path, Access access) {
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
    if (fs::is_directory(path, ec))
      return make_error(path + ": is a directory, not a database file");
    // No write permission bit counts as read-only even for root, who may write
    // anyway: the user marked the file as not to be changed.
    const auto perms = fs::status(path, ec).permissions();
    const bool no_write_bit =
        (perms & (fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write)) ==
        fs::perms::none;
    if (access == Access::kWrite && (no_write_bit || ::access(path.c_str(), W_OK) != 0)) {
      return make_error(path + ": file is read-only (training needs to write it)");
    }
  }
  auto db = sql::Database::open(path, access);
  if (!db) return make_error(db.error());
  std::unique_ptr<Store> store(new Store(std::move(db).value()));
  if (auto checked = store->check_schema(access); !checked) return make_error(checked.error());
  return store;
}

Result<Unit> Store::check_schema(Access access) {
  sql::Database& db = *db_;
  // The first read fails on a file that is not SQLite; nothing has been written.
  auto tables = query_int(db, "SELECT count(*) FROM sqlite_master");
  if (!tables) return make_error(tables.error());
  auto version = query_int(db, "PRAGMA user_version");
  auto app = query_int(db, "PRAGMA application_id");
  if (!version || !app) return make_error(!version ? version.error() : app.error());
  if (*tables > 0 && *app != kApplicationId) {
    return make_error(path() + ": not a Tabula database (a SQLite file with other tables)");
  }
  if (*version > kSchemaVersion) {
    return make_error(path() + ": schema version " + std::to_string(*version) +
                      " is newer than this tabula supports (" + std::to_string(kSchemaVersion) +
                      ")");
  }
  if (*version < kSchemaVersion) {
    if (access == Access::kRead) {
      return make_error(path() + (*tables == 0 ? ": empty database (no Tabula models)"
                                               : ": schema version " + std::to_string(*version) +
                                                     " needs migrating: run `tabula train` on it"));
    }
    auto transaction = sql::Transaction::begin(db);
    if (!transaction) return make_error(transaction.error());
    for (auto v = *version; v < kSchemaVersion; ++v) {
      if (auto migrated = db.exec(kMigrations[v]); !migrated) return make_error(migrated.error());
    }
    const std::string stamp = "PRAGMA user_version = " + std::to_string(kSchemaVersion) +
                              "; PRAGMA application_id = " + std::to_string(kApplicationId);
    if (auto stamped = db.exec(stamp); !stamped) return make_error(stamped.error());
    if (auto committed = (*transaction)->commit(); !committed) return make_error(committed.error());
  }
  for (const char* table :
       {"models", "q_values", "training_runs", "value_checkpoints", "value_books"}) {
    auto statement =
        sql::Statement::prepare(db, "SELECT count(*) FROM sqlite_master WHERE name = ?");
    if (!statement) return make_error(statement.error());
    (*statement)->bind_text(1, table);
    auto row = (*statement)->step();
    if (!row) return make_error(row.error());
    if ((*statement)->column_int(0) == 0) {
      return make_error(path() + ": wrong schema: table '" + table + "' is missing");
    }
  }
  if (access == Access::kWrite) {
    if (auto wal = db.exec("PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL; "
                           "PRAGMA foreign_keys = ON");
        !wal) {
      return make_error(wal.error());
    }
  }
  return Unit{};
}

Result<std::optional<ModelInfo>> Store::find_model(std::string_view name) {
  auto statement = sql::Statement::prepare(
      *db_, std::string("SELECT ") + kModelColumns + " FROM models WHERE name = ?");
  if (!statement) return make_error(statement.error());
  (*statement)->bind_text(1, name);
  auto row = (*statement)->step();
  if (!row) return make_error(row.error());
  if (!*row) return std::optional<ModelInfo>();
  return std::optional<ModelInfo>(read_model(**statement));
}

Result<ModelInfo> Store::require_model(std::string_view name) {
  auto found = find_model(name);
  if (!found) return make_error(found.error());
  if (!*found) {
    return make_error(path() + ": no model named '" + std::string(name) + "' (see tabula models)");
  }
  return **found;
}

Result<ModelInfo> Store::import_model(const ModelInfo& info, QTable& table) {
  auto transaction = sql::Transaction::begin(*db_);
  if (!transaction) return make_error(transaction.error());
  auto found = find_model(info.name);
  if (!found) return make_error(found.error());
  if (*found) {
    return make_error(path() + ": a model named '" + info.name +
                      "' exists already (import under another --model name)");
  }
  auto made = create_model(info.name, info.game, info.game_params, info.hyperparams);
  if (!made) return make_error(made.error());
  Checkpoint checkpoint;
  checkpoint.model_id = made->id;
  checkpoint.episodes = info.episodes;
  checkpoint.hyperparams = info.hyperparams;
  table.mark_all_dirty();
  if (auto saved = write_checkpoint(checkpoint, table); !saved) return make_error(saved.error());
  if (auto committed = (*transaction)->commit(); !committed) return make_error(committed.error());
  table.clear_dirty();
  return require_model(info.name);
}

Result<std::vector<ModelInfo>> Store::list_models() {
  auto statement = sql::Statement::prepare(
      *db_, std::string("SELECT ") + kModelColumns + " FROM models ORDER BY name");
  if (!statement) return make_error(statement.error());
  std::vector<ModelInfo> models;
  for (;;) {
    auto row = (*statement)->step();
    if (!row) return make_error(row.error());
    if (!*row) break;
    models.push_back(read_model(**statement));
  }
  return models;
}

Result<ModelInfo> Store::create_model(const std::string& name, const std::string& game,
                                      const std::string& game_params,
                                      const std::string& hyperparams) {
  auto statement = sql::Statement::prepare(
      *db_,
      "INSERT INTO models (name, game, game_params, hyperparams, created_at, updated_at) "
      "VALUES (?, ?, ?, ?, strftime('%Y-%m-%dT%H:%M:%SZ', 'now'), "
      "strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))");
  if (!statement) return make_error(statement.error());
  (*statement)->bind_text(1, name);
  (*statement)->bind_text(2, game);
  (*statement)->bind_text(3, game_params);
  (*statement)->bind_text(4, hyperparams);
  if (auto ran = (*statement)->run(); !ran) return make_error(ran.error());
  auto made = find_model(name);
  if (!made) return make_error(made.error());
  return **made;
}

Result<Unit> Store::load_table(std::int64_t model_id, QTable& table) {
  table.clear();
  auto counts = sql::Statement::prepare(*db_, "SELECT states, entries FROM models WHERE id = ?");
  if (!counts) return make_error(counts.error());
  (*counts)->bind(1, model_id);
  if (auto row = (*counts)->step(); row && *row) {
    table.reserve(static_cast<int>((*counts)->column_int(0)), (*counts)->column_int(1));
  }
  // Rows come in primary-key order: every state's moves together, ascending.
  auto statement = sql::Statement::prepare(
      *db_, "SELECT state, move, q, visits, state_hash FROM q_values WHERE model_id = ?");
  if (!statement) return make_error(statement.error());
  (*statement)->bind(1, model_id);
  std::string key;
  std::uint64_t hash = 0;
  std::vector<QEntry> entries;
  const auto flush = [&]() -> Result<Unit> {
    if (entries.empty()) return Unit{};
    if (table.find(key, hash) != QTable::kNotFound) {
      return make_error(path() + ": model " + std::to_string(model_id) +
                        ": a state appears with two hashes (damaged table)");
    }
    table.insert_entries(key, hash, entries);
    entries.clear();
    return Unit{};
  };
  for (;;) {
    auto row = (*statement)->step();
    if (!row) return make_error(row.error());
    if (!*row) break;
    const std::string_view state = (*statement)->column_blob(0);
    const auto row_hash = static_cast<std::uint64_t>((*statement)->column_int(4));
    if (entries.empty() || state != key) {
      if (auto flushed = flush(); !flushed) return flushed;
      key.assign(state);
      hash = row_hash;
    }
    entries.push_back({static_cast<Move>((*statement)->column_int(1)), (*statement)->column_int(3),
                       (*statement)->column_double(2)});
  }
  if (auto flushed = flush(); !flushed) return flushed;
  table.clear_dirty();
  return Unit{};
}

Result<std::vector<QEntry>> Store::load_state(std::int64_t model_id, std::string_view key) {
  auto statement = sql::Statement::prepare(
      *db_, "SELECT move, q, visits FROM q_values WHERE model_id = ? AND state = ?");
  if (!statement) return make_error(statement.error());
  (*statement)->bind(1, model_id);
  (*statement)->bind_blob(2, key);
  std::vector<QEntry> entries;
  for (;;) {
    auto row = (*statement)->step();
    if (!row) return make_error(row.error());
    if (!*row) break;
    entries.push_back({static_cast<Move>((*statement)->column_int(0)), (*statement)->column_int(2),
                       (*statement)->column_double(1)});
  }
  return entries;
}

Result<std::int64_t> Store::begin_run(std::int64_t model_id, std::int64_t episodes_start,
                                      std::uint64_t seed, int threads,
                                      const std::string& opponent) {
  auto statement = sql::Statement::prepare(
      *db_,
      "INSERT INTO training_runs (model_id, started_at, episodes_start, seed, threads, opponent, "
      "status) VALUES (?, strftime('%Y-%m-%dT%H:%M:%SZ', 'now'), ?, ?, ?, ?, 'running')");
  if (!statement) return make_error(statement.error());
  (*statement)->bind(1, model_id);
  (*statement)->bind(2, episodes_start);
  (*statement)->bind(3, static_cast<std::int64_t>(seed));
  (*statement)->bind(4, static_cast<std::int64_t>(threads));
  (*statement)->bind_text(5, opponent);
  if (auto ran = (*statement)->run(); !ran) return make_error(ran.error());
  return static_cast<std::int64_t>(sqlite3_last_insert_rowid(db_->handle()));
}

Result<Unit> Store::save_checkpoint(const Checkpoint& checkpoint, QTable& table) {
  auto transaction = sql::Transaction::begin(*db_);
  if (!transaction) return make_error(transaction.error());
  if (auto written = write_checkpoint(checkpoint, table); !written) return written;
  if (auto committed = (*transaction)->commit(); !committed) return make_error(committed.error());
  table.clear_dirty();
  return Unit{};
}

Result<Unit> Store::write_checkpoint(const Checkpoint& checkpoint, const QTable& table) {
  auto upsert = sql::Statement::prepare(
      *db_,
      "INSERT INTO q_values (model_id, state, move, q, visits, state_hash) VALUES (?, ?, ?, ?, ?, "
      "?) "
      "ON CONFLICT (model_id, state, move) DO UPDATE SET q = excluded.q, visits = excluded.visits");
  if (!upsert) return make_error(upsert.error());
  sql::Statement& insert = **upsert;
  // In key order, so the B-tree fills page after page.
  std::vector<int> rows = table.dirty_rows();
  std::sort(rows.begin(), rows.end(),
            [&](int a, int b) { return table.key_of(a) < table.key_of(b); });
  for (int r : rows) {
    const std::string_view key = table.key_of(r);
    for (const QEntry& e : table.row(r)) {
      insert.bind(1, checkpoint.model_id);
      insert.bind_blob(2, key, sql::Statement::Lifetime::kStatic);
      insert.bind(3, static_cast<std::int64_t>(e.move));
      insert.bind(4, e.q);
      insert.bind(5, e.visits);
      insert.bind(6, static_cast<std::int64_t>(table.hash_of(r)));
      if (auto ran = insert.run(); !ran) return make_error(ran.error());
    }
  }
  auto model =
      sql::Statement::prepare(*db_,
                              "UPDATE models SET episodes = ?, states = ?, entries = ?, "
                              "hyperparams = coalesce(nullif(?, ''), hyperparams), "
                              "updated_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') WHERE id = ?");
  if (!model) return make_error(model.error());
  (*model)->bind(1, checkpoint.episodes);
  (*model)->bind(2, static_cast<std::int64_t>(table.num_rows()));
  (*model)->bind(3, table.num_entries());
  (*model)->bind_text(4, checkpoint.hyperparams);
  (*model)->bind(5, checkpoint.model_id);
  if (auto ran = (*model)->run(); !ran) return make_error(ran.error());
  if (checkpoint.run_id != 0) {
    auto run =
        sql::Statement::prepare(*db_,
                                "UPDATE training_runs SET episodes = ?, metrics = ?, status = ?, "
                                "ended_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') WHERE id = ?");
    if (!run) return make_error(run.error());
    (*run)->bind(1, checkpoint.run_episodes);
    (*run)->bind_text(2, checkpoint.metrics);
    (*run)->bind_text(3, checkpoint.status);
    (*run)->bind(4, checkpoint.run_id);
    if (auto ran = (*run)->run(); !ran) return make_error(ran.error());
  }
  return Unit{};
}

}  // namespace tabula
