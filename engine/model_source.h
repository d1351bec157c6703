// What the engine needs from a database, and nothing more: the learner's
// records (a model, a value checkpoint and its opening book, a checkpoint's
// progress) and two narrow
// interfaces over them. ModelSource reads models for play (`model:NAME`
// agents, the server's AI, eval); CheckpointSink is what training writes
// through. The store implements both (store/models.h) over SQLite or
// PostgreSQL; the command line opens the store and hands them in, so engine/
// names no backend, no SQL and no file.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/qtable.h"
#include "engine/result.h"

namespace tabula {

// A learned model: a Q-table, or a value function whose weights are its
// checkpoints (hyperparams "learner":"ntuple").
struct ModelInfo {
  std::int64_t id = 0;
  std::string name;
  std::string game;
  std::string game_params;  // JSON object of the GameParams
  std::string hyperparams;  // JSON object of the learner's settings
  std::int64_t episodes = 0;
  std::int64_t states = 0;                      // rows of the Q-table
  std::int64_t entries = 0;                     // (state, move) entries, or a value model's weights
  std::int64_t created_at = 0, updated_at = 0;  // unix seconds
};

// One kept checkpoint of a value model, playable as NAME@GAMES.
struct ValueCheckpoint {
  std::int64_t games = 0;
  double seconds = 0;
  std::string evaluation = "{}";  // JSON object of its matches, "{}" until measured
  std::string weights;            // NTupleNetwork::serialize(); empty in listings
  std::int64_t created_at = 0;    // unix seconds
};

enum class RunStatus { kRunning, kFinished, kInterrupted };
std::string_view run_status_name(RunStatus status);  // "running", "finished", "interrupted"
RunStatus run_status_of(std::string_view name);      // the inverse; kRunning for any other

// A training run as it begins.
struct RunStart {
  std::int64_t model_id = 0;
  std::int64_t episodes_start = 0;  // the model's episodes when the run began
  std::uint64_t seed = 0;
  int threads = 1;
  std::string opponent;
};

// What a checkpoint writes besides the table or the weights.
struct Checkpoint {
  std::int64_t model_id = 0;
  std::int64_t run_id = 0;        // 0: no run to update (an import, an installed model)
  std::int64_t episodes = 0;      // the model's total after this checkpoint
  std::int64_t run_episodes = 0;  // episodes of this run so far
  std::string hyperparams;        // JSON; "" keeps the stored ones
  std::string metrics;            // JSON array, one object per checkpoint of the run
  RunStatus status = RunStatus::kRunning;
};

// Reads models. Implementations are safe to call from several threads at once
// (the server loads models for many games; checkpoint matches run on threads).
class ModelSource {
 public:
  virtual ~ModelSource() = default;
  // The database, as errors name it (a file or a URL without its password).
  virtual std::string where() const = 0;
  virtual Result<std::optional<ModelInfo>> find_model(std::string_view name) const = 0;
  // A model's whole Q-table into `table` (cleared first; no rows dirty after).
  virtual Result<Unit> load_table(std::int64_t model_id, QTable& table) const = 0;
  // The value checkpoint at `games`, or the newest when `games` is empty.
  virtual Result<std::optional<ValueCheckpoint>> load_value_checkpoint(
      std::int64_t model_id, std::optional<std::int64_t> games) const = 0;
  // Every checkpoint of a value model, oldest first, without the weights.
  virtual Result<std::vector<ValueCheckpoint>> list_value_checkpoints(
      std::int64_t model_id) const = 0;
  // The opening book (OpeningBook::serialize()) of a value model's checkpoint
  // at `games`; nullopt when it has none.
  virtual Result<std::optional<std::string>> load_value_book(std::int64_t model_id,
                                                             std::int64_t games) const = 0;
};

// What training writes, each call one transaction: a run killed at any point
// leaves the previous checkpoint whole. Used by one thread at a time.
class CheckpointSink {
 public:
  virtual ~CheckpointSink() = default;
  // The database, as errors name it.
  virtual std::string where() const = 0;
  // Reads of the same database (resume, opponents, checkpoint matches).
  virtual std::shared_ptr<const ModelSource> models() const = 0;
  virtual Result<ModelInfo> create_model(const std::string& name, const std::string& game,
                                         const std::string& game_params,
                                         const std::string& hyperparams) = 0;
  virtual Result<std::int64_t> begin_run(const RunStart& run) = 0;
  // The table's dirty rows (upserted), the model's counters and the run's
  // progress; clears the dirty rows once committed.
  virtual Result<Unit> save_checkpoint(const Checkpoint& checkpoint, QTable& table) = 0;
  // The checkpoint row (replacing one at the same games), the model's counters
  // (episodes = games, entries = `num_weights`) and the run's progress.
  virtual Result<Unit> save_value_checkpoint(const Checkpoint& progress,
                                             const ValueCheckpoint& checkpoint,
                                             std::int64_t num_weights) = 0;
  virtual Result<Unit> set_checkpoint_evaluation(std::int64_t model_id, std::int64_t games,
                                                 const std::string& evaluation) = 0;
  // The opening book of the checkpoint at `games` (`tabula book build`, a
  // shipped model's book), replacing any; `positions`: its entries.
  virtual Result<Unit> save_value_book(std::int64_t model_id, std::int64_t games,
                                       const std::string& book, std::int64_t positions) = 0;
};

// "NAME@GAMES" split into the model name and the checkpoint; a name without
// '@' has no checkpoint. An error for "NAME@" or a count that is not a number.
struct ModelSpec {
  std::string name;
  std::optional<std::int64_t> games;
};
Result<ModelSpec> parse_model_spec(const std::string& spec);

// Whether a model's hyperparams JSON names a value learner (ntuple or mlp).
bool is_value_model(const ModelInfo& model);

// The model `name`, or an error naming the database and the missing model.
Result<ModelInfo> require_model(const ModelSource& source, std::string_view name);

}  // namespace tabula
