// The training page's feed (server/training_feed.h) end to end: a real
// `tabula serve`, real `tabula train` processes writing into its database (a
// distributed run on PostgreSQL: a learner and two workers; a single process
// on SQLite), and clients subscribed over real WebSockets. What is checked is
// what a subscriber hears, against what the database holds afterwards (read
// with psql or SQLite, not through the store): the games growing, the
// workers, the weights versions as they are published, a curve point for
// every evaluated checkpoint, a killed trainer shown stalled, an unsubscribed
// client told nothing.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "server/ws_client.h"
#include "tests/process.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula::server {
namespace {

using nlohmann::json;
using tabula::testing::ScratchDir;
using tabula::testing::TestDatabase;
using SteadyClock = std::chrono::steady_clock;

// `tabula ARGS` in the background, its output to `log`.
class TrainingFeedTest : public ::testing::Test {
 protected:
  void start_server(const std::string& db) {
    auto served = tabula::testing::spawn_server(tabula::testing::tabula_binary(),
                                                {"serve", "--db", db, "--port", "0", "--no-train"},
                                                "", {}, scratch_.file("serve.log"));
    ASSERT_GT(served.port, 0) << served.output;
    server_ = served.pid;
    port_ = served.port;
  }
  void TearDown() override {
    for (pid_t pid : spawned_) {
      if (::waitpid(pid, nullptr, WNOHANG) == 0) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, nullptr, 0);
      }
    }
    if (server_ > 0) {
      ::kill(server_, SIGTERM);
      tabula::testing::wait_exit(server_, 15);
    }
  }
  pid_t spawn(const std::vector<std::string>& args, const std::string& name) {
    spawned_.push_back(tabula::testing::spawn_process(tabula::testing::tabula_binary(), args,
                                                      scratch_.file(name + ".log")));
    return spawned_.back();
  }
  // The run of `model` in a training message, null when it has none.
  static json run_of(const json& message, const std::string& model) {
    for (const json& run : message.at("runs")) {
      if (run.at("model") == model) return run;
    }
    return nullptr;
  }
  // Reads training messages until `model`'s run satisfies `done` (or the
  // deadline); every run of `model` heard, in order.
  static std::vector<json> follow(WsClient& client, const std::string& model, double seconds,
                                  const std::function<bool(const json&)>& done) {
    std::vector<json> heard;
    const auto deadline = SteadyClock::now() + std::chrono::duration<double>(seconds);
    while (SteadyClock::now() < deadline) {
      const json message = client.receive_type("training");
      json run = run_of(message, model);
      if (run.is_null()) continue;
      heard.push_back(run);
      if (done(run)) break;
    }
    return heard;
  }

  ScratchDir scratch_{"tabula_training_feed_"};
  pid_t server_ = -1;
  unsigned short port_ = 0;
  std::vector<pid_t> spawned_;
};

