#include "store/distributed_training.h"

#include "engine/unix_time.h"
#include "store/database.h"

namespace tabula::store {
namespace {

constexpr const char* kRunByName =
    "SELECT r.id, r.model_id, m.name, r.game, r.game_params, r.learner, r.hyperparams, "
    "r.target_games, r.checkpoint_every, r.max_staleness, r.refresh_games, r.learner_epoch, "
    "r.status, r.games, r.stale_games, r.rejected_games FROM distributed_runs r "
    "JOIN models m ON m.id = r.model_id WHERE m.name = ?";
constexpr const char* kRunById =
    "SELECT r.id, r.model_id, m.name, r.game, r.game_params, r.learner, r.hyperparams, "
    "r.target_games, r.checkpoint_every, r.max_staleness, r.refresh_games, r.learner_epoch, "
    "r.status, r.games, r.stale_games, r.rejected_games FROM distributed_runs r "
    "JOIN models m ON m.id = r.model_id WHERE r.id = ?";

DistributedRun read_run_row(const Statement& s) {
  DistributedRun run;
  run.id = s.column_int(0);
  run.model_id = s.column_int(1);
  run.model = s.column_text(2);
  run.settings.game = s.column_text(3);
  run.settings.game_params = s.column_text(4);
  run.settings.learner = s.column_text(5);
  run.settings.hyperparams = s.column_text(6);
  run.settings.target_games = s.column_int(7);
  run.settings.checkpoint_every = s.column_int(8);
  run.settings.max_staleness = s.column_int(9);
  run.settings.refresh_games = s.column_int(10);
  run.learner_epoch = s.column_int(11);
  run.finished = s.column_text(12) == "finished";
  run.games = s.column_int(13);
  run.stale_games = s.column_int(14);
  run.rejected_games = s.column_int(15);
  return run;
}

}  // namespace

Result<std::unique_ptr<DistributedTrainingStore>> DistributedTrainingStore::open(
    const std::string& url) {
  auto connection = open_database(url, Access::kWrite);
  if (!connection) return connection.failure();
  return std::unique_ptr<DistributedTrainingStore>(
      new DistributedTrainingStore(std::move(connection).value()));
}

bool DistributedTrainingStore::connection_lost(const Error& error) const {
  return static_cast<Fault>(error.code) == Fault::kConnectionLost;
}

Result<std::optional<DistributedRun>> DistributedTrainingStore::read_run(const char* sql,
                                                                         std::int64_t id,
                                                                         const std::string& name) {
  auto statement = db_.cached(sql);
  if (!statement) return statement.failure();
  if (sql == kRunById) {
    (*statement)->bind(1, id);
  } else {
    (*statement)->bind_text(1, name);
  }
  auto row = (*statement)->step();
  if (!row) return row.failure();
  if (!*row) return std::optional<DistributedRun>();
  DistributedRun run = read_run_row(**statement);
  (*statement)->reset();
  return std::optional(std::move(run));
}

Result<std::optional<DistributedRun>> DistributedTrainingStore::find_run(const std::string& model) {
  return read_run(kRunByName, 0, model);
}

// NO KEY UPDATE, not UPDATE: it serializes the learners (and a take-over's
// UPDATE of the epoch) as well, but not the workers, whose every upload's
// foreign key takes KEY SHARE on the same row. With FOR UPDATE each upload
// waited for the learner's whole publication (a 4.6 MB write): measured, it
// held the workers up for 63 s of a 42 s run with two of them.
Result<std::int64_t> DistributedTrainingStore::locked_epoch(std::int64_t run_id) {
  auto statement =
      db_.cached(db_.backend() == Backend::kPostgres
                     ? "SELECT learner_epoch FROM distributed_runs WHERE id = ? FOR NO KEY UPDATE"
                     : "SELECT learner_epoch FROM distributed_runs WHERE id = ?");
  if (!statement) return statement.failure();
  (*statement)->bind(1, run_id);
  auto row = (*statement)->step();
  if (!row) return row.failure();
  if (!*row)
    return make_error(db_.where() + ": distributed run " + std::to_string(run_id) +
                      " is not there");
  const std::int64_t epoch = (*statement)->column_int(0);
  (*statement)->reset();
  return epoch;
}

Result<Unit> DistributedTrainingStore::still_the_learner(std::int64_t run_id,
                                                         std::int64_t learner_epoch,
                                                         const std::string& what) {
  auto epoch = locked_epoch(run_id);
  if (!epoch) return epoch.failure();
  if (*epoch == learner_epoch) return Unit{};
  return make_error(db_.where() + ": another learner has taken the run over (epoch " +
                    std::to_string(*epoch) + ", this learner's " + std::to_string(learner_epoch) +
                    "): " + what + " not published");
}

Result<DistributedRun> DistributedTrainingStore::open_run(std::int64_t model_id,
                                                          const DistributedRunSettings& s) {
  auto transaction = Transaction::begin(db_);
  if (!transaction) return transaction.failure();
  const std::int64_t now = unix_seconds();
  auto existing =
      db_.cached(db_.backend() == Backend::kPostgres
                     ? "SELECT id FROM distributed_runs WHERE model_id = ? FOR NO KEY UPDATE"
                     : "SELECT id FROM distributed_runs WHERE model_id = ?");
  if (!existing) return existing.failure();
  (*existing)->bind(1, model_id);
  auto row = (*existing)->step();
  if (!row) return row.failure();
  std::int64_t run_id = *row ? (*existing)->column_int(0) : 0;
  (*existing)->reset();
  const auto bind_settings = [&](Statement& statement) {
    statement.bind_text(1, s.game);
    statement.bind_text(2, s.game_params);
    statement.bind_text(3, s.learner);
    statement.bind_text(4, s.hyperparams);
    statement.bind(5, s.target_games);
    statement.bind(6, s.checkpoint_every);
    statement.bind(7, s.max_staleness);
    statement.bind(8, s.refresh_games);
    statement.bind(9, now);
  };
  if (run_id == 0) {
    auto insert = db_.cached(
        "INSERT INTO distributed_runs (game, game_params, learner, hyperparams, target_games, "
        "checkpoint_every, max_staleness, refresh_games, updated_at, created_at, model_id, "
        "learner_epoch, status, games, stale_games, rejected_games) "
        "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 1, 'running', 0, 0, 0) RETURNING id");
    if (!insert) return insert.failure();
    bind_settings(**insert);
    (*insert)->bind(10, now);
    (*insert)->bind(11, model_id);
    auto inserted = (*insert)->step();
    if (!inserted) return inserted.failure();
    if (!*inserted) return make_error(db_.where() + ": the distributed run was not created");
    run_id = (*insert)->column_int(0);
    (*insert)->reset();
  } else {
    // A new epoch: the old learner's claims it never published are unclaimed.
    auto update = db_.cached(
        "UPDATE distributed_runs SET game = ?, game_params = ?, learner = ?, hyperparams = ?, "
        "target_games = ?, checkpoint_every = ?, max_staleness = ?, refresh_games = ?, "
        "updated_at = ?, learner_epoch = learner_epoch + 1, status = 'running' WHERE id = ?");
    if (!update) return update.failure();
    bind_settings(**update);
    (*update)->bind(10, run_id);
    if (auto ran = (*update)->run(); !ran) return ran.failure();
    auto unclaim = db_.cached(
        "UPDATE distributed_games SET state = 'new', claimed_epoch = NULL "
        "WHERE run_id = ? AND state = 'claimed'");
    if (!unclaim) return unclaim.failure();
    (*unclaim)->bind(1, run_id);
    if (auto ran = (*unclaim)->run(); !ran) return ran.failure();
    // The old epoch's weights for the workers hold games the new one learns
    // again: the workers go back to the newest version until it publishes.
    auto take_down = db_.cached("DELETE FROM distributed_weights WHERE run_id = ?");
    if (!take_down) return take_down.failure();
    (*take_down)->bind(1, run_id);
    if (auto ran = (*take_down)->run(); !ran) return ran.failure();
  }
  auto run = read_run(kRunById, run_id, "");
  if (!run) return run.failure();
  if (!*run) return make_error(db_.where() + ": the distributed run was not written");
  if (auto committed = (*transaction)->commit(); !committed) return committed.failure();
  return **run;
}

Result<std::vector<ClaimedGame>> DistributedTrainingStore::claim_games(const DistributedRun& run,
                                                                       int limit) {
  if (limit <= 0) return std::vector<ClaimedGame>();
  // The epoch test makes a learner that was taken over claim nothing.
  auto claim = db_.cached(
      db_.backend() == Backend::kPostgres
          ? "UPDATE distributed_games SET state = 'claimed', claimed_epoch = ? WHERE id IN "
            "(SELECT id FROM distributed_games WHERE run_id = ? AND state = 'new' ORDER BY id "
            "LIMIT ? FOR UPDATE SKIP LOCKED) AND (SELECT learner_epoch FROM distributed_runs "
            "WHERE id = ?) = ? RETURNING id, weights_version, start, moves"
          : "UPDATE distributed_games SET state = 'claimed', claimed_epoch = ? WHERE id IN "
            "(SELECT id FROM distributed_games WHERE run_id = ? AND state = 'new' ORDER BY id "
            "LIMIT ?) AND (SELECT learner_epoch FROM distributed_runs WHERE id = ?) = ? "
            "RETURNING id, weights_version, start, moves");
  if (!claim) return claim.failure();
  (*claim)->bind(1, run.learner_epoch);
  (*claim)->bind(2, run.id);
  (*claim)->bind(3, limit);
  (*claim)->bind(4, run.id);
  (*claim)->bind(5, run.learner_epoch);
  return read_rows(**claim, [](const Statement& r) {
    return ClaimedGame{r.column_int(0), r.column_int(1), std::string(r.column_text(2)),
                       std::string(r.column_text(3))};
  });
}

Result<Unit> DistributedTrainingStore::write_weights(std::int64_t run_id,
                                                     std::int64_t learner_epoch, std::int64_t games,
                                                     const std::string& weights) {
  auto upsert = db_.cached(
      "INSERT INTO distributed_weights (run_id, learner_epoch, games, weights, updated_at) "
      "VALUES (?, ?, ?, ?, ?) ON CONFLICT (run_id) DO UPDATE SET "
      "learner_epoch = excluded.learner_epoch, games = excluded.games, "
      "weights = excluded.weights, updated_at = excluded.updated_at");
  if (!upsert) return upsert.failure();
  (*upsert)->bind(1, run_id);
  (*upsert)->bind(2, learner_epoch);
  (*upsert)->bind(3, games);
  (*upsert)->bind_blob(4, weights);
  (*upsert)->bind(5, unix_seconds());
  return (*upsert)->run();
}

Result<Unit> DistributedTrainingStore::publish_weights(std::int64_t run_id,
                                                       std::int64_t learner_epoch,
                                                       std::int64_t games,
                                                       const std::string& weights) {
  auto transaction = Transaction::begin(db_);
  if (!transaction) return transaction.failure();
  if (auto still = still_the_learner(run_id, learner_epoch,
                                     "the weights of " + std::to_string(games) + " games");
      !still) {
    return still;
  }
  if (auto written = write_weights(run_id, learner_epoch, games, weights); !written) {
    return written;
  }
  if (auto committed = (*transaction)->commit(); !committed) return committed;
  reclaim_weights();
  return Unit{};
}

void DistributedTrainingStore::reclaim_weights() {
  if (db_.backend() == Backend::kPostgres) (void)db_.exec("VACUUM distributed_weights");
}

Result<std::optional<PublishedWeights>> DistributedTrainingStore::published_weights(
    std::int64_t run_id, bool with_weights) {
  auto statement = db_.cached(
      with_weights
          ? "SELECT learner_epoch, games, weights FROM distributed_weights WHERE run_id = ?"
          : "SELECT learner_epoch, games FROM distributed_weights WHERE run_id = ?");
  if (!statement) return statement.failure();
  (*statement)->bind(1, run_id);
  auto row = (*statement)->step();
  if (!row) return row.failure();
  if (!*row) return std::optional<PublishedWeights>();
  PublishedWeights published;
  published.learner_epoch = (*statement)->column_int(0);
  published.games = (*statement)->column_int(1);
  if (with_weights) published.weights = std::string((*statement)->column_blob(2));
  (*statement)->reset();
  return std::optional(std::move(published));
}

Result<Unit> DistributedTrainingStore::publish(const Publication& p) {
  auto transaction = Transaction::begin(db_);
  if (!transaction) return transaction.failure();
  if (auto still = still_the_learner(p.run_id, p.learner_epoch,
                                     "version " + std::to_string(p.checkpoint.games));
      !still) {
    return still;
  }
  if (!p.checkpoint.weights.empty()) {
    if (auto written = models_.write_value_checkpoint(p.progress, p.checkpoint, p.num_weights);
        !written) {
      return written;
    }
    if (p.for_workers) {
      if (auto written =
              write_weights(p.run_id, p.learner_epoch, p.checkpoint.games, p.checkpoint.weights);
          !written) {
        return written;
      }
    }
  } else if (auto updated =
                 models_.update_progress(p.progress, p.checkpoint.games, 0, p.num_weights);
             !updated) {
    return updated;
  }
  auto mark = db_.cached(
      "UPDATE distributed_games SET state = ?, learned_version = ?, learned_order = ? "
      "WHERE id = ? AND run_id = ? AND state = 'claimed' AND claimed_epoch = ?");
  if (!mark) return mark.failure();
  const auto mark_all = [&](const std::vector<std::int64_t>& ids, const char* state,
                            bool ordered) -> Result<Unit> {
    for (std::size_t i = 0; i < ids.size(); ++i) {
      (*mark)->bind_text(1, state);
      (*mark)->bind(2, p.checkpoint.games);
      if (ordered) {
        (*mark)->bind(3, static_cast<std::int64_t>(i));
      } else {
        (*mark)->bind_null(3);
      }
      (*mark)->bind(4, ids[i]);
      (*mark)->bind(5, p.run_id);
      (*mark)->bind(6, p.learner_epoch);
      if (auto ran = (*mark)->run(); !ran) return ran;
    }
    return Unit{};
  };
  if (auto done = mark_all(p.learned, "learned", true); !done) return done;
  if (auto done = mark_all(p.stale, "stale", false); !done) return done;
  if (auto done = mark_all(p.rejected, "rejected", false); !done) return done;
  // Every game named was this epoch's claim, and every claim of it is named.
  auto marked = db_.cached(
      "SELECT count(*) FROM distributed_games WHERE run_id = ? AND claimed_epoch = ? AND "
      "learned_version = ? AND state <> 'claimed'");
  if (!marked) return marked.failure();
  (*marked)->bind(1, p.run_id);
  (*marked)->bind(2, p.learner_epoch);
  (*marked)->bind(3, p.checkpoint.games);
  auto counted = (*marked)->step();
  if (!counted) return counted.failure();
  const std::int64_t named =
      static_cast<std::int64_t>(p.learned.size() + p.stale.size() + p.rejected.size());
  const std::int64_t found = *counted ? (*marked)->column_int(0) : 0;
  (*marked)->reset();
  auto open = db_.cached(
      "SELECT count(*) FROM distributed_games WHERE run_id = ? AND claimed_epoch = ? AND "
      "state = 'claimed'");
  if (!open) return open.failure();
  (*open)->bind(1, p.run_id);
  (*open)->bind(2, p.learner_epoch);
  auto open_row = (*open)->step();
  if (!open_row) return open_row.failure();
  const std::int64_t unpublished = *open_row ? (*open)->column_int(0) : 0;
  (*open)->reset();
  if (found < named || unpublished != 0) {
    return make_error(db_.where() + ": version " + std::to_string(p.checkpoint.games) + ": " +
                      std::to_string(named) + " games named, " + std::to_string(found) +
                      " of them this learner's claims, " + std::to_string(unpublished) +
                      " claims left out: not published");
  }
  auto run = db_.cached(
      "UPDATE distributed_runs SET games = ?, stale_games = stale_games + ?, "
      "rejected_games = rejected_games + ?, status = ?, updated_at = ? WHERE id = ?");
  if (!run) return run.failure();
  (*run)->bind(1, p.checkpoint.games);
  (*run)->bind(2, static_cast<std::int64_t>(p.stale.size()));
  (*run)->bind(3, static_cast<std::int64_t>(p.rejected.size()));
  (*run)->bind_text(4, p.finished ? "finished" : "running");
  (*run)->bind(5, unix_seconds());
  (*run)->bind(6, p.run_id);
  if (auto ran = (*run)->run(); !ran) return ran;
  if (auto committed = (*transaction)->commit(); !committed) return committed;
  if (p.for_workers) reclaim_weights();
  return Unit{};
}

Result<Unit> DistributedTrainingStore::set_evaluation(std::int64_t model_id, std::int64_t games,
                                                      const std::string& evaluation) {
  return models_.set_checkpoint_evaluation(model_id, games, evaluation);
}

Result<std::int64_t> DistributedTrainingStore::workers_connected(std::int64_t run_id,
                                                                 std::int64_t seconds) {
  auto statement = db_.cached(
      "SELECT count(*) FROM distributed_workers WHERE run_id = ? AND seen_at >= ? AND "
      "stopped_at IS NULL");
  if (!statement) return statement.failure();
  (*statement)->bind(1, run_id);
  (*statement)->bind(2, unix_seconds() - seconds);
  auto row = (*statement)->step();
  if (!row) return row.failure();
  const std::int64_t count = *row ? (*statement)->column_int(0) : 0;
  (*statement)->reset();
  return count;
}

Result<std::int64_t> DistributedTrainingStore::register_worker(std::int64_t run_id,
                                                               const std::string& name) {
  auto statement = db_.cached(
      "INSERT INTO distributed_workers (run_id, name, games, weights_version, started_at, "
      "seen_at) VALUES (?, ?, 0, 0, ?, ?) RETURNING id");
  if (!statement) return statement.failure();
  const std::int64_t now = unix_seconds();
  (*statement)->bind(1, run_id);
  (*statement)->bind_text(2, name);
  (*statement)->bind(3, now);
  (*statement)->bind(4, now);
  auto row = (*statement)->step();
  if (!row) return row.failure();
  if (!*row) return make_error(db_.where() + ": the worker was not registered");
  const std::int64_t id = (*statement)->column_int(0);
  (*statement)->reset();
  return id;
}

Result<bool> DistributedTrainingStore::add_game(std::int64_t run_id, const WorkerGame& g) {
  auto transaction = Transaction::begin(db_);
  if (!transaction) return transaction.failure();
  const std::int64_t now = unix_seconds();
  auto insert = db_.cached(
      "INSERT INTO distributed_games (run_id, worker_id, sequence, weights_version, plies, "
      "start, moves, state, created_at) VALUES (?, ?, ?, ?, ?, ?, ?, 'new', ?) "
      "ON CONFLICT (worker_id, sequence) DO NOTHING");
  if (!insert) return insert.failure();
  (*insert)->bind(1, run_id);
  (*insert)->bind(2, g.worker_id);
  (*insert)->bind(3, g.sequence);
  (*insert)->bind(4, g.weights_version);
  (*insert)->bind(5, g.plies);
  (*insert)->bind_text(6, g.start);
  (*insert)->bind_text(7, g.moves);
  (*insert)->bind(8, now);
  if (auto ran = (*insert)->run(); !ran) return ran.failure();
  auto seen = db_.cached(
      "UPDATE distributed_workers SET games = ?, weights_version = ?, seen_at = ? WHERE id = ?");
  if (!seen) return seen.failure();
  (*seen)->bind(1, g.sequence + 1);
  (*seen)->bind(2, g.weights_version);
  (*seen)->bind(3, now);
  (*seen)->bind(4, g.worker_id);
  if (auto ran = (*seen)->run(); !ran) return ran.failure();
  auto status = db_.cached("SELECT status FROM distributed_runs WHERE id = ?");
  if (!status) return status.failure();
  (*status)->bind(1, run_id);
  auto row = (*status)->step();
  if (!row) return row.failure();
  const bool running = *row && (*status)->column_text(0) == "running";
  (*status)->reset();
  if (auto committed = (*transaction)->commit(); !committed) return committed.failure();
  return running;
}

Result<Unit> DistributedTrainingStore::heartbeat(std::int64_t worker_id,
                                                 std::int64_t weights_version, bool stopped) {
  auto statement = db_.cached(
      "UPDATE distributed_workers SET seen_at = ?, weights_version = ?, "
      "stopped_at = CASE WHEN ? = 1 THEN ? ELSE stopped_at END WHERE id = ?");
  if (!statement) return statement.failure();
  const std::int64_t now = unix_seconds();
  (*statement)->bind(1, now);
  (*statement)->bind(2, weights_version);
  (*statement)->bind(3, stopped ? 1 : 0);
  (*statement)->bind(4, now);
  (*statement)->bind(5, worker_id);
  return (*statement)->run();
}

Result<std::optional<std::int64_t>> DistributedTrainingStore::newest_version(
    std::int64_t model_id) {
  auto statement = db_.cached("SELECT max(games) FROM value_checkpoints WHERE model_id = ?");
  if (!statement) return statement.failure();
  (*statement)->bind(1, model_id);
  auto row = (*statement)->step();
  if (!row) return row.failure();
  const std::optional<std::int64_t> version =
      *row ? (*statement)->column_optional_int(0) : std::nullopt;
  (*statement)->reset();
  return version;
}

Result<std::int64_t> DistributedTrainingStore::pending_games(std::int64_t run_id) {
  auto statement =
      db_.cached("SELECT count(*) FROM distributed_games WHERE run_id = ? AND state = 'new'");
  if (!statement) return statement.failure();
  (*statement)->bind(1, run_id);
  auto row = (*statement)->step();
  if (!row) return row.failure();
  const std::int64_t count = *row ? (*statement)->column_int(0) : 0;
  (*statement)->reset();
  return count;
}

}  // namespace tabula::store
