// Self-play training across machines (`tabula train --role learner|worker`):
// any number of workers play self-play games with the newest weights version
// they have and upload them; one learner claims each game once, learns it
// (TD(lambda), replaying its moves through the rules: engine/value_learner.h)
// and publishes a new weights version every `checkpoint_every` games learned.
// The versions are the model's value checkpoints, so NAME@GAMES plays one.
// Between them, every `publish_every` games, it publishes its weights for the
// workers alone (one row per run, replaced each time, no checkpoint kept), so
// the games are played with a policy at most about that many games old.
// This is the split of KataGo's and Leela Chess Zero's distributed training,
// with the database as the only meeting point.
//
// The engine sees the database through TrainingExchange (the store implements
// it: store/distributed_training.h) and CheckpointSink/ModelSource
// (engine/model_source.h); it names no SQL.
//
// Exactly once: a version is published in one transaction with the marks of
// the games learned into it, so the weights of every published version hold
// each of its games once; a learner killed between two versions loses what it
// learned since the last one, and its successor (a new epoch: the old one can
// no longer publish) claims those games again from that version on.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/dyn_game.h"
#include "engine/model_source.h"
#include "engine/result.h"
#include "engine/value_trainer.h"
#include "engine/value_training.h"

namespace tabula {

// What the learner registers and every worker reads: a worker is given only
// the database and the model.
struct DistributedRunSettings {
  std::string game;                // registered name
  std::string game_params = "{}";  // JSON object (game_params_json)
  std::string learner = "ntuple";  // the learner kind (the only one distributed)
  std::string hyperparams = "{}";  // JSON: the learner's settings (distributed_settings_json)
  std::int64_t target_games = 0;   // --episodes: the run ends when this many are learned
  std::int64_t checkpoint_every = 0;
  std::int64_t max_staleness = 0;  // versions (see too_stale)
  std::int64_t refresh_games = 0;  // a worker looks for new weights at least this often
};

// The learner's run of a model, as the database holds it.
struct DistributedRun {
  std::int64_t id = 0;
  std::int64_t model_id = 0;
  std::string model;
  DistributedRunSettings settings;
  std::int64_t learner_epoch = 0;  // raised by each learner that takes the run over
  bool finished = false;
  std::int64_t games = 0;           // learned, as of the last version
  std::int64_t stale_games = 0;     // ignored as too stale
  std::int64_t rejected_games = 0;  // not replayable (a damaged or foreign record)
};

// A game as a worker uploads it. `sequence` counts the worker's games: with
// the worker it is the game's key, so a write retried after a lost connection
// is written once.
struct WorkerGame {
  std::int64_t worker_id = 0;
  std::int64_t sequence = 0;
  std::int64_t weights_version = 0;  // the checkpoint (games) it was played with
  std::string start;                 // RecordedGame::start
  std::string moves;                 // encode_moves()
  std::int64_t plies = 0;
};

// A game the learner has claimed.
struct ClaimedGame {
  std::int64_t id = 0;
  std::int64_t weights_version = 0;
  std::string start;
  std::string moves;
};

// One weights version and what it is made of, written in one transaction.
struct Publication {
  std::int64_t run_id = 0;
  std::int64_t learner_epoch = 0;  // refused unless still the run's
  Checkpoint progress;             // model, training run and counters (CheckpointSink)
  ValueCheckpoint checkpoint;      // games: the version
  std::int64_t num_weights = 0;
  std::vector<std::int64_t> learned;   // claimed games learned into it, in the order learned
  std::vector<std::int64_t> stale;     // claimed games ignored as too stale
  std::vector<std::int64_t> rejected;  // claimed games that could not be replayed
  bool finished = false;               // the run's last version
  bool for_workers = false;            // also the weights the workers play with
};

// The weights the workers play with (the learner's newest publication), named
// by the learner epoch that published them and the games learned into them.
struct PublishedWeights {
  std::int64_t learner_epoch = 0;
  std::int64_t games = 0;
  std::string weights;  // NTupleNetwork::serialize(); empty when only the name was read
};

// The database as the learner and the workers use it. One thread at a time.
class TrainingExchange {
 public:
  virtual ~TrainingExchange() = default;
  virtual std::string where() const = 0;

