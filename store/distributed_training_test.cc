// Distributed training's repository on both backends (real databases): a
// game uploaded twice is kept once; claims never overlap; a learner that was
// taken over can neither claim nor publish; a version is published whole or
// not at all (its checkpoint with the marks of its games); on PostgreSQL a
// claim skips the games another transaction holds instead of waiting for them.
// Counts are read back with the backend's own client (TestDatabase).
#include "store/distributed_training.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "store/database.h"
#include "store/models.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula::store {
namespace {

using tabula::testing::TestDatabase;

// The version of `games` games of `run` (model `model_id`): its checkpoint
// with `weights`, and the claimed games `learned` marked learned into it.
Publication version_of(const DistributedRun& run, std::int64_t model_id, std::int64_t games,
                       std::string weights, std::vector<std::int64_t> learned = {}) {
  Publication p;
  p.run_id = run.id;
  p.learner_epoch = run.learner_epoch;
  p.progress.model_id = model_id;
  p.checkpoint.games = games;
  p.checkpoint.weights = std::move(weights);
  p.num_weights = 1;
  p.learned = std::move(learned);
  return p;
}

class DistributedStoreTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    auto sink = TrainingStore::open(db_.url());
    ASSERT_TRUE(sink.ok()) << sink.error();
    sink_ = std::move(sink).value();
    auto model = sink_->create_model("v", "checkers", "{}", R"({"learner":"ntuple"})");
    ASSERT_TRUE(model.ok()) << model.error();
    model_ = *model;
    auto exchange = DistributedTrainingStore::open(db_.url());
    ASSERT_TRUE(exchange.ok()) << exchange.error();
    learner_ = std::move(exchange).value();
    settings_.game = "checkers";
    settings_.hyperparams = R"({"seed":1})";
    settings_.target_games = 100;
    settings_.checkpoint_every = 10;
    settings_.max_staleness = 2;
    settings_.refresh_games = 5;
    auto run = learner_->open_run(model_.id, settings_);
    ASSERT_TRUE(run.ok()) << run.error();
    run_ = *run;
    auto worker = learner_->register_worker(run_.id, "test:1");
    ASSERT_TRUE(worker.ok()) << worker.error();
    worker_ = *worker;
  }

  void upload(int games) {
    for (int i = 0; i < games; ++i) {
      WorkerGame game{worker_, next_sequence_++, 0, "", "1,2*,3", 3};
      auto added = learner_->add_game(run_.id, game);
      ASSERT_TRUE(added.ok()) << added.error();
      EXPECT_TRUE(*added);  // the run is running
    }
  }

  static std::vector<std::int64_t> ids(const std::vector<ClaimedGame>& games) {
    std::vector<std::int64_t> out;
    for (const ClaimedGame& g : games) out.push_back(g.id);
    std::sort(out.begin(), out.end());
    return out;
  }

  Publication version(std::int64_t games, std::vector<std::int64_t> learned,
                      const DistributedRun& run) const {
    return version_of(run, model_.id, games, "weights " + std::to_string(games),
                      std::move(learned));
  }

  tabula::testing::ScratchDir dir_{"tabula_distributed_"};
  TestDatabase db_{GetParam(), dir_, "distributed.db"};
  std::unique_ptr<TrainingStore> sink_;
  ModelInfo model_;
  std::unique_ptr<DistributedTrainingStore> learner_;
  DistributedRunSettings settings_;
  DistributedRun run_;
  std::int64_t worker_ = 0;
  std::int64_t next_sequence_ = 0;
};
INSTANTIATE_TEST_SUITE_P(Backends, DistributedStoreTest,
                         ::testing::ValuesIn(tabula::testing::both_backends()),
                         tabula::testing::backend_test_name);

