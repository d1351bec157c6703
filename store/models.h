// The learner's tables: models, q_values, training_runs, value_checkpoints,
// value_books.
//  - ModelRepository: their SQL, on a connection the caller owns.
//  - TrainingStore: engine's CheckpointSink on a database opened for writing
//    (`tabula train`, `tabula import`, the server's first start).
//  - ModelLibrary: engine's ModelSource on a database opened for reading,
//    safe to share between threads (the server's AI, agents, /api/models).
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "engine/model_source.h"
#include "store/backend.h"
#include "store/training_live.h"

namespace tabula::store {

// A row of training_runs.
struct TrainingRun {
  std::int64_t id = 0;
  std::int64_t started_at = 0;
  std::optional<std::int64_t> ended_at;  // the last checkpoint
  std::int64_t episodes_start = 0, episodes = 0;
  std::string opponent;
  RunStatus status = RunStatus::kRunning;
  std::string metrics = "[]";  // JSON array, one object per checkpoint
};

class ModelRepository {
 public:
  explicit ModelRepository(Connection& connection) : db_(connection) {}

  Result<std::optional<ModelInfo>> find(std::string_view name);
  Result<std::vector<ModelInfo>> list();
  Result<ModelInfo> create(const std::string& name, const std::string& game,
                           const std::string& game_params, const std::string& hyperparams);
  // A new model holding `table` (import); the model must not exist.
  Result<ModelInfo> import_model(const ModelInfo& info, QTable& table);

  Result<Unit> load_table(std::int64_t model_id, QTable& table);
  // The entries of one state (a lazy read, for comparison in bench/), by move.
  Result<std::vector<QEntry>> load_state(std::int64_t model_id, std::string_view key);

  Result<std::int64_t> begin_run(const RunStart& run);
  Result<std::vector<TrainingRun>> list_runs(std::int64_t model_id);
  // One transaction each (see CheckpointSink).
  Result<Unit> save_checkpoint(const Checkpoint& checkpoint, QTable& table);
  Result<Unit> save_value_checkpoint(const Checkpoint& progress, const ValueCheckpoint& checkpoint,
                                     std::int64_t num_weights);
  // save_value_checkpoint's writes, inside the caller's transaction (a
  // distributed learner's version, store/distributed_training.h).
  Result<Unit> write_value_checkpoint(const Checkpoint& progress, const ValueCheckpoint& checkpoint,
                                      std::int64_t num_weights);
  // The model's counters and the run's progress, inside the caller's
  // transaction (what a checkpoint writes besides its weights).
  Result<Unit> update_progress(const Checkpoint& progress, std::int64_t episodes,
                               std::int64_t states, std::int64_t entries);
  Result<std::optional<ValueCheckpoint>> load_value_checkpoint(std::int64_t model_id,
                                                               std::optional<std::int64_t> games);
  // Oldest first, without the weights.
  Result<std::vector<ValueCheckpoint>> list_value_checkpoints(std::int64_t model_id);
  Result<Unit> set_checkpoint_evaluation(std::int64_t model_id, std::int64_t games,
                                         const std::string& evaluation);
  // value_books: one opening book per checkpoint (replaced when saved again).
  Result<Unit> save_value_book(std::int64_t model_id, std::int64_t games, const std::string& book,
                               std::int64_t positions);
  Result<std::optional<std::string>> load_value_book(std::int64_t model_id, std::int64_t games);

 private:
  // save_checkpoint's writes, inside the caller's transaction.
  Result<Unit> write_checkpoint(const Checkpoint& checkpoint, const QTable& table);
  Connection& db_;
};

class ModelLibrary final : public ModelSource {
 public:
  // Opens `url` for reading now, so that a missing or damaged database is an
  // error at once; a lost PostgreSQL connection is made again on the next call.
  static Result<std::shared_ptr<ModelLibrary>> open(const std::string& url);
  // The same, opened on first use: its errors come from the first call.
  static std::shared_ptr<ModelLibrary> at(const std::string& url);

  std::string where() const override { return where_; }
  Result<std::optional<ModelInfo>> find_model(std::string_view name) const override;
  Result<Unit> load_table(std::int64_t model_id, QTable& table) const override;
  Result<std::optional<ValueCheckpoint>> load_value_checkpoint(
      std::int64_t model_id, std::optional<std::int64_t> games) const override;

  Result<std::vector<ModelInfo>> list_models() const;
  Result<std::vector<TrainingRun>> list_runs(std::int64_t model_id) const;
  Result<std::vector<ValueCheckpoint>> list_value_checkpoints(std::int64_t model_id) const override;
  Result<std::optional<std::string>> load_value_book(std::int64_t model_id,
                                                     std::int64_t games) const override;
  // The trainings reported within the last `within_ms` (store/training_live.h).
  Result<std::vector<LiveTraining>> live_trainings(std::int64_t within_ms) const;

 private:
  ModelLibrary(std::unique_ptr<Connection> connection, std::string url, std::string where)
      : connection_(std::move(connection)), url_(std::move(url)), where_(std::move(where)) {}
  // Runs `read` under the lock, once more after a reconnect if the connection
  // was lost.
  template <class T>
  Result<T> with_connection(const std::function<Result<T>(Connection&)>& read) const;
  template <class T>
  Result<T> with_repository(const std::function<Result<T>(ModelRepository&)>& read) const;

  mutable std::mutex mutex_;
  mutable std::unique_ptr<Connection> connection_;  // null until first used (at())
  std::string url_;
  std::string where_;
};

class TrainingStore final : public CheckpointSink {
 public:
  static Result<std::unique_ptr<TrainingStore>> open(const std::string& url);

  std::string where() const override { return connection_->where(); }
  ModelRepository& repository() { return models_; }
  std::shared_ptr<const ModelSource> models() const override;
  Result<ModelInfo> create_model(const std::string& name, const std::string& game,
                                 const std::string& game_params,
                                 const std::string& hyperparams) override;
  Result<std::int64_t> begin_run(const RunStart& run) override;
  Result<Unit> save_checkpoint(const Checkpoint& checkpoint, QTable& table) override;
  Result<Unit> save_value_checkpoint(const Checkpoint& progress, const ValueCheckpoint& checkpoint,
                                     std::int64_t num_weights) override;
  Result<Unit> set_checkpoint_evaluation(std::int64_t model_id, std::int64_t games,
                                         const std::string& evaluation) override;
  Result<Unit> save_value_book(std::int64_t model_id, std::int64_t games, const std::string& book,
                               std::int64_t positions) override;

 private:
  TrainingStore(std::unique_ptr<Connection> connection, std::shared_ptr<ModelLibrary> library)
      : connection_(std::move(connection)), models_(*connection_), library_(std::move(library)) {}
  std::unique_ptr<Connection> connection_;
  ModelRepository models_;
  std::shared_ptr<ModelLibrary> library_;
};

// Whether `url` holds model `name` (false if the SQLite file does not exist
// or the database is empty; an error if it cannot be read). kWrite upgrades an
// older schema on the way (the server's first start); kRead leaves it alone.
Result<bool> model_exists(const std::string& url, const std::string& name,
                          Access access = Access::kRead);

}  // namespace tabula::store