TEST_F(TrainingFeedTest, ADistributedRunIsPushedWithItsWorkersVersionsAndCurve) {
  TestDatabase db(store::Backend::kPostgres, scratch_);
  start_server(db.url());
  WsClient watcher(port_, 60);
  const json first = watcher.request({{"type", "subscribe"}, {"training", true}});
  ASSERT_EQ(first["type"], "training") << first.dump();
  EXPECT_TRUE(first["runs"].empty()) << first.dump();

  constexpr int kGames = 6000, kEvery = 1000;
  const pid_t learner = spawn({"train",
                               "--role",
                               "learner",
                               "--game",
                               "checkers",
                               "--model",
                               "v",
                               "--episodes",
                               std::to_string(kGames),
                               "--checkpoint-every",
                               std::to_string(kEvery),
                               "--eval-pairs",
                               "1",
                               "--eval-depth",
                               "1",
                               "--openings",
                               "",
                               "--seed",
                               "3",
                               "--db",
                               db.url()},
                              "learner");
  std::vector<pid_t> workers;
  for (const char* name : {"w1", "w2"}) {
    workers.push_back(spawn(
        {"train", "--role", "worker", "--model", "v", "--db", db.url(), "--worker-name", name},
        name));
  }
  const auto heard = follow(watcher, "v", 150, [](const json& run) {
    return run["status"] == "finished" && run["curve"].size() == kGames / kEvery + 1;
  });
  ASSERT_FALSE(heard.empty());
  EXPECT_EQ(tabula::testing::wait_exit(learner, 60), 0);
  for (pid_t worker : workers) EXPECT_EQ(tabula::testing::wait_exit(worker, 60), 0);

  std::int64_t games = 0, version = 0, most_workers = 0;
  std::set<std::int64_t> versions, game_counts;
  bool rated = false;
  for (const json& run : heard) {
    EXPECT_EQ(run["mode"], "distributed");
    EXPECT_EQ(run["learner"], "ntuple");
    EXPECT_EQ(run["target"], kGames);
    EXPECT_GE(run["games"].get<std::int64_t>(), games) << "the games went back";
    EXPECT_GE(run["weights_version"].get<std::int64_t>(), version) << "a version went back";
    games = run["games"];
    version = run["weights_version"];
    versions.insert(version);
    if (run["status"] == "running") game_counts.insert(games);
    most_workers = std::max(most_workers, run["workers"].get<std::int64_t>());
    rated = rated || (run["status"] == "running" && run["games_per_second"].get<double>() > 0);
  }
  EXPECT_EQ(most_workers, 2) << "both workers were never seen at once";
  EXPECT_TRUE(rated) << "no running message had a rate";
  EXPECT_GE(versions.size(), 4u) << "versions were not pushed as they were published";
  EXPECT_GE(game_counts.size(), 4u) << "the games were not pushed as they were learned";
  // The last run heard is the database's: every evaluated version a point,
  // each with its stored scores.
  const json& last = heard.back();
  EXPECT_EQ(last["status"], "finished");
  EXPECT_EQ(last["games"], kGames);
  EXPECT_EQ(last["weights_version"], kGames);
  const auto stored = db.rows(
      "SELECT games, evaluation FROM value_checkpoints WHERE evaluation LIKE '%\"vs\"%' "
      "ORDER BY games");
  ASSERT_EQ(last["curve"].size(), stored.size());
  for (std::size_t i = 0; i < stored.size(); ++i) {
    const auto bar = stored[i].find('|');
    const json evaluation = json::parse(stored[i].substr(bar + 1));
    const json& point = last["curve"][i];
    EXPECT_EQ(std::to_string(point["games"].get<std::int64_t>()), stored[i].substr(0, bar));
    ASSERT_EQ(point["vs"].size(), evaluation["vs"].size());
    for (const auto& [opponent, result] : evaluation["vs"].items()) {
      EXPECT_DOUBLE_EQ(point["vs"][opponent].get<double>(), result["score"].get<double>());
    }
  }
}

TEST_F(TrainingFeedTest, AKilledTrainerIsStalledAndAnUnsubscribedClientHearsNothing) {
  TestDatabase db(store::Backend::kSqlite, scratch_);
  start_server(db.url());
  WsClient watcher(port_, 30), leaver(port_, 30);
  ASSERT_EQ(watcher.request({{"type", "subscribe"}, {"training", true}})["type"], "training");
  ASSERT_EQ(leaver.request({{"type", "subscribe"}, {"training", true}})["type"], "training");
  EXPECT_EQ(leaver.request({{"type", "unsubscribe"}, {"training", true}})["type"], "ok");

  const pid_t trainer = spawn({"train", "--game", "checkers", "--learner", "ntuple", "--model", "s",
                               "--episodes", "10000000", "--checkpoint-every", "1000000",
                               "--eval-pairs", "0", "--openings", "", "--db", db.url()},
                              "trainer");
  const auto running = follow(watcher, "s", 60, [](const json& run) {
    return run["status"] == "running" && run["games"].get<std::int64_t>() > 0 &&
           run["games_per_second"].get<double>() > 0;
  });
  ASSERT_FALSE(running.empty());
  ASSERT_EQ(running.back()["status"], "running") << running.back().dump();
  EXPECT_EQ(running.back()["mode"], "single");
  ASSERT_EQ(::kill(trainer, SIGKILL), 0);
  ::waitpid(trainer, nullptr, 0);
  // Its last report stands; after 10 s without another it is stalled, at no rate.
  const auto after =
      follow(watcher, "s", 20, [](const json& run) { return run["status"] == "stalled"; });
  ASSERT_FALSE(after.empty());
  EXPECT_EQ(after.back()["status"], "stalled");
  EXPECT_EQ(after.back()["games_per_second"], 0.0);
  EXPECT_GE(after.back()["games"], running.back()["games"]);
  EXPECT_EQ(after.back()["games"].get<std::int64_t>(),
            std::stoll(db.query("SELECT games FROM training_live")));

  // The client that unsubscribed heard none of it: its next frame is the
  // answer to its next request.
  leaver.send({{"type", "list_games"}, {"id", 9}});
  const json next = leaver.receive();
  EXPECT_EQ(next["type"], "game_list") << next.dump().substr(0, 300);
}

}  // namespace
}  // namespace tabula::server