TEST_P(DistributedStoreTest, TheRunIsWhatTheLearnerRegisteredAndAWorkerReadsIt) {
  auto found = learner_->find_run("v");
  ASSERT_TRUE(found.ok()) << found.error();
  ASSERT_TRUE(found->has_value());
  EXPECT_EQ((*found)->settings.game, "checkers");
  EXPECT_EQ((*found)->settings.learner, "ntuple");
  EXPECT_EQ((*found)->settings.hyperparams, R"({"seed":1})");
  EXPECT_EQ((*found)->settings.checkpoint_every, 10);
  EXPECT_EQ((*found)->settings.refresh_games, 5);
  EXPECT_EQ((*found)->learner_epoch, 1);
  EXPECT_FALSE((*found)->finished);
  EXPECT_FALSE(learner_->find_run("other")->has_value());
  EXPECT_EQ(*learner_->workers_connected(run_.id, 10), 1);
  ASSERT_TRUE(learner_->heartbeat(worker_, 0, /*stopped=*/true).ok());
  EXPECT_EQ(*learner_->workers_connected(run_.id, 10), 0);
  EXPECT_FALSE(learner_->newest_version(model_.id)->has_value());
}

// A game written again (a retry after a lost connection) is one game.
TEST_P(DistributedStoreTest, AGameUploadedTwiceIsKeptOnce) {
  WorkerGame game{worker_, 0, 0, "", "1,2,3", 3};
  ASSERT_TRUE(learner_->add_game(run_.id, game).ok());
  ASSERT_TRUE(learner_->add_game(run_.id, game).ok());
  EXPECT_EQ(db_.query("SELECT count(*) FROM distributed_games"), "1");
  EXPECT_EQ(*learner_->pending_games(run_.id), 1);
  EXPECT_EQ(db_.query("SELECT games FROM distributed_workers"), "1");
}

TEST_P(DistributedStoreTest, ClaimsDoNotOverlapAndATakenOverLearnerCanNeitherClaimNorPublish) {
  upload(12);
  auto first = learner_->claim_games(run_, 4);
  auto second = learner_->claim_games(run_, 4);
  ASSERT_TRUE(first.ok() && second.ok());
  ASSERT_EQ(first->size(), 4u);
  ASSERT_EQ(second->size(), 4u);
  EXPECT_LT(ids(*first).back(), ids(*second).front());  // oldest first, each once
  EXPECT_EQ((*first)[0].moves, "1,2*,3");
  EXPECT_EQ(*learner_->pending_games(run_.id), 4);

  // A second learner takes the run over: the first one's claims are free again.
  auto other = DistributedTrainingStore::open(db_.url());
  ASSERT_TRUE(other.ok()) << other.error();
  auto taken = (*other)->open_run(model_.id, settings_);
  ASSERT_TRUE(taken.ok()) << taken.error();
  EXPECT_EQ(taken->learner_epoch, 2);
  EXPECT_EQ(*learner_->pending_games(run_.id), 12);
  EXPECT_TRUE(learner_->claim_games(run_, 4)->empty());
  auto refused = learner_->publish(version(8, ids(*first), run_));
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("another learner has taken the run over"), std::string::npos)
      << refused.error();
  EXPECT_EQ(db_.query("SELECT count(*) FROM value_checkpoints"), "0");

  auto all = (*other)->claim_games(*taken, 20);
  ASSERT_TRUE(all.ok()) << all.error();
  ASSERT_EQ(all->size(), 12u);
  const std::vector<std::int64_t> claimed = ids(*all);
  // A version that leaves a claim out is not published, nor is its checkpoint.
  std::vector<std::int64_t> most(claimed.begin(), claimed.begin() + 10);
  auto partial = (*other)->publish(version(10, most, *taken));
  ASSERT_FALSE(partial.ok());
  EXPECT_NE(partial.error().find("2 claims left out"), std::string::npos) << partial.error();
  EXPECT_EQ(db_.query("SELECT count(*) FROM value_checkpoints"), "0");
  EXPECT_EQ(db_.query("SELECT count(*) FROM distributed_games WHERE state = 'learned'"), "0");
  // Nor one that names a game it did not claim.
  Publication foreign = version(10, most, *taken);
  foreign.stale = {claimed[10], claimed[11], claimed.back() + 100};
  EXPECT_FALSE((*other)->publish(foreign).ok());

  Publication whole = version(10, most, *taken);
  whole.stale = {claimed[10]};
  whole.rejected = {claimed[11]};
  ASSERT_TRUE((*other)->publish(whole).ok());
  EXPECT_EQ(db_.query("SELECT count(*) FROM value_checkpoints WHERE games = 10"), "1");
  EXPECT_EQ(db_.query("SELECT state || ':' || count(*) FROM distributed_games "
                      "GROUP BY state ORDER BY state"),
            "learned:10");
  EXPECT_EQ(db_.rows("SELECT state, count(*) FROM distributed_games GROUP BY state "
                     "ORDER BY state")
                .size(),
            3u);
  EXPECT_EQ(db_.query("SELECT max(learned_order) FROM distributed_games WHERE state = 'learned'"),
            "9");
  EXPECT_EQ(db_.query("SELECT games || ' ' || stale_games || ' ' || rejected_games || ' ' || "
                      "status FROM distributed_runs"),
            "10 1 1 running");
  EXPECT_EQ(**learner_->newest_version(model_.id), 10);
  EXPECT_EQ(db_.query("SELECT episodes FROM models WHERE name = 'v'"), "10");

  // The last version ends the run: a worker's next game hears it.
  upload(1);
  auto last = (*other)->claim_games(*taken, 5);
  ASSERT_EQ(last->size(), 1u);
  Publication end = version(11, ids(*last), *taken);
  end.finished = true;
  ASSERT_TRUE((*other)->publish(end).ok());
  EXPECT_TRUE((*learner_->find_run("v"))->finished);
  auto after = learner_->add_game(run_.id, WorkerGame{worker_, next_sequence_++, 11, "", "1", 1});
  ASSERT_TRUE(after.ok()) << after.error();
  EXPECT_FALSE(*after);
}