  // The learner. Registers the run of `model_id` with `settings` (or takes over
  // the existing one: the settings replace the stored ones, the epoch goes up,
  // and it is running again).
  virtual Result<DistributedRun> open_run(std::int64_t model_id,
                                          const DistributedRunSettings& settings) = 0;
  // Up to `limit` games nobody has claimed (or that an earlier epoch claimed
  // and never published), oldest first, now the run's epoch's.
  virtual Result<std::vector<ClaimedGame>> claim_games(const DistributedRun& run, int limit) = 0;
  // The version and the marks of its games; an error (and nothing written)
  // when another learner has taken the run over or a game was not claimed by
  // this epoch.
  virtual Result<Unit> publish(const Publication& publication) = 0;
  // The weights the workers play with, between two versions (no checkpoint,
  // no game marked); refused like publish() when another learner has taken
  // the run over.
  virtual Result<Unit> publish_weights(std::int64_t run_id, std::int64_t learner_epoch,
                                       std::int64_t games, const std::string& weights) = 0;
  virtual Result<Unit> set_evaluation(std::int64_t model_id, std::int64_t games,
                                      const std::string& evaluation) = 0;
  // Workers seen in the last `seconds`.
  virtual Result<std::int64_t> workers_connected(std::int64_t run_id, std::int64_t seconds) = 0;

  // The workers.
  virtual Result<std::optional<DistributedRun>> find_run(const std::string& model) = 0;
  virtual Result<std::int64_t> register_worker(std::int64_t run_id, const std::string& name) = 0;
  // Writes the game and the worker's heartbeat in one transaction; whether the
  // run still wants games (false: finished).
  virtual Result<bool> add_game(std::int64_t run_id, const WorkerGame& game) = 0;
  virtual Result<Unit> heartbeat(std::int64_t worker_id, std::int64_t weights_version,
                                 bool stopped) = 0;
  // The newest weights version of the model (nullopt: none yet).
  virtual Result<std::optional<std::int64_t>> newest_version(std::int64_t model_id) = 0;
  // The run's published weights (nullopt: none, e.g. a learner with
  // --publish-every 0, or one that has just taken over): with their bytes when
  // `with_weights`, else only their name.
  virtual Result<std::optional<PublishedWeights>> published_weights(std::int64_t run_id,
                                                                    bool with_weights) = 0;
  // Games uploaded and not claimed yet.
  virtual Result<std::int64_t> pending_games(std::int64_t run_id) = 0;

