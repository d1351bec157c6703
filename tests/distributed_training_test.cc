// Distributed training through the real binary on a real PostgreSQL (the
// ctest run's server; a private one for the restart): `tabula train --role
// learner` and `--role worker` processes, killed with SIGKILL mid-run and
// started again. What must hold, read back with psql:
//  - every game of a version is learned exactly once: each version's count of
//    games learned into it is the difference of the versions, and replaying the
//    learned games in the order the learner recorded, from version 0's weights,
//    gives the last version's weights bit for bit (a game learned twice or one
//    lost from the weights would change them);
//  - a worker killed loses at most the game it was playing (its games are
//    numbered without a gap); the learner killed resumes from its last version;
//  - games played with weights past --max-staleness are ignored and counted;
//  - PostgreSQL restarting pauses everyone and they go on.
#include <libpq-fe.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <thread>

#include <nlohmann/json.hpp>

#include "engine/distributed_training.h"
#include "engine/registry.h"
#include "store/models.h"
#include "tests/postgres_server.h"
#include "tests/process.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula {
namespace {

using store::Backend;
using testing::spawn_process;
using testing::tabula_binary;
using testing::TestDatabase;
using testing::wait_exit;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void sigkill(pid_t pid) {
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status));
}

// Polls the database on one libpq connection of its own (psql for each look
// would be slower than the run); the value of `sql` (a count), -1 on failure.
class Watcher {
 public:
  explicit Watcher(const std::string& url) : connection_(PQconnectdb(url.c_str())) {}
  ~Watcher() { PQfinish(connection_); }
  std::int64_t value(const char* sql) {
    if (PQstatus(connection_) != CONNECTION_OK) PQreset(connection_);
    PGresult* result = PQexec(connection_, sql);
    std::int64_t v = -1;
    if (PQresultStatus(result) == PGRES_TUPLES_OK && PQntuples(result) == 1 &&
        !PQgetisnull(result, 0, 0)) {
      v = std::stoll(PQgetvalue(result, 0, 0));
    }
    PQclear(result);
    return v;
  }
  // Waits up to `seconds` for `sql` to reach `at_least`.
  bool wait_for(const char* sql, std::int64_t at_least, double seconds = 30) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < deadline) {
      if (value(sql) >= at_least) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

 private:
  PGconn* connection_;
};

// Column `column` of a row of TestDatabase::rows (SQLite's type tag dropped).
std::string field(const TestDatabase& db, const std::string& row, int column) {
  std::size_t at = 0;
  for (int c = 0; c < column; ++c) at = row.find('|', at) + 1;
  std::string value = row.substr(at, row.find('|', at) - at);
  return db.sqlite() && !value.empty() ? value.substr(1) : value;
}

constexpr const char* kNewestVersion = "SELECT coalesce(max(games), -1) FROM value_checkpoints";

