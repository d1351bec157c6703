#include "store/models.h"

#include <algorithm>
#include <filesystem>

#include "engine/unix_time.h"
#include "store/database.h"

namespace tabula::store {
namespace {

constexpr const char* kModelColumns =
    "id, name, game, game_params, hyperparams, episodes, states, entries, created_at, updated_at";

ModelInfo read_model(const Statement& row) {
  ModelInfo info;
  info.id = row.column_int(0);
  info.name = row.column_text(1);
  info.game = row.column_text(2);
  info.game_params = row.column_text(3);
  info.hyperparams = row.column_text(4);
  info.episodes = row.column_int(5);
  info.states = row.column_int(6);
  info.entries = row.column_int(7);
  info.created_at = row.column_int(8);
  info.updated_at = row.column_int(9);
  return info;
}

}  // namespace

Result<std::optional<ModelInfo>> ModelRepository::find(std::string_view name) {
  auto statement =
      db_.prepare(std::string("SELECT ") + kModelColumns + " FROM models WHERE name = ?");
  if (!statement) return statement.failure();
  (*statement)->bind_text(1, name);
  auto row = (*statement)->step();
  if (!row) return row.failure();
  if (!*row) return std::optional<ModelInfo>();
  return std::optional<ModelInfo>(read_model(**statement));
}

Result<std::vector<ModelInfo>> ModelRepository::list() {
  auto statement =
      db_.prepare(std::string("SELECT ") + kModelColumns + " FROM models ORDER BY name");
  if (!statement) return statement.failure();
  return read_rows(**statement, read_model);
}

Result<ModelInfo> ModelRepository::create(const std::string& name, const std::string& game,
                                          const std::string& game_params,
                                          const std::string& hyperparams) {
  auto statement = db_.prepare(
      "INSERT INTO models (name, game, game_params, hyperparams, created_at, updated_at) "
      "VALUES (?, ?, ?, ?, ?, ?)");
  if (!statement) return statement.failure();
  const std::int64_t now = unix_seconds();
  (*statement)->bind_text(1, name);
  (*statement)->bind_text(2, game);
  (*statement)->bind_text(3, game_params);
  (*statement)->bind_text(4, hyperparams);
  (*statement)->bind(5, now);
  (*statement)->bind(6, now);
  if (auto ran = (*statement)->run(); !ran) return ran.failure();
  auto made = find(name);
  if (!made) return made.failure();
  if (!*made) return make_error(db_.where() + ": model '" + name + "' was not created");
  return **made;
}

Result<ModelInfo> ModelRepository::import_model(const ModelInfo& info, QTable& table) {
  auto transaction = Transaction::begin(db_);
  if (!transaction) return transaction.failure();
  auto found = find(info.name);
  if (!found) return found.failure();
  if (*found) {
    return make_error(db_.where() + ": a model named '" + info.name +
                      "' exists already (import under another --model name)");
  }
  auto made = create(info.name, info.game, info.game_params, info.hyperparams);
  if (!made) return made.failure();
  Checkpoint checkpoint;
  checkpoint.model_id = made->id;
  checkpoint.episodes = info.episodes;
  checkpoint.hyperparams = info.hyperparams;
  table.mark_all_dirty();
  if (auto saved = write_checkpoint(checkpoint, table); !saved) return saved.failure();
  if (auto committed = (*transaction)->commit(); !committed) return committed.failure();
  table.clear_dirty();
  auto imported = find(info.name);
  if (!imported) return imported.failure();
  return **imported;
}

Result<Unit> ModelRepository::load_table(std::int64_t model_id, QTable& table) {
  table.clear();
  auto counts = db_.prepare("SELECT states, entries FROM models WHERE id = ?");
  if (!counts) return counts.failure();
  (*counts)->bind(1, model_id);
  if (auto row = (*counts)->step(); row && *row) {
    table.reserve(static_cast<int>((*counts)->column_int(0)), (*counts)->column_int(1));
  }
  (*counts)->reset();
  // Rows come in key order: every state's moves together, ascending.
  auto statement = db_.prepare(
      "SELECT state, move, q, visits, state_hash FROM q_values WHERE model_id = ? "
      "ORDER BY state, move");
  if (!statement) return statement.failure();
  (*statement)->bind(1, model_id);
  std::string key;
  std::uint64_t hash = 0;
  std::vector<QEntry> entries;
  const auto flush = [&]() -> Result<Unit> {
    if (entries.empty()) return Unit{};
    if (table.find(key, hash) != QTable::kNotFound) {
      return make_error(db_.where() + ": model " + std::to_string(model_id) +
                        ": a state appears with two hashes (damaged table)");
    }
    table.insert_entries(key, hash, entries);
    entries.clear();
    return Unit{};
  };
  auto read = for_each_row(**statement, [&](const Statement& r) -> Result<Unit> {
    const std::string_view state = r.column_blob(0);
    const auto row_hash = static_cast<std::uint64_t>(r.column_int(4));
    if (entries.empty() || state != key) {
      if (auto flushed = flush(); !flushed) return flushed;
      key.assign(state);
      hash = row_hash;
    }
    entries.push_back({static_cast<Move>(r.column_int(1)), r.column_int(3), r.column_double(2)});
    return Unit{};
  });
  if (!read) return read;
  if (auto flushed = flush(); !flushed) return flushed;
  table.clear_dirty();
  return Unit{};
}

Result<std::vector<QEntry>> ModelRepository::load_state(std::int64_t model_id,
                                                        std::string_view key) {
  auto statement = db_.prepare(
      "SELECT move, q, visits FROM q_values WHERE model_id = ? AND state = ? ORDER BY move");
  if (!statement) return statement.failure();
  (*statement)->bind(1, model_id);
  (*statement)->bind_blob(2, key);
  return read_rows(**statement, [](const Statement& r) {
    return QEntry{static_cast<Move>(r.column_int(0)), r.column_int(2), r.column_double(1)};
  });
}

Result<std::int64_t> ModelRepository::begin_run(const RunStart& run) {
  auto statement = db_.prepare(
      "INSERT INTO training_runs (model_id, started_at, episodes_start, seed, threads, opponent, "
      "status) VALUES (?, ?, ?, ?, ?, ?, 'running') RETURNING id");
  if (!statement) return statement.failure();
  (*statement)->bind(1, run.model_id);
  (*statement)->bind(2, unix_seconds());
  (*statement)->bind(3, run.episodes_start);
  (*statement)->bind(4, static_cast<std::int64_t>(run.seed));
  (*statement)->bind(5, run.threads);
  (*statement)->bind_text(6, run.opponent);
  auto row = (*statement)->step();
  if (!row) return row.failure();
  const std::int64_t id = *row ? (*statement)->column_int(0) : 0;
  (*statement)->reset();
  return id;
}

Result<std::vector<TrainingRun>> ModelRepository::list_runs(std::int64_t model_id) {
  auto statement = db_.prepare(
      "SELECT id, started_at, ended_at, episodes_start, episodes, opponent, status, metrics "
      "FROM training_runs WHERE model_id = ? ORDER BY id");
  if (!statement) return statement.failure();
  (*statement)->bind(1, model_id);
  return read_rows(**statement, [](const Statement& r) {
    return TrainingRun{r.column_int(0),
                       r.column_int(1),
                       r.column_optional_int(2),
                       r.column_int(3),
                       r.column_int(4),
                       std::string(r.column_text(5)),
                       run_status_of(r.column_text(6)),
                       std::string(r.column_text(7))};
  });
}

Result<Unit> ModelRepository::save_checkpoint(const Checkpoint& checkpoint, QTable& table) {
  auto transaction = Transaction::begin(db_);
  if (!transaction) return transaction.failure();
  if (auto written = write_checkpoint(checkpoint, table); !written) return written;
  if (auto committed = (*transaction)->commit(); !committed) return committed;
  table.clear_dirty();
  return Unit{};
}

Result<Unit> ModelRepository::write_checkpoint(const Checkpoint& checkpoint, const QTable& table) {
  static const std::vector<BulkColumn> kColumns = {
      {"model_id", ColumnKind::kInt}, {"state", ColumnKind::kBlob},
      {"move", ColumnKind::kInt},     {"q", ColumnKind::kReal},
      {"visits", ColumnKind::kInt},   {"state_hash", ColumnKind::kInt}};
  // Rows are appended to a table and the model's `states` is the table's
  // size at the last checkpoint, so the dirty rows past it were made since:
  // never written, they are plain inserts (PostgreSQL copies them straight
  // into the table), and only the rows before it may be there to update.
  auto stored = db_.prepare("SELECT states FROM models WHERE id = ?");
  if (!stored) return stored.failure();
  (*stored)->bind(1, checkpoint.model_id);
  auto found = (*stored)->step();
  if (!found) return found.failure();
  const std::int64_t stored_states = *found ? (*stored)->column_int(0) : 0;
  (*stored)->reset();
  std::vector<int> changed, added;
  for (int r : table.dirty_rows()) (r < stored_states ? changed : added).push_back(r);
  for (const bool upsert : {true, false}) {
    std::vector<int>& dirty = upsert ? changed : added;
    if (dirty.empty()) continue;
    auto bulk = db_.bulk({"q_values", kColumns, 3,
                          upsert ? BulkSpec::OnConflict::kUpdate : BulkSpec::OnConflict::kFail});
    if (!bulk) return bulk.failure();
    BulkWriter& rows = **bulk;
    // In key order, so the B-tree fills page after page.
    std::sort(dirty.begin(), dirty.end(),
              [&](int a, int b) { return table.key_of(a) < table.key_of(b); });
    for (int r : dirty) {
      const std::string_view key = table.key_of(r);
      for (const QEntry& e : table.row(r)) {
        rows.add(checkpoint.model_id);
        rows.add_blob(key);
        rows.add(static_cast<std::int64_t>(e.move));
        rows.add(e.q);
        rows.add(e.visits);
        rows.add(static_cast<std::int64_t>(table.hash_of(r)));
        if (auto ended = rows.end_row(); !ended) return ended;
      }
    }
    if (auto finished = rows.finish(); !finished) return finished;
  }
  return update_progress(checkpoint, checkpoint.episodes, table.num_rows(), table.num_entries());
}

Result<Unit> ModelRepository::update_progress(const Checkpoint& progress, std::int64_t episodes,
                                              std::int64_t states, std::int64_t entries) {
  const std::int64_t now = unix_seconds();
  auto model = db_.prepare(
      "UPDATE models SET episodes = ?, states = ?, entries = ?, "
      "hyperparams = coalesce(nullif(?, ''), hyperparams), updated_at = ? WHERE id = ?");
  if (!model) return model.failure();
  (*model)->bind(1, episodes);
  (*model)->bind(2, states);
  (*model)->bind(3, entries);
  (*model)->bind_text(4, progress.hyperparams);
  (*model)->bind(5, now);
  (*model)->bind(6, progress.model_id);
  if (auto ran = (*model)->run(); !ran) return ran;
  if (progress.run_id == 0) return Unit{};
  auto run = db_.prepare(
      "UPDATE training_runs SET episodes = ?, metrics = ?, status = ?, ended_at = ? WHERE id = ?");
  if (!run) return run.failure();
  (*run)->bind(1, progress.run_episodes);
  (*run)->bind_text(2, progress.metrics.empty() ? "[]" : progress.metrics);
  (*run)->bind_text(3, run_status_name(progress.status));
  (*run)->bind(4, now);
  (*run)->bind(5, progress.run_id);
  return (*run)->run();
}

Result<Unit> ModelRepository::save_value_checkpoint(const Checkpoint& progress,
                                                    const ValueCheckpoint& checkpoint,
                                                    std::int64_t num_weights) {
  auto transaction = Transaction::begin(db_);
  if (!transaction) return transaction.failure();
  if (auto written = write_value_checkpoint(progress, checkpoint, num_weights); !written) {
    return written;
  }
  return (*transaction)->commit();
}

Result<Unit> ModelRepository::write_value_checkpoint(const Checkpoint& progress,
                                                     const ValueCheckpoint& checkpoint,
                                                     std::int64_t num_weights) {
  auto insert = db_.prepare(
      "INSERT INTO value_checkpoints (model_id, games, seconds, weights, evaluation, created_at) "
      "VALUES (?, ?, ?, ?, ?, ?) ON CONFLICT (model_id, games) DO UPDATE SET "
      "seconds = excluded.seconds, weights = excluded.weights, evaluation = excluded.evaluation, "
      "created_at = excluded.created_at");
  if (!insert) return insert.failure();
  (*insert)->bind(1, progress.model_id);
  (*insert)->bind(2, checkpoint.games);
  (*insert)->bind(3, checkpoint.seconds);
  (*insert)->bind_blob(4, checkpoint.weights);
  (*insert)->bind_text(5, checkpoint.evaluation);
  (*insert)->bind(6, unix_seconds());
  if (auto ran = (*insert)->run(); !ran) return ran;
  return update_progress(progress, checkpoint.games, 0, num_weights);
}

Result<std::optional<ValueCheckpoint>> ModelRepository::load_value_checkpoint(
    std::int64_t model_id, std::optional<std::int64_t> games) {
  auto statement =
      db_.prepare(games ? "SELECT games, seconds, evaluation, weights, created_at FROM "
                          "value_checkpoints WHERE model_id = ? AND games = ?"
                        : "SELECT games, seconds, evaluation, weights, created_at FROM "
                          "value_checkpoints WHERE model_id = ? ORDER BY games DESC "
                          "LIMIT 1");
  if (!statement) return statement.failure();
  (*statement)->bind(1, model_id);
  if (games) (*statement)->bind(2, *games);
  auto row = (*statement)->step();
  if (!row) return row.failure();
  if (!*row) return std::optional<ValueCheckpoint>();
  const Statement& s = **statement;
  return std::optional<ValueCheckpoint>(
      ValueCheckpoint{s.column_int(0), s.column_double(1), std::string(s.column_text(2)),
                      std::string(s.column_blob(3)), s.column_int(4)});
}

Result<std::vector<ValueCheckpoint>> ModelRepository::list_value_checkpoints(
    std::int64_t model_id) {
  auto statement = db_.prepare(
      "SELECT games, seconds, evaluation, created_at FROM value_checkpoints WHERE model_id = ? "
      "ORDER BY games");
  if (!statement) return statement.failure();
  (*statement)->bind(1, model_id);
  return read_rows(**statement, [](const Statement& r) {
    return ValueCheckpoint{
        r.column_int(0), r.column_double(1), std::string(r.column_text(2)), {}, r.column_int(3)};
  });
}

Result<Unit> ModelRepository::set_checkpoint_evaluation(std::int64_t model_id, std::int64_t games,
                                                        const std::string& evaluation) {
  auto statement =
      db_.prepare("UPDATE value_checkpoints SET evaluation = ? WHERE model_id = ? AND games = ?");
  if (!statement) return statement.failure();
  (*statement)->bind_text(1, evaluation);
  (*statement)->bind(2, model_id);
  (*statement)->bind(3, games);
  return (*statement)->run();
}

Result<Unit> ModelRepository::save_value_book(std::int64_t model_id, std::int64_t games,
                                              const std::string& book, std::int64_t positions) {
  auto statement = db_.prepare(
      "INSERT INTO value_books (model_id, games, positions, book, created_at) "
      "VALUES (?, ?, ?, ?, ?) ON CONFLICT (model_id, games) DO UPDATE SET "
      "positions = excluded.positions, book = excluded.book, created_at = excluded.created_at");
  if (!statement) return statement.failure();
  (*statement)->bind(1, model_id);
  (*statement)->bind(2, games);
  (*statement)->bind(3, positions);
  (*statement)->bind_blob(4, book);
  (*statement)->bind(5, unix_seconds());
  return (*statement)->run();
}

Result<std::optional<std::string>> ModelRepository::load_value_book(std::int64_t model_id,
                                                                    std::int64_t games) {
  auto statement = db_.prepare("SELECT book FROM value_books WHERE model_id = ? AND games = ?");
  if (!statement) return statement.failure();
  (*statement)->bind(1, model_id);
  (*statement)->bind(2, games);
  auto row = (*statement)->step();
  if (!row) return row.failure();
  if (!*row) return std::optional<std::string>();
  return std::optional<std::string>(std::string((*statement)->column_blob(0)));
}

// ---------------------------------------------------------------------------

Result<std::shared_ptr<ModelLibrary>> ModelLibrary::open(const std::string& url) {
  auto connection = open_database(url, Access::kRead);
  if (!connection) return connection.failure();
  const std::string where = (*connection)->where();
  return std::shared_ptr<ModelLibrary>(new ModelLibrary(std::move(connection).value(), url, where));
}

std::shared_ptr<ModelLibrary> ModelLibrary::at(const std::string& url) {
  auto parsed = parse_database_url(url);
  const std::string where = !parsed                               ? url
                            : parsed->backend == Backend::kSqlite ? parsed->path
                                                                  : parsed->text;
  return std::shared_ptr<ModelLibrary>(new ModelLibrary(nullptr, url, where));
}

template <class T>
Result<T> ModelLibrary::with_connection(const std::function<Result<T>(Connection&)>& read) const {
  std::lock_guard lock(mutex_);
  if (!connection_) {
    auto opened = open_database(url_, Access::kRead);
    if (!opened) return opened.failure();
    connection_ = std::move(opened).value();
  }
  auto result = read(*connection_);
  if (result || fault_of(result) != Fault::kConnectionLost) return result;
  if (auto again = connection_->reconnect(); !again) return result;
  return read(*connection_);
}

template <class T>
Result<T> ModelLibrary::with_repository(
    const std::function<Result<T>(ModelRepository&)>& read) const {
  return with_connection<T>([&](Connection& connection) {
    ModelRepository models(connection);
    return read(models);
  });
}

Result<std::vector<LiveTraining>> ModelLibrary::live_trainings(std::int64_t within_ms) const {
  return with_connection<std::vector<LiveTraining>>(
      [&](Connection& connection) { return TrainingLiveRepository(connection).recent(within_ms); });
}

Result<std::optional<ModelInfo>> ModelLibrary::find_model(std::string_view name) const {
  return with_repository<std::optional<ModelInfo>>(
      [&](ModelRepository& models) { return models.find(name); });
}

Result<Unit> ModelLibrary::load_table(std::int64_t model_id, QTable& table) const {
  return with_repository<Unit>(
      [&](ModelRepository& models) { return models.load_table(model_id, table); });
}

Result<std::optional<ValueCheckpoint>> ModelLibrary::load_value_checkpoint(
    std::int64_t model_id, std::optional<std::int64_t> games) const {
  return with_repository<std::optional<ValueCheckpoint>>(
      [&](ModelRepository& models) { return models.load_value_checkpoint(model_id, games); });
}

Result<std::vector<ModelInfo>> ModelLibrary::list_models() const {
  return with_repository<std::vector<ModelInfo>>(
      [&](ModelRepository& models) { return models.list(); });
}

Result<std::vector<TrainingRun>> ModelLibrary::list_runs(std::int64_t model_id) const {
  return with_repository<std::vector<TrainingRun>>(
      [&](ModelRepository& models) { return models.list_runs(model_id); });
}

Result<std::vector<ValueCheckpoint>> ModelLibrary::list_value_checkpoints(
    std::int64_t model_id) const {
  return with_repository<std::vector<ValueCheckpoint>>(
      [&](ModelRepository& models) { return models.list_value_checkpoints(model_id); });
}

Result<std::optional<std::string>> ModelLibrary::load_value_book(std::int64_t model_id,
                                                                 std::int64_t games) const {
  return with_repository<std::optional<std::string>>(
      [&](ModelRepository& models) { return models.load_value_book(model_id, games); });
}

// ---------------------------------------------------------------------------

Result<std::unique_ptr<TrainingStore>> TrainingStore::open(const std::string& url) {
  auto connection = open_database(url, Access::kWrite);
  if (!connection) return connection.failure();
  auto library = ModelLibrary::open(url);
  if (!library) return library.failure();
  return std::unique_ptr<TrainingStore>(
      new TrainingStore(std::move(connection).value(), std::move(library).value()));
}

std::shared_ptr<const ModelSource> TrainingStore::models() const {
  return library_;
}

Result<ModelInfo> TrainingStore::create_model(const std::string& name, const std::string& game,
                                              const std::string& game_params,
                                              const std::string& hyperparams) {
  return models_.create(name, game, game_params, hyperparams);
}

Result<std::int64_t> TrainingStore::begin_run(const RunStart& run) {
  return models_.begin_run(run);
}

Result<Unit> TrainingStore::save_checkpoint(const Checkpoint& checkpoint, QTable& table) {
  return models_.save_checkpoint(checkpoint, table);
}

Result<Unit> TrainingStore::save_value_checkpoint(const Checkpoint& progress,
                                                  const ValueCheckpoint& checkpoint,
                                                  std::int64_t num_weights) {
  return models_.save_value_checkpoint(progress, checkpoint, num_weights);
}

Result<Unit> TrainingStore::set_checkpoint_evaluation(std::int64_t model_id, std::int64_t games,
                                                      const std::string& evaluation) {
  return models_.set_checkpoint_evaluation(model_id, games, evaluation);
}

Result<Unit> TrainingStore::save_value_book(std::int64_t model_id, std::int64_t games,
                                            const std::string& book, std::int64_t positions) {
  return models_.save_value_book(model_id, games, book, positions);
}

Result<bool> model_exists(const std::string& url, const std::string& name, Access access) {
  auto parsed = parse_database_url(url);
  if (!parsed) return parsed.failure();
  std::error_code ec;
  if (parsed->backend == Backend::kSqlite && !std::filesystem::exists(parsed->path, ec)) {
    return false;
  }
  if (access == Access::kRead) {
    auto plain = connect(*parsed, Access::kRead);
    if (!plain) return plain.failure();
    auto version = (*plain)->schema_version();
    if (!version) return version.failure();
    if (*version == 0) return false;  // nothing in it yet
  }
  auto connection = open_database(*parsed, access);
  if (!connection) return connection.failure();
  auto found = ModelRepository(**connection).find(name);
  if (!found) return found.failure();
  return found->has_value();
}

}  // namespace tabula::store