// The weights for the workers: one row per run, replaced by each publication
// (between versions, or with a version), marking no game; a learner taken
// over can no longer publish them, and the new epoch starts without them.
TEST_P(DistributedStoreTest, TheWorkersWeightsAreOneRowReplacedAndFencedByTheEpoch) {
  EXPECT_FALSE(learner_->published_weights(run_.id, true)->has_value());
  upload(3);
  auto claimed = learner_->claim_games(run_, 3);
  ASSERT_TRUE(claimed.ok()) << claimed.error();
  ASSERT_TRUE(learner_->publish_weights(run_.id, run_.learner_epoch, 2, "weights 2").ok());
  ASSERT_TRUE(learner_->publish_weights(run_.id, run_.learner_epoch, 3, "weights 3").ok());
  auto name = learner_->published_weights(run_.id, /*with_weights=*/false);
  ASSERT_TRUE(name.ok() && name->has_value()) << name.error();
  EXPECT_EQ((*name)->learner_epoch, 1);
  EXPECT_EQ((*name)->games, 3);
  EXPECT_EQ((*name)->weights, "");
  EXPECT_EQ((**learner_->published_weights(run_.id, true)).weights, "weights 3");
  EXPECT_EQ(db_.query("SELECT count(*) FROM distributed_weights"), "1");
  // No game marked, no checkpoint: the games stay this epoch's claims.
  EXPECT_EQ(db_.query("SELECT count(*) FROM distributed_games WHERE state = 'claimed'"), "3");
  EXPECT_EQ(db_.query("SELECT count(*) FROM value_checkpoints"), "0");
  EXPECT_EQ(db_.query("SELECT episodes FROM models WHERE name = 'v'"), "0");

  // A version for the workers too replaces the row in its transaction.
  Publication with = version(10, ids(*claimed), run_);
  with.for_workers = true;
  ASSERT_TRUE(learner_->publish(with).ok());
  EXPECT_EQ((**learner_->published_weights(run_.id, true)).weights, "weights 10");
  EXPECT_EQ((**learner_->published_weights(run_.id, false)).games, 10);
  // One that is not leaves it as it was.
  ASSERT_TRUE(learner_->publish(version(20, {}, run_)).ok());
  EXPECT_EQ((**learner_->published_weights(run_.id, false)).games, 10);

  auto other = DistributedTrainingStore::open(db_.url());
  ASSERT_TRUE(other.ok()) << other.error();
  auto taken = (*other)->open_run(model_.id, settings_);
  ASSERT_TRUE(taken.ok()) << taken.error();
  EXPECT_FALSE((*other)->published_weights(run_.id, false)->has_value());
  auto refused = learner_->publish_weights(run_.id, run_.learner_epoch, 30, "weights 30");
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("another learner has taken the run over"), std::string::npos)
      << refused.error();
  EXPECT_EQ(db_.query("SELECT count(*) FROM distributed_weights"), "0");
  ASSERT_TRUE((*other)->publish_weights(taken->id, taken->learner_epoch, 25, "weights 25").ok());
  auto now = learner_->published_weights(run_.id, true);
  ASSERT_TRUE(now.ok() && now->has_value());
  EXPECT_EQ((*now)->learner_epoch, 2);
  EXPECT_EQ((*now)->games, 25);
  EXPECT_EQ((*now)->weights, "weights 25");
}