class DistributedTrainingTest : public ::testing::Test {
 protected:
  std::vector<std::string> learner_args(const std::string& url, std::int64_t games,
                                        std::vector<std::string> extra = {},
                                        int checkpoint_every = 100) const {
    std::vector<std::string> args = {"train",
                                     "--role",
                                     "learner",
                                     "--game",
                                     "checkers",
                                     "--model",
                                     "v",
                                     "--episodes",
                                     std::to_string(games),
                                     "--checkpoint-every",
                                     std::to_string(checkpoint_every),
                                     "--eval-pairs",
                                     "0",
                                     "--seed",
                                     "5",
                                     "--db",
                                     url,
                                     "--json"};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
  std::vector<std::string> worker_args(const std::string& url, const std::string& name,
                                       std::vector<std::string> extra = {}) const {
    std::vector<std::string> args = {"train", "--role", "worker", "--model",       "v",
                                     "--db",  url,      "--json", "--worker-name", name};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
  std::string path(const std::string& name) const { return dir_.file(name); }
  pid_t spawn(const std::vector<std::string>& args, const std::string& name) {
    const pid_t pid =
        spawn_process(tabula_binary(), args, path(name + ".out"), path(name + ".err"));
    spawned_.push_back(pid);
    return pid;
  }
  // None outlives a failed test.
  void TearDown() override {
    for (pid_t pid : spawned_) {
      if (waitpid(pid, nullptr, WNOHANG) == 0) {
        kill(pid, SIGKILL);
        waitpid(pid, nullptr, 0);
      }
    }
  }
  // What process `name` printed: its JSON summary.
  nlohmann::json summary(const std::string& name) const {
    const auto j = nlohmann::json::parse(read_file(path(name + ".out")), nullptr, false);
    EXPECT_TRUE(j.is_object()) << name << ": " << read_file(path(name + ".err"));
    return j;
  }
  int exit_code(pid_t pid, const std::string& name, double seconds = 60) const {
    const int code = wait_exit(pid, seconds);
    EXPECT_EQ(code, 0) << name << ": " << read_file(path(name + ".err"));
    return code;
  }

  // Each version holds exactly the games learned into it, and replaying
  // every learned game in the learner's order from version 0 gives the last
  // version's weights bit for bit.
  void expect_every_game_learned_once(const TestDatabase& db, std::int64_t games) {
    EXPECT_EQ(db.query("SELECT count(*) FROM distributed_games WHERE state = 'learned'"),
              std::to_string(games));
    EXPECT_EQ(db.query("SELECT count(*) FROM distributed_games WHERE state = 'claimed'"), "0");
    const auto versions = db.rows(
        "SELECT c.games, (SELECT count(*) FROM distributed_games g WHERE g.state = 'learned' "
        "AND g.learned_version = c.games) FROM value_checkpoints c ORDER BY c.games");
    ASSERT_FALSE(versions.empty());
    std::int64_t previous = 0;
    for (const std::string& row : versions) {
      const std::int64_t version = std::stoll(field(db, row, 0));
      const std::int64_t learned = std::stoll(field(db, row, 1));
      EXPECT_EQ(learned, version - previous) << "version " << version;
      previous = version;
    }
    EXPECT_EQ(previous, games);

    auto models = store::ModelLibrary::open(db.url());
    ASSERT_TRUE(models.ok()) << models.error();
    auto model = (*models)->find_model("v");
    ASSERT_TRUE(model.ok() && model->has_value());
    auto first = (*models)->load_value_checkpoint((*model)->id, 0);
    auto last = (*models)->load_value_checkpoint((*model)->id, games);
    ASSERT_TRUE(first.ok() && first->has_value() && last.ok() && last->has_value());
    auto settings =
        parse_distributed_settings(db.query("SELECT hyperparams FROM distributed_runs"));
    ASSERT_TRUE(settings.ok()) << settings.error();
    auto game = make_game("checkers");
    ASSERT_TRUE(game.ok());
    ValueTrainerConfig config;
    config.params = settings->learner;
    config.seed = settings->seed;
    auto trainer = (*game)->make_value_trainer(config);
    ASSERT_TRUE(trainer.ok());
    auto net = NTupleNetwork::deserialize((*first)->weights);
    ASSERT_TRUE(net.ok()) << net.error();
    const auto rows = db.rows(
        "SELECT start, moves FROM distributed_games WHERE state = 'learned' "
        "ORDER BY learned_version, learned_order");
    ASSERT_EQ(static_cast<std::int64_t>(rows.size()), games);
    std::int64_t number = 0;
    for (const std::string& row : rows) {
      auto record = decode_moves(field(db, row, 1));
      ASSERT_TRUE(record.ok()) << record.error();
      record->start = field(db, row, 0);
      ASSERT_TRUE((*trainer)->learn_game(*net, *record, number++).ok());
    }
    EXPECT_TRUE(net->serialize() == (*last)->weights)
        << "the last version is not its games learned once each, in order";
  }

  testing::ScratchDir dir_{"tabula_distributed_cli_"};
  std::vector<pid_t> spawned_;
};

// Two workers and a learner, 2,000 games; one worker killed mid-run, the
// learner killed after a few versions and started again, a third worker
// started late.
TEST_F(DistributedTrainingTest, EveryGameIsLearnedOnceThroughAWorkerKillAndALearnerKill) {
  const TestDatabase db(Backend::kPostgres, dir_, "kills");
  Watcher watch(db.url());
  const pid_t learner = spawn(learner_args(db.url(), 2000), "learner");
  const pid_t a = spawn(worker_args(db.url(), "a"), "a");
  const pid_t b = spawn(worker_args(db.url(), "b"), "b");
  ASSERT_TRUE(
      watch.wait_for("SELECT coalesce(max(games), 0) FROM distributed_workers "
                     "WHERE name = 'a'",
                     50));
  sigkill(a);
  ASSERT_TRUE(watch.wait_for(kNewestVersion, 300));
  sigkill(learner);
  const std::int64_t killed_at = watch.value(kNewestVersion);
  ASSERT_LT(killed_at, 2000) << "the run ended before the learner was killed";
  EXPECT_EQ(killed_at % 100, 0);
  EXPECT_EQ(db.query("SELECT status FROM distributed_runs"), "running");
  // Worker b goes on while no learner runs, as far as the staleness bound.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const pid_t c = spawn(worker_args(db.url(), "c"), "c");
  const pid_t again = spawn(learner_args(db.url(), 2000), "again");
  ASSERT_EQ(exit_code(again, "again"), 0);
  ASSERT_EQ(exit_code(b, "b", 30), 0);
  ASSERT_EQ(exit_code(c, "c", 30), 0);

  const auto resumed = summary("again");
  EXPECT_EQ(resumed["resumed"], true);
  EXPECT_EQ(resumed["episodes_before"], killed_at);
  EXPECT_EQ(resumed["episodes"], 2000);
  EXPECT_EQ(summary("b")["finished"], true);
  EXPECT_EQ(summary("c")["finished"], true);
  EXPECT_EQ(db.query("SELECT status || ' ' || games || ' ' || learner_epoch FROM distributed_runs"),
            "finished 2000 2");
  EXPECT_EQ(db.query("SELECT episodes FROM models WHERE name = 'v'"), "2000");
  // The workers' weights are the second learner's (the first one's were taken
  // down when it took over).
  EXPECT_EQ(db.query("SELECT learner_epoch || ' ' || games FROM distributed_weights"), "2 2000");
  // Games the first learner had claimed and not published were learned by
  // the second (its epoch).
  EXPECT_NE(db.query("SELECT count(*) FROM distributed_games WHERE claimed_epoch = 2"), "0");
  // The killed worker lost no game it had finished: its games are numbered
  // 0..n-1, and its count (written with each game) is n.
  EXPECT_EQ(db.query("SELECT count(*) = max(sequence) + 1 FROM distributed_games g JOIN "
                     "distributed_workers w ON w.id = g.worker_id WHERE w.name = 'a'"),
            "t");
  EXPECT_EQ(db.query("SELECT w.games = count(*) FROM distributed_games g JOIN "
                     "distributed_workers w ON w.id = g.worker_id WHERE w.name = 'a' "
                     "GROUP BY w.games"),
            "t");
  // Three workers played; none is counted as connected once they stopped.
  EXPECT_EQ(db.query("SELECT count(*) FROM distributed_workers"), "3");
  EXPECT_EQ(db.query("SELECT count(*) FROM distributed_workers WHERE stopped_at IS NULL"), "1");
  expect_every_game_learned_once(db, 2000);
}

// A worker that never looks for new weights plays with an old version: once
// it is more than --max-staleness versions old the learner ignores its games
// and counts them, and learns only the others.
TEST_F(DistributedTrainingTest, GamesPlayedWithTooOldWeightsAreIgnoredAndCounted) {
  const TestDatabase db(Backend::kPostgres, dir_, "stale");
  const pid_t learner = spawn(learner_args(db.url(), 600, {"--max-staleness", "1"}, 50), "learner");
  const pid_t fresh = spawn(worker_args(db.url(), "fresh", {"--refresh-games", "1"}), "fresh");
  const pid_t frozen =
      spawn(worker_args(db.url(), "frozen", {"--refresh-games", "1000000"}), "frozen");
  ASSERT_EQ(exit_code(learner, "learner"), 0);
  ASSERT_EQ(exit_code(fresh, "fresh", 30), 0);
  ASSERT_EQ(exit_code(frozen, "frozen", 30), 0);
  const auto report = summary("learner");
  EXPECT_EQ(report["episodes"], 600);
  const std::string stale =
      db.query("SELECT count(*) FROM distributed_games WHERE state = 'stale'");
  EXPECT_GT(std::stoll(stale), 0);
  EXPECT_EQ(report["stale_games"].dump(), stale);
  EXPECT_EQ(db.query("SELECT stale_games FROM distributed_runs"), stale);
  EXPECT_EQ(db.query("SELECT count(DISTINCT g.weights_version) FROM distributed_games g JOIN "
                     "distributed_workers w ON w.id = g.worker_id WHERE w.name = 'frozen'"),
            "1");
  // Judged against the version before the one it went into (50 games each):
  // a stale game was more than one version behind it, a learned one not.
  EXPECT_EQ(db.query("SELECT count(*) FROM distributed_games WHERE state = 'stale' AND "
                     "weights_version >= learned_version - 100"),
            "0");
  EXPECT_EQ(db.query("SELECT count(*) FROM distributed_games WHERE state = 'learned' AND "
                     "weights_version < learned_version - 100"),
            "0");
  expect_every_game_learned_once(db, 600);
}

// --publish-every: the workers play with weights published every 25 games
// between the versions of 100 (one row, replaced), and no more checkpoints
// are kept than the versions; every game is still learned once.
TEST_F(DistributedTrainingTest, WorkersPlayWithWeightsPublishedBetweenTheVersions) {
  const TestDatabase db(Backend::kPostgres, dir_, "publish");
  const pid_t learner = spawn(learner_args(db.url(), 600, {"--publish-every", "25"}), "learner");
  const pid_t a = spawn(worker_args(db.url(), "a", {"--refresh-games", "5"}), "a");
  const pid_t b = spawn(worker_args(db.url(), "b", {"--refresh-games", "5"}), "b");
  ASSERT_EQ(exit_code(learner, "learner"), 0);
  ASSERT_EQ(exit_code(a, "a", 30), 0);
  ASSERT_EQ(exit_code(b, "b", 30), 0);
  const auto report = summary("learner");
  EXPECT_EQ(report["episodes"], 600);
  EXPECT_EQ(report["versions"], 7);       // 0, 100, ..., 600
  EXPECT_EQ(report["publications"], 25);  // 0, 25, ..., 600
  EXPECT_EQ(db.query("SELECT count(*) FROM value_checkpoints"), "7");
  EXPECT_EQ(db.query("SELECT count(*) || ' ' || min(games) FROM distributed_weights"), "1 600");
  // Games were played with the weights between the versions, and only with
  // published ones.
  EXPECT_NE(db.query("SELECT count(*) FROM distributed_games WHERE weights_version % 100 <> 0"),
            "0");
  EXPECT_EQ(db.query("SELECT count(*) FROM distributed_games WHERE weights_version % 25 <> 0"),
            "0");
  EXPECT_GT(summary("a")["versions"].get<int>() + summary("b")["versions"].get<int>(), 7);
  expect_every_game_learned_once(db, 600);
}

// --workers-learn (on by default): each worker also learns its own games
// into its copy of the weights (its policy); the model is still the
// learner's, each game learned once, and the setting reaches the workers
// through the run. With --workers-learn 0 they learn nothing.
TEST_F(DistributedTrainingTest, WorkersThatLearnTheirOwnGamesLeaveTheModelTheLearners) {
  const TestDatabase db(Backend::kPostgres, dir_, "workers_learn");
  const pid_t learner = spawn(learner_args(db.url(), 400, {"--publish-every", "50"}), "learner");
  const pid_t a = spawn(worker_args(db.url(), "a"), "a");
  const pid_t b = spawn(worker_args(db.url(), "b"), "b");
  ASSERT_EQ(exit_code(learner, "learner"), 0);
  ASSERT_EQ(exit_code(a, "a", 30), 0);
  ASSERT_EQ(exit_code(b, "b", 30), 0);
  EXPECT_EQ(summary("learner")["episodes"], 400);
  int played = 0;
  for (const char* name : {"a", "b"}) {
    const auto worker = summary(name);
    EXPECT_EQ(worker["learned"], worker["games"]) << name;
    played += worker["games"].get<int>();
  }
  EXPECT_GE(played, 400);
  EXPECT_TRUE(workers_learn(db.query("SELECT hyperparams FROM distributed_runs")));
  expect_every_game_learned_once(db, 400);

  const TestDatabase off(Backend::kPostgres, dir_, "workers_do_not_learn");
  const pid_t plain =
      spawn(learner_args(off.url(), 200, {"--workers-learn", "0"}), "plain_learner");
  const pid_t c = spawn(worker_args(off.url(), "c"), "c");
  ASSERT_EQ(exit_code(plain, "plain_learner"), 0);
  ASSERT_EQ(exit_code(c, "c", 30), 0);
  EXPECT_EQ(summary("c")["learned"], 0);
  EXPECT_FALSE(workers_learn(off.query("SELECT hyperparams FROM distributed_runs")));
  expect_every_game_learned_once(off, 200);
}

// One machine, one SQLite file: the learner and two workers take turns at
// its one writer's lock, and the accounting is the same.
TEST_F(DistributedTrainingTest, OnOneSqliteFileEveryGameIsLearnedOnceToo) {
  const TestDatabase db(Backend::kSqlite, dir_, "one.db");
  const pid_t learner = spawn(learner_args(db.url(), 1000), "learner");
  const pid_t a = spawn(worker_args(db.url(), "a"), "a");
  const pid_t b = spawn(worker_args(db.url(), "b"), "b");
  ASSERT_EQ(exit_code(learner, "learner"), 0);
  ASSERT_EQ(exit_code(a, "a", 30), 0);
  ASSERT_EQ(exit_code(b, "b", 30), 0);
  EXPECT_EQ(summary("learner")["episodes"], 1000);
  EXPECT_EQ(db.integrity(), "ok");
  expect_every_game_learned_once(db, 1000);
}

// A worker takes everything but --db and --model from the learner's run;
// the learner learns value models only; the roles' flags need a role.
TEST_F(DistributedTrainingTest, FlagsThatDoNotFitTheRoleAreUsageErrors) {
  const std::string db = dir_.file("usage.db");
  const auto refused = [&](std::vector<std::string> args, const std::string& says) {
    const auto result = testing::run_process(tabula_binary(), args);
    EXPECT_EQ(result.exit_code, 2) << result.err;
    EXPECT_NE(result.err.find(says), std::string::npos) << result.err;
  };
  refused({"train", "--role", "worker", "--model", "v", "--db", db, "--game", "checkers"},
          "--game: a worker takes the game and the settings from the learner's run");
  refused({"train", "--role", "worker", "--model", "v", "--db", db, "--alpha", "0.1"}, "--alpha");
  refused({"train", "--role", "learner", "--game", "checkers", "--model", "v", "--db", db,
           "--learner", "table"},
          "distributed training learns value models");
  refused({"train", "--role", "learner", "--game", "checkers", "--model", "v", "--db", db,
           "--max-staleness", "-1"},
          "--max-staleness must be >= 0");
  refused({"train", "--game", "checkers", "--model", "v", "--db", db, "--refresh-games", "5"},
          "--refresh-games is a flag of --role learner or worker");
  refused({"train", "--game", "checkers", "--model", "v", "--db", db, "--publish-every", "5"},
          "--publish-every is a flag of --role learner or worker");
  refused({"train", "--role", "learner", "--game", "checkers", "--model", "v", "--db", db,
           "--publish-every", "-1"},
          "--publish-every must be >= 0");
  refused({"train", "--role", "worker", "--model", "v", "--db", db, "--publish-every", "5"},
          "--publish-every: a worker takes the game and the settings from the learner's run");
  refused({"train", "--model", "v", "--db", db}, "--game is required");
  refused({"train", "--role", "boss", "--model", "v", "--db", db}, "--role");
}

// PostgreSQL stopped (as a crash would) and started again under a learner and
// two workers: they wait, reconnect and finish, and the accounting holds.
TEST_F(DistributedTrainingTest, APostgresRestartPausesEveryoneAndTheyGoOn) {
  auto server = testing::PostgresServer::start_new();
  ASSERT_TRUE(server.ok()) << server.error();
  auto url = (*server)->create_database();
  ASSERT_TRUE(url.ok()) << url.error();
  const TestDatabase db(*url);
  const pid_t learner = spawn(learner_args(*url, 2000), "learner");
  const pid_t a = spawn(worker_args(*url, "a"), "a");
  const pid_t b = spawn(worker_args(*url, "b"), "b");
  {
    Watcher watch(*url);
    ASSERT_TRUE(watch.wait_for(kNewestVersion, 200));
  }
  ASSERT_TRUE((*server)->stop(/*immediate=*/true).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ASSERT_TRUE((*server)->start().ok());
  ASSERT_EQ(exit_code(learner, "learner"), 0);
  ASSERT_EQ(exit_code(a, "a", 30), 0);
  ASSERT_EQ(exit_code(b, "b", 30), 0);
  const auto report = summary("learner");
  EXPECT_EQ(report["episodes"], 2000);
  EXPECT_GE(report["reconnects"].get<int>(), 1);
  EXPECT_GE(summary("a")["reconnects"].get<int>() + summary("b")["reconnects"].get<int>(), 1);
  expect_every_game_learned_once(db, 2000);
}

}  // namespace
}  // namespace tabula
