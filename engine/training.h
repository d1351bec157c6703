// Training a model: the run-time API behind `tabula train` and the server's first
// start. train_model() creates the model in the database behind `sink`
// (engine/model_source.h; the store implements it) or resumes it from its last
// checkpoint, runs the learner round by round and checkpoints
// every `checkpoint_seconds` of wall time and/or every `checkpoint_every`
// episodes, at the end, and when `stop` is set (the CLI's SIGINT/SIGTERM
// handler). A checkpoint writes only the Q-table rows changed since the previous
// one (QTable's dirty rows). A run killed outright loses at most the work since
// the last checkpoint, and the database stays consistent (one transaction per
// checkpoint).
//
// Time, not episodes, by default: a fixed episode interval is either too often
// for a fast game (tic-tac-toe's 627-state table rewritten every 5 ms) or too
// rare for a slow one. The interval also stretches to kCheckpointCostRatio times
// the last checkpoint's own duration, so saving a big table takes at most about
// a tenth of the run whatever --checkpoint-seconds says.
//
// `episodes` is the model's total: a rerun of an interrupted command finishes it;
// a larger number trains an existing model further. The epsilon schedule spans
// that total, and the rounds are aligned to episode numbers, so a run interrupted
// at a checkpoint and resumed equals the uninterrupted run bit for bit.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "engine/dyn_game.h"
#include "engine/model_source.h"
#include "engine/result.h"
#include "engine/trainer.h"

namespace tabula {

// Every `tabula train` flag.
struct TrainOptions {
  std::string model;
  std::int64_t episodes = 50'000;  // the model's total after the run
  std::string opponent = "self";   // self, random, minimax, or a model name ("model:NAME")
  LearnerParams learner;
  std::uint64_t seed = 1;
  int threads = 1;
  double checkpoint_seconds = 2.0;          // wall time between checkpoints; 0: none by time
  std::int64_t checkpoint_every = 0;        // episodes between checkpoints; 0: none by count
  const std::atomic<bool>* stop = nullptr;  // checkpoint and return early when set
};

// The time between two checkpoints is at least this many times the last
// checkpoint's duration (see the file comment).
inline constexpr double kCheckpointCostRatio = 10.0;

// A checkpoint or a progress tick: one when the run starts (run_episodes 0), one
// after each round, one after each checkpoint.
struct TrainProgress {
  std::int64_t episodes = 0;  // the model's total so far
  std::int64_t target = 0;
  std::int64_t run_episodes = 0;
  double seconds = 0;              // since the run began
  double episodes_per_second = 0;  // over the run
  std::int64_t states = 0, entries = 0;
  double epsilon = 0;       // of the latest episode
  double mean_plies = 0;    // since the previous checkpoint
  double mean_outcome = 0;  // player 0's (or the learner's) mean reward, same window
  bool checkpoint = false;  // true: just saved
};
using TrainProgressFn = std::function<void(const TrainProgress&)>;

struct TrainReport {
  std::string model;
  std::string db_path;       // the database (CheckpointSink::where)
  bool resumed = false;      // the model existed
  bool interrupted = false;  // stopped by `stop`
  std::int64_t episodes_before = 0, episodes = 0;
  std::int64_t states = 0, entries = 0;
  double seconds = 0;
  double episodes_per_second = 0;
};

// The first problem with `options` (bad ranges, empty model name), if any.
std::optional<std::string> check_train_options(const TrainOptions& options);

Result<TrainReport> train_model(const DynGame& game, const TrainOptions& options,
                                CheckpointSink& sink, const TrainProgressFn& progress = {});

// Whether `model` (from the database `db`) was trained on `game` with the same
// parameters; the error says what differs.
Result<bool> check_model_game(const ModelInfo& model, const DynGame& game, const std::string& db);

// The learner settings as stored in models.hyperparams, and back (export/import).
std::string hyperparams_json(const TrainOptions& options);
// GameParams as the JSON object stored in models.game_params.
std::string game_params_json(const GameParams& params);

// The error of a checkpoint that could not be written (a full disk, say): what
// was lost, why, and what the database still holds. `unit` is "episodes" or
// "games"; `kept` is where the last saved checkpoint stands (0: none).
std::string checkpoint_not_saved(std::int64_t at, std::int64_t kept, const char* unit,
                                 const std::string& why);

}  // namespace tabula
