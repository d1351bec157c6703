// Training a value model: `tabula train --learner ntuple` (or mlp) and the server's
// default checkers model. Like train_model() (engine/training.h) for Q-tables:
// creates the model through the CheckpointSink or resumes it from its newest
// checkpoint, runs the self-play learner (engine/value_learner.h) round by round,
// and checkpoints every `checkpoint_every` games, at the end, and when `stop` is
// set. A run killed outright loses at most the games since the last checkpoint;
// resumed, it equals the uninterrupted run bit for bit (rounds end at multiples
// of the round size and of checkpoint_every, and stop is obeyed between rounds).
//
// At every regular checkpoint (and the last) the checkpoint plays a short match
// against each fixed opponent (random; alphabeta with the game's material
// evaluation at depths 2 and 4), `eval_pairs` opening pairs each, searching
// `eval_depth` plies with its own values at the leaves; the results are stored
// with the checkpoint: the learning curve (`tabula models --checkpoints NAME`).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "engine/dyn_game.h"
#include "engine/model_source.h"
#include "engine/result.h"
#include "engine/value_trainer.h"

namespace tabula {

struct ValueTrainOptions {
  std::string model;
  std::string network = "ntuple";  // the value function: "ntuple" or "mlp" (engine/mlp.h)
  std::int64_t games = 50'000;     // the model's total after the run
  ValueLearnerParams learner;
  std::uint64_t seed = 1;
  int threads = 1;
  std::int64_t checkpoint_every = 10'000;
  int eval_pairs = 10;     // opening pairs per opponent at each checkpoint (0: no matches)
  int eval_depth = 4;      // the checkpoint's search depth in them
  std::string openings;    // openings file for them ("" : the game's start)
  std::string oracle_dir;  // the searches' oracle (checkers endgame databases; "" none)
  const std::atomic<bool>* stop = nullptr;
};

struct ValueTrainProgress {
  std::int64_t games = 0;  // the model's total so far
  std::int64_t target = 0;
  std::int64_t run_games = 0;
  double seconds = 0;       // of this run, learning only (matches not counted)
  double epsilon = 0;       // of the latest game
  double mean_plies = 0;    // since the previous checkpoint
  bool checkpoint = false;  // just saved
  std::string evaluation;   // a checkpoint's match results (JSON) once measured, else ""
};
using ValueTrainProgressFn = std::function<void(const ValueTrainProgress&)>;

struct ValueTrainReport {
  std::string model, db_path;  // db_path: the database (CheckpointSink::where)
  bool resumed = false, interrupted = false;
  std::int64_t games_before = 0, games = 0;
  std::int64_t weights = 0;
  double seconds = 0;        // learning time of this run (wall clock)
  double total_seconds = 0;  // learning time of the model over all its runs
  double eval_seconds = 0;   // spent in checkpoint matches
};

// The first problem with `options`, if any.
std::optional<std::string> check_value_train_options(const ValueTrainOptions& options);

// The hyperparams JSON a value model is created with.
std::string value_hyperparams(const ValueTrainOptions& options);
// The parameter of `model`'s stored hyperparams that differs from `options`
// ("alpha 0.002 (this run: 0.003)"), if any; `threads` is compared unless
// `ignore_threads` (the distributed learner plays no games itself).
std::optional<std::string> value_parameter_changed(const ModelInfo& model,
                                                   const ValueTrainOptions& options,
                                                   bool ignore_threads = false);

Result<ValueTrainReport> train_value_model(const DynGame& game, const ValueTrainOptions& options,
                                           CheckpointSink& sink,
                                           const ValueTrainProgressFn& progress = {});

// The matches of one checkpoint (as stored): {"depth":D,"pairs":P,"vs":{"random":
// {"win":..,"draw":..,"loss":..,"score":..,"elo":..,"elo_error":..},...}}.
Result<std::string> evaluate_checkpoint(const DynGame& game,
                                        const std::shared_ptr<const ModelSource>& models,
                                        const std::string& model_spec,
                                        const ValueTrainOptions& options);

}  // namespace tabula

namespace tabula {

// A value model as shipped with Tabula (data/checkers-ntuple.json): a few of
// its checkpoints, oldest first (the last is the model), each with the
// matches that measured it, and the training run that made them.
struct ShippedCheckpoint {
  std::int64_t games = 0;
  double seconds = 0;
  std::string weights_path;       // NTupleNetwork::serialize()
  std::string evaluation = "{}";  // JSON object, as evaluate_checkpoint() gives
};
struct ShippedValueModel {
  std::string name;
  std::string hyperparams;  // JSON object: how the weights were made
  std::vector<ShippedCheckpoint> checkpoints;
  std::string run_metrics;  // JSON array of the run's checkpoints; "": no run recorded
  std::string book_path;    // the model's opening book (OpeningBook::serialize()); "": none
  std::uint64_t seed = 0;
  int threads = 1;
};

// Installs `model` under its name through `sink`: the whole model when the
// database has none of that name, or the checkpoints still missing from one
// installed from the same hyperparams (an install cut short: the checkpoints go
// in oldest first, then the run and the book). A model of that name made
// otherwise (trained here, or shipped by another version) is left alone. True
// when it wrote.
Result<bool> install_value_model(const DynGame& game, CheckpointSink& sink,
                                 const ShippedValueModel& model);

// Whether install_value_model would write anything: asked of a database opened
// for reading, so that one that has the model whole is never opened for
// writing (a bot may be given a read-only database).
Result<bool> value_model_to_install(const ModelSource& models, const ShippedValueModel& model);

// The same for one weights file (the model's only checkpoint, at `games`) and
// `book_path` (if not "") its opening book.
Result<bool> install_value_model(const DynGame& game, CheckpointSink& sink, const std::string& name,
                                 const std::string& weights_path, const std::string& hyperparams,
                                 std::int64_t games, double seconds,
                                 const std::string& book_path = "");

}  // namespace tabula