  // Whether `error` is a lost connection (the caller waits, reconnect()s and
  // tries again), and the reconnection.
  virtual bool connection_lost(const Error& error) const = 0;
  virtual Result<Unit> reconnect() = 0;
};

// --- Pure parts -------------------------------------------------------------

// "12,7*,3": the moves in order, a random one marked with '*'.
std::string encode_moves(const RecordedGame& game);
// The inverse; an error naming the first thing that is not a move.
Result<RecordedGame> decode_moves(std::string_view text);

// Whether a game played with the weights of version `played` (games) is too
// old to learn when the learner's newest version is `current`: more than
// `max_staleness` versions of `checkpoint_every` games behind.
bool too_stale(std::int64_t played, std::int64_t current, std::int64_t max_staleness,
               std::int64_t checkpoint_every);

// How many games the learner may still claim before its next version: up to
// `batch`, no further than the next multiple of checkpoint_every nor `target`.
std::int64_t claim_limit(std::int64_t games, std::int64_t target, std::int64_t checkpoint_every,
                         std::int64_t batch);
// The same, also no further than the next multiple of `publish_every` (0: no
// publications between versions), so the workers' weights are published at
// its multiples.
std::int64_t claim_limit(std::int64_t games, std::int64_t target, std::int64_t checkpoint_every,
                         std::int64_t publish_every, std::int64_t batch);

// The unclaimed games past which workers wait for the learner: the games
// that would be too stale by the time it reached them.
std::int64_t max_pending_games(std::int64_t max_staleness, std::int64_t checkpoint_every);

// The learner settings a worker plays with (alpha, lambda, epsilon,
// epsilon_min, max_plies, seed) as stored in the run, and back.
// `workers_learn` (stored as "workers_learn", false when absent): whether a
// worker also learns each game it plays into its own copy of the weights
// (DistributedLearnerOptions::workers_learn).
std::string distributed_settings_json(const ValueTrainOptions& options, bool workers_learn = false);
Result<ValueTrainOptions> parse_distributed_settings(const std::string& json);
bool workers_learn(const std::string& json);

// --- The learner and the workers ---------------------------------------------

// 200 games: the interval the strength was measured with (400-game matches
// against the single process, docs/benchmarks.md, "Distributed training
// (issue 28)"); a publication's write took 8 ms in PostgreSQL's log there.
inline constexpr std::int64_t kDefaultPublishEvery = 200;

struct DistributedLearnerOptions {
  ValueTrainOptions train;  // model, games (the target), learner, seed, checkpoint_every, eval_*
  std::int64_t max_staleness = 2;
  std::int64_t refresh_games = 20;
  // The workers' weights every this many games (0: only with the versions).
  std::int64_t publish_every = kDefaultPublishEvery;
  // Each worker learns its own games into its copy of the weights too, until
  // the next published weights replace it: its policy then holds its own
  // games at once, as the single process's does, not only after the
  // learner's publication. Only the policy: what the model learns is the
  // learner's alone, each game once. On by default: without it 2 workers'
  // model was 225 +- 31 Elo below the single process's at 200,000 games,
  // with it +52 +- 24 (4 workers: -4 +- 26; docs/benchmarks.md,
  // "Distributed training").
  bool workers_learn = true;
  int claim_batch = 64;
  std::chrono::milliseconds poll{20};  // between claims that found nothing
};

struct DistributedProgress {
  std::int64_t games = 0;  // learned (the model's total)
  std::int64_t target = 0;
  std::int64_t version = 0;    // the newest published
  std::int64_t published = 0;  // the games of the workers' newest weights (--publish-every)
  std::int64_t stale_games = 0, rejected_games = 0;
  std::int64_t workers = 0;     // seen in the last 10 s
  double games_per_second = 0;  // learned, over this run
  bool checkpoint = false;      // a version just published
  std::string evaluation;       // a version's matches (JSON) once measured
  std::string note;             // a line to show ("database lost: waiting")
};
using DistributedProgressFn = std::function<void(const DistributedProgress&)>;

struct DistributedLearnerReport {
  std::string model, db;
  bool resumed = false, interrupted = false;
  std::int64_t games_before = 0, games = 0;
  std::int64_t stale_games = 0, rejected_games = 0;
  std::int64_t versions = 0;      // published by this run
  std::int64_t publications = 0;  // the workers' weights published by this run (versions too)
  std::int64_t reconnects = 0;
  double seconds = 0, eval_seconds = 0;
};

// What is wrong with `options` for a learner (nullopt: nothing), as
// check_value_train_options says it of the single process's: the flag to mend.
std::optional<std::string> check_distributed_learner_options(
    const DistributedLearnerOptions& options);

// Runs the learner until the model has options.train.games games learned
// (or `stop`): the run ends and the workers with it.
Result<DistributedLearnerReport> run_distributed_learner(
    const DynGame& game, const DistributedLearnerOptions& options, CheckpointSink& sink,
    TrainingExchange& exchange, const DistributedProgressFn& progress = {});

struct DistributedWorkerOptions {
  std::string model;
  std::string name;                           // as the database lists the worker (host:pid)
  std::optional<std::int64_t> refresh_games;  // instead of the run's
  const std::atomic<bool>* stop = nullptr;
  std::chrono::milliseconds poll{200};  // waiting for the run, for the learner
};

struct DistributedWorkerReport {
  std::string model, db;
  std::int64_t worker_id = 0;
  std::int64_t games = 0;     // uploaded
  std::int64_t versions = 0;  // weights loaded (checkpoints or published weights)
  std::int64_t learned = 0;   // its own games learned into its copy (workers_learn)
  std::int64_t reconnects = 0;
  bool finished = false;  // the run ended (else stopped)
  double seconds = 0;
};
using WorkerProgressFn = std::function<void(const DistributedWorkerReport&, const std::string&)>;

// Plays and uploads games until the run finishes (or `stop`). The game and the
// settings are the run's; `models` reads the weights.
Result<DistributedWorkerReport> run_distributed_worker(const DistributedWorkerOptions& options,
                                                       const ModelSource& models,
                                                       TrainingExchange& exchange,
                                                       const WorkerProgressFn& progress = {});

}  // namespace tabula