// PostgreSQL alone: a model and the settings of a run (not yet opened).
class DistributedStorePostgresTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto sink = TrainingStore::open(db_.url());
    ASSERT_TRUE(sink.ok()) << sink.error();
    sink_ = std::move(sink).value();
    auto model = sink_->create_model("v", "checkers", "{}", R"({"learner":"ntuple"})");
    ASSERT_TRUE(model.ok()) << model.error();
    model_ = *model;
    settings_.game = "checkers";
    settings_.checkpoint_every = 10;
  }

  tabula::testing::ScratchDir dir_{"tabula_distributed_pg_"};
  TestDatabase db_{Backend::kPostgres, dir_};
  std::unique_ptr<TrainingStore> sink_;
  ModelInfo model_;
  DistributedRunSettings settings_;
};

// Each publication replaces the row; the versions it leaves dead are
// vacuumed at once, so the table stays the size of a few rows, not of every
// publication (20 incompressible MiB written here).
TEST_F(DistributedStorePostgresTest, PublishedWeightsDoNotPileUpInTheTable) {
  auto exchange = DistributedTrainingStore::open(db_.url());
  ASSERT_TRUE(exchange.ok()) << exchange.error();
  auto run = (*exchange)->open_run(model_.id, settings_);
  ASSERT_TRUE(run.ok()) << run.error();
  std::mt19937_64 random(7);
  std::string weights(1 << 20, '\0');
  for (int i = 0; i < 20; ++i) {
    for (char& byte : weights) byte = static_cast<char>(random());
    ASSERT_TRUE((*exchange)->publish_weights(run->id, run->learner_epoch, i, weights).ok());
  }
  EXPECT_EQ((**(*exchange)->published_weights(run->id, true)).weights, weights);
  const std::int64_t bytes =
      std::stoll(db_.query("SELECT pg_total_relation_size('distributed_weights')"));
  EXPECT_LT(bytes, 4 << 20) << "the dead versions were not reclaimed";
}

// Schema step 9: the weights are compressed with lz4 (pglz took six times as
// long for the same size: the learner writes them every few hundred games).
TEST_F(DistributedStorePostgresTest, WeightsAreCompressedWithLz4) {
  auto exchange = DistributedTrainingStore::open(db_.url());
  ASSERT_TRUE(exchange.ok()) << exchange.error();
  auto run = (*exchange)->open_run(model_.id, settings_);
  ASSERT_TRUE(run.ok()) << run.error();
  std::string weights(1 << 20, '\0');  // mostly zeros, as an n-tuple network's are
  for (std::size_t i = 0; i < weights.size(); i += 97) weights[i] = static_cast<char>(i);
  ASSERT_TRUE((*exchange)->publish_weights(run->id, run->learner_epoch, 5, weights).ok());
  ASSERT_TRUE((*exchange)->publish(version_of(*run, model_.id, 10, weights)).ok());
  EXPECT_EQ(db_.query("SELECT pg_column_compression(weights) FROM distributed_weights"), "lz4");
  EXPECT_EQ(db_.query("SELECT pg_column_compression(weights) FROM value_checkpoints"), "lz4");
  EXPECT_EQ((**(*exchange)->published_weights(run->id, true)).weights, weights);
}

