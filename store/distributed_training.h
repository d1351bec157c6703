// Distributed training's tables (migration steps 6, 8 and 9): distributed_runs,
// distributed_workers, distributed_games, distributed_weights.
// DistributedTrainingStore is the engine's TrainingExchange
// (engine/distributed_training.h) on a database opened for writing, one per
// learner or worker process.
//
// Claiming is one statement: an UPDATE of the oldest unclaimed games, chosen
// on PostgreSQL with `SELECT ... FOR UPDATE SKIP LOCKED` (a claim never waits
// for, nor takes, a game another transaction holds), on SQLite under its one
// writer's lock (BEGIN IMMEDIATE). Claims name the learner's epoch; a learner
// that takes the run over (open_run) raises it and returns the games the old
// epoch claimed and never published to the unclaimed, and the old epoch can
// neither claim nor publish again. A version's checkpoint, the marks of its
// games and the run's counters are one transaction. The weights published for
// the workers between versions are one row per run, replaced in place.
#pragma once

#include <memory>
#include <string>

#include "engine/distributed_training.h"
#include "store/backend.h"
#include "store/models.h"

namespace tabula::store {

class DistributedTrainingStore final : public TrainingExchange {
 public:
  static Result<std::unique_ptr<DistributedTrainingStore>> open(const std::string& url);
  // On a connection the caller owns (tests).
  explicit DistributedTrainingStore(Connection& connection)
      : db_(connection), models_(connection) {}

  std::string where() const override { return db_.where(); }

  Result<DistributedRun> open_run(std::int64_t model_id,
                                  const DistributedRunSettings& settings) override;
  Result<std::vector<ClaimedGame>> claim_games(const DistributedRun& run, int limit) override;
  Result<Unit> publish(const Publication& publication) override;
  Result<Unit> publish_weights(std::int64_t run_id, std::int64_t learner_epoch, std::int64_t games,
                               const std::string& weights) override;
  Result<Unit> set_evaluation(std::int64_t model_id, std::int64_t games,
                              const std::string& evaluation) override;
  Result<std::int64_t> workers_connected(std::int64_t run_id, std::int64_t seconds) override;

  Result<std::optional<DistributedRun>> find_run(const std::string& model) override;
  Result<std::int64_t> register_worker(std::int64_t run_id, const std::string& name) override;
  Result<bool> add_game(std::int64_t run_id, const WorkerGame& game) override;
  Result<Unit> heartbeat(std::int64_t worker_id, std::int64_t weights_version,
                         bool stopped) override;
  Result<std::optional<std::int64_t>> newest_version(std::int64_t model_id) override;
  Result<std::optional<PublishedWeights>> published_weights(std::int64_t run_id,
                                                            bool with_weights) override;
  Result<std::int64_t> pending_games(std::int64_t run_id) override;

  bool connection_lost(const Error& error) const override;
  Result<Unit> reconnect() override { return db_.reconnect(); }

 private:
  explicit DistributedTrainingStore(std::unique_ptr<Connection> owned)
      : owned_(std::move(owned)), db_(*owned_), models_(*owned_) {}
  Result<std::optional<DistributedRun>> read_run(const char* sql, std::int64_t id,
                                                 const std::string& name);
  // The run's learner epoch, the row locked to the end of the transaction.
  Result<std::int64_t> locked_epoch(std::int64_t run_id);
  // Whether `learner_epoch` is still the run's (the row locked), else an error
  // that says `what` is not published.
  Result<Unit> still_the_learner(std::int64_t run_id, std::int64_t learner_epoch,
                                 const std::string& what);
  // On PostgreSQL, VACUUM of distributed_weights after a publication: each
  // one leaves the row's previous version dead (4.6 MB of checkers weights),
  // and autovacuum comes a minute apart at best, so without it the table grew
  // by every publication in between (3.8 GB after 1,001 publications over
  // 200,000 games: docs/benchmarks.md). A one-row table vacuums in
  // milliseconds; a failure is left to autovacuum (a lost connection shows in
  // the next call).
  void reclaim_weights();
  // Replaces the run's weights for the workers (inside the caller's transaction).
  Result<Unit> write_weights(std::int64_t run_id, std::int64_t learner_epoch, std::int64_t games,
                             const std::string& weights);

  std::unique_ptr<Connection> owned_;
  Connection& db_;
  ModelRepository models_;
};

}  // namespace tabula::store
