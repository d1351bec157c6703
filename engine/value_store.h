// The store's side of learned value functions: checkpoints of n-tuple weights in
// `value_checkpoints` (data/schema.sql), one row per checkpoint, all kept. A
// value model is a row of `models` whose hyperparams say "learner":"ntuple";
// its weights are its newest checkpoint, and `NAME@GAMES` names an older one.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/result.h"
#include "engine/store.h"

namespace tabula {

struct ValueCheckpoint {
  std::int64_t games = 0;
  double seconds = 0;
  std::string evaluation = "{}";  // JSON object
  std::string weights;            // NTupleNetwork::serialize(); empty in listings
  std::string created_at;
};

// One transaction: the checkpoint row, the model's counters (episodes = games,
// entries = weights) and its hyperparams, and the run's progress when run_id != 0.
Result<sql::Unit> save_value_checkpoint(Store& store, const Checkpoint& progress,
                                        const ValueCheckpoint& checkpoint,
                                        std::int64_t num_weights);

// The checkpoint at `games`, or the newest when `games` is empty; nullopt when
// there is none.
Result<std::optional<ValueCheckpoint>> load_value_checkpoint(Store& store, std::int64_t model_id,
                                                             std::optional<std::int64_t> games);

// Every checkpoint of the model, oldest first, without the weights.
Result<std::vector<ValueCheckpoint>> list_value_checkpoints(Store& store, std::int64_t model_id);

Result<sql::Unit> set_checkpoint_evaluation(Store& store, std::int64_t model_id, std::int64_t games,
                                            const std::string& evaluation);

// A value model's opening book (OpeningBook::serialize()) for its checkpoint at
// `games`, replacing any; and reading it back (nullopt: no book).
Result<sql::Unit> save_value_book(Store& store, std::int64_t model_id, std::int64_t games,
                                  const std::string& book, std::int64_t positions);
Result<std::optional<std::string>> load_value_book(Store& store, std::int64_t model_id,
                                                   std::int64_t games);

// "NAME@GAMES" split into the model name and the checkpoint; a name without
// '@' has no checkpoint. An error for "NAME@" or a count that is not a number.
struct ModelSpec {
  std::string name;
  std::optional<std::int64_t> games;
};
Result<ModelSpec> parse_model_spec(const std::string& spec);

// Whether a model's hyperparams JSON names the n-tuple learner.
bool is_value_model(const ModelInfo& model);

}  // namespace tabula