// FOR UPDATE SKIP LOCKED: a claim inside a transaction not yet committed holds
// its games; another connection's claim takes the next ones without waiting
// (without SKIP LOCKED it would wait for the first to commit: this test would
// hang to its timeout).
TEST_F(DistributedStorePostgresTest, AClaimSkipsTheGamesAnotherTransactionHolds) {
  auto connection = open_database(db_.url(), Access::kWrite);
  ASSERT_TRUE(connection.ok()) << connection.error();
  DistributedTrainingStore holder(**connection);
  auto run = holder.open_run(model_.id, settings_);
  ASSERT_TRUE(run.ok()) << run.error();
  auto worker = holder.register_worker(run->id, "w");
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(holder.add_game(run->id, WorkerGame{*worker, i, 0, "", "1", 1}).ok());
  }
  ASSERT_TRUE((*connection)->begin().ok());
  auto held = holder.claim_games(*run, 3);
  ASSERT_TRUE(held.ok()) << held.error();
  ASSERT_EQ(held->size(), 3u);
  auto other = DistributedTrainingStore::open(db_.url());
  ASSERT_TRUE(other.ok());
  auto next = (*other)->claim_games(*run, 6);
  ASSERT_TRUE(next.ok()) << next.error();
  std::set<std::int64_t> seen;
  for (const auto& g : *held) seen.insert(g.id);
  for (const auto& g : *next) EXPECT_TRUE(seen.insert(g.id).second) << "game " << g.id;
  EXPECT_EQ(next->size(), 3u);
  ASSERT_TRUE((*connection)->commit().ok());
  EXPECT_EQ(db_.query("SELECT count(*) FROM distributed_games WHERE state = 'claimed'"), "6");
}

// A worker's upload not yet committed holds KEY SHARE on its run's row (the
// foreign key); the learner's publications lock the same row against other
// learners and must not wait for it. With FOR UPDATE they would: the learner
// here gives up after lock_timeout and the test fails.
TEST_F(DistributedStorePostgresTest, APublicationDoesNotWaitForAWorkersUpload) {
  auto learner_connection = open_database(db_.url(), Access::kWrite);
  ASSERT_TRUE(learner_connection.ok()) << learner_connection.error();
  ASSERT_TRUE((*learner_connection)->exec("SET lock_timeout = '2s'").ok());
  DistributedTrainingStore learner(**learner_connection);
  auto run = learner.open_run(model_.id, settings_);
  ASSERT_TRUE(run.ok()) << run.error();
  auto worker = learner.register_worker(run->id, "w");
  ASSERT_TRUE(worker.ok()) << worker.error();

  auto worker_connection = open_database(db_.url(), Access::kWrite);
  ASSERT_TRUE(worker_connection.ok()) << worker_connection.error();
  ASSERT_TRUE((*worker_connection)->begin().ok());
  const std::string upload =
      "INSERT INTO distributed_games (run_id, worker_id, sequence, weights_version, plies, "
      "start, moves, state, created_at) VALUES (" +
      std::to_string(run->id) + ", " + std::to_string(*worker) + ", 0, 0, 1, '', '1', 'new', 0)";
  ASSERT_TRUE((*worker_connection)->exec(upload).ok());

  auto published = learner.publish_weights(run->id, run->learner_epoch, 5, "weights 5");
  EXPECT_TRUE(published.ok()) << published.error();
  auto kept = learner.publish(version_of(*run, model_.id, 10, "weights 10"));
  EXPECT_TRUE(kept.ok()) << kept.error();
  auto taken_over = learner.open_run(model_.id, settings_);
  EXPECT_TRUE(taken_over.ok()) << taken_over.error();

  ASSERT_TRUE((*worker_connection)->commit().ok());
  EXPECT_EQ(db_.query("SELECT count(*) FROM distributed_games"), "1");
  EXPECT_EQ(db_.query("SELECT games FROM value_checkpoints"), "10");
}

}  // namespace
}  // namespace tabula::store
