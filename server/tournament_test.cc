// Tournaments end to end: the real server on a loopback port with a real
// SQLite file, bots as WebSocket clients (threads of the test, each with its
// own connection, speaking protocol v1 as an outside bot would). The bots'
// behaviour is the ground truth: a bot that never answers can only lose on
// time, one that sends an illegal move only by illegal_move, one that leaves
// only by disconnect; every pairing of the schedule ends with one result.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <map>
#include <set>
#include <thread>

#include "server/accounts.h"
#include "server/server.h"
#include "server/test_bot.h"
#include "server/test_server.h"
#include "server/ws_client.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula::server {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

ServerOptions options_for(const std::string& db) {
  ServerOptions options = loopback_options(db);
  options.disconnect_grace = 0.5;
  return options;
}

json create_request(const std::string& name, const std::string& game,
                    const std::vector<std::string>& entrants) {
  return {{"type", "create_tournament"}, {"name", name},         {"game", game},
          {"format", "round_robin"},     {"entrants", entrants}, {"games_per_pair", 2},
          {"move_time_ms", 400},         {"concurrency", 8},     {"seed", 3}};
}

// The tournaments whose records matter, on both backends.
class TournamentOnBothTest : public ::testing::TestWithParam<store::Backend> {
 protected:
  testing::ScratchDir dir_{"tabula-tournament-"};
  testing::TestDatabase database_{GetParam(), dir_, "t.db"};
};
INSTANTIATE_TEST_SUITE_P(Backends, TournamentOnBothTest,
                         ::testing::ValuesIn(testing::both_backends()), testing::backend_test_name);

// Polls the tournament until it has finished (or the deadline passes).
json wait_finished(WsClient& client, const std::string& name, std::chrono::seconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  json t;
  while (std::chrono::steady_clock::now() < deadline) {
    t = client.request({{"type", "tournament"}, {"name", name}});
    if (t["status"] == "finished" || t["status"] == "cancelled") return t;
    std::this_thread::sleep_for(50ms);
  }
  return t;
}

// Every game of every pairing, with the pairing's names.
std::vector<json> all_games(const json& t) {
  std::vector<json> games;
  for (const auto& round : t["schedule"]) {
    for (const auto& pairing : round["pairings"]) {
      for (const auto& game : pairing["games"]) games.push_back(game);
    }
  }
  return games;
}

TEST(Tournament, OnlyAdminsRunTournamentsAndBotsMoveOnlyInTheirOwnGames) {
  testing::ScratchDir dir("tabula-tournament-");
  const std::string db = dir.file("t.db");
  const Accounts accounts = make_accounts(db, {"alpha", "beta", "gamma"});
  auto server = start(options_for(db));

  WsClient anonymous(server->port());
  const json refused = anonymous.request(create_request("t1", "tictactoe", {"alpha", "beta"}));
  EXPECT_EQ(refused["code"], "unauthorized") << refused;
  WsClient bot(server->port());
  const json bot_welcome = hello_with(bot, accounts.bot_tokens.at("gamma"));
  EXPECT_EQ(bot_welcome["bot"], true);
  EXPECT_EQ(bot_welcome["admin"], false);
  EXPECT_EQ(bot.request(create_request("t1", "tictactoe", {"alpha", "beta"}))["code"],
            "unauthorized");

  WsClient admin(server->port());
  const json admin_welcome = hello_with(admin, accounts.admin_token);
  EXPECT_EQ(admin_welcome["admin"], true);
  const json created = admin.request(create_request("t1", "tictactoe", {"alpha", "beta"}));
  ASSERT_EQ(created["type"], "tournament") << created;
  EXPECT_EQ(created["status"], "created");
  EXPECT_EQ(created["games_total"], 2);
  EXPECT_EQ(admin.request(create_request("t1", "tictactoe", {"alpha", "beta"}))["code"],
            "already_exists");
  EXPECT_EQ(admin.request(create_request("t2", "tictactoe", {"alpha", "nobody"}))["code"],
            "not_found");
  for (const char* type : {"start_tournament", "cancel_tournament"}) {
    EXPECT_EQ(anonymous.request({{"type", type}, {"name", "t1"}})["code"], "unauthorized");
    EXPECT_EQ(bot.request({{"type", type}, {"name", "t1"}})["code"], "unauthorized");
  }
  // Anyone may read.
  EXPECT_EQ(anonymous.request({{"type", "tournament"}, {"name", "t1"}})["status"], "created");
  EXPECT_EQ(anonymous.request({{"type", "list_tournaments"}})["tournaments"].size(), 1u);

  // alpha and beta play; gamma, a bot too, cannot move in their game.
  WsClient alpha(server->port());
  hello_with(alpha, accounts.bot_tokens.at("alpha"));
  ASSERT_EQ(admin.request({{"type", "start_tournament"}, {"name", "t1"}})["status"], "running");
  const json started = alpha.receive_type("game_started");
  EXPECT_EQ(started["tournament"], "t1");
  EXPECT_EQ(started["round"], 1);
  EXPECT_EQ(started["state"]["clock"]["move_ms"].is_number(), true) << started;
  const json intruder = bot.request({{"type", "move"},
                                     {"game_id", started["game_id"]},
                                     {"move", started["state"]["legal_moves"][0]}});
  EXPECT_EQ(intruder["code"], "unauthorized") << intruder;
  EXPECT_EQ(admin.request({{"type", "start_tournament"}, {"name", "t1"}})["code"], "wrong_status");
  const json cancelled = admin.request({{"type", "cancel_tournament"}, {"name", "t1"}});
  EXPECT_EQ(cancelled["status"], "cancelled");
}

// The statuses of tournament `name` in the list frames `client` receives
// (pushes, without an id), each new one once, until it shows `last`.
std::vector<std::string> list_statuses(WsClient& client, const std::string& name,
                                       const std::string& last) {
  std::vector<std::string> seen;
  while (seen.empty() || seen.back() != last) {
    const json list = client.receive_type("tournament_list");
    EXPECT_FALSE(list.contains("id")) << list;
    for (const json& t : list["tournaments"]) {
      if (t["name"] != name) continue;
      if (seen.empty() || seen.back() != t["status"]) seen.push_back(t["status"]);
      EXPECT_LE(t["games_played"].get<int>(), t["games_total"].get<int>()) << t;
    }
    if (seen.size() > 8) break;
  }
  return seen;
}

TEST(Tournament, TheListSubscriptionHearsOfEachTournamentCreatedStartedAndEnded) {
  testing::ScratchDir dir("tabula-tournament-");
  const std::string db = dir.file("t.db");
  const Accounts accounts = make_accounts(db, {"alpha", "beta"});
  auto server = start(options_for(db));
  // alpha never answers: each game lasts its 400 ms move time, so the list
  // shows the tournament running before it has finished.
  TestBot alpha(server->port(), accounts.bot_tokens.at("alpha"), Behaviour::kSilent);
  TestBot beta(server->port(), accounts.bot_tokens.at("beta"));
  std::this_thread::sleep_for(200ms);  // the bots say hello
  WsClient admin(server->port());
  hello_with(admin, accounts.admin_token);
  WsClient watcher(server->port());  // no hello needed
  const json first = watcher.request({{"type", "subscribe"}, {"tournaments", true}});
  ASSERT_EQ(first["type"], "tournament_list") << first;
  EXPECT_TRUE(first["tournaments"].empty());

  // Created, then started: played to its end.
  ASSERT_EQ(admin.request(create_request("played", "tictactoe", {"alpha", "beta"}))["type"],
            "tournament");
  EXPECT_EQ(list_statuses(watcher, "played", "created"), std::vector<std::string>{"created"});
  ASSERT_EQ(admin.request({{"type", "start_tournament"}, {"name", "played"}})["status"], "running");
  EXPECT_EQ(list_statuses(watcher, "played", "finished"),
            (std::vector<std::string>{"running", "finished"}));
  // Created, then cancelled.
  ASSERT_EQ(admin.request(create_request("dropped", "tictactoe", {"alpha", "beta"}))["type"],
            "tournament");
  EXPECT_EQ(list_statuses(watcher, "dropped", "created"), std::vector<std::string>{"created"});
  ASSERT_EQ(admin.request({{"type", "cancel_tournament"}, {"name", "dropped"}})["status"],
            "cancelled");
  EXPECT_EQ(list_statuses(watcher, "dropped", "cancelled"), std::vector<std::string>{"cancelled"});
  // The last list has both, as list_tournaments gives them.
  const json listed = watcher.request({{"type", "list_tournaments"}});
  ASSERT_EQ(listed["tournaments"].size(), 2u) << listed;
  EXPECT_EQ(listed["tournaments"][1]["name"], "played");
  EXPECT_EQ(listed["tournaments"][1]["games_played"], 2);

  // Unsubscribed: a tournament created later sends nothing. The next frame the
  // watcher gets, well after the update would have gone out, is its own reply.
  EXPECT_EQ(watcher.request({{"type", "unsubscribe"}, {"tournaments", true}})["type"], "ok");
  ASSERT_EQ(admin.request(create_request("later", "tictactoe", {"alpha", "beta"}))["type"],
            "tournament");
  std::this_thread::sleep_for(300ms);  // more than the 100 ms an update may wait
  watcher.send({{"type", "list_tournaments"}, {"id", "after"}});
  const json next = watcher.receive();
  EXPECT_EQ(next["id"], "after") << next;
  EXPECT_EQ(next["tournaments"].size(), 3u) << next;
}

TEST_P(TournamentOnBothTest, ARoundRobinWithMisbehavingBotsFinishesWithEveryPairingOnce) {
  const std::string db = database_.url();
  const std::vector<std::string> names = {"steady", "other",    "silent",
                                          "cheat",  "deserter", "returner"};
  const Accounts accounts = make_accounts(db, names);
  auto server = start(options_for(db));
  const auto port = server->port();
  std::vector<std::unique_ptr<TestBot>> bots;
  bots.push_back(std::make_unique<TestBot>(port, accounts.bot_tokens.at("steady")));
  bots.push_back(std::make_unique<TestBot>(port, accounts.bot_tokens.at("other")));
  bots.push_back(
      std::make_unique<TestBot>(port, accounts.bot_tokens.at("silent"), Behaviour::kSilent));
  bots.push_back(
      std::make_unique<TestBot>(port, accounts.bot_tokens.at("cheat"), Behaviour::kIllegal));
  bots.push_back(
      std::make_unique<TestBot>(port, accounts.bot_tokens.at("deserter"), Behaviour::kDesert));
  bots.push_back(
      std::make_unique<TestBot>(port, accounts.bot_tokens.at("returner"), Behaviour::kReturn));
  std::this_thread::sleep_for(200ms);  // the bots say hello

  WsClient admin(port);
  hello_with(admin, accounts.admin_token);
  WsClient watcher(port);
  const json subscribed = watcher.request({{"type", "subscribe"}, {"tournament", "rr"}});
  EXPECT_EQ(subscribed["code"], "not_found");
  ASSERT_EQ(admin.request(create_request("rr", "tictactoe", names))["type"], "tournament");
  EXPECT_EQ(watcher.request({{"type", "subscribe"}, {"tournament", "rr"}})["type"], "tournament");
  ASSERT_EQ(admin.request({{"type", "start_tournament"}, {"name", "rr"}})["status"], "running");
  const json t = wait_finished(admin, "rr", 60s);
  ASSERT_EQ(t["status"], "finished") << t.dump(1);
  // The subscription saw results arrive.
  const json update = watcher.receive_type("tournament");
  EXPECT_EQ(update["name"], "rr");

  const auto games = all_games(t);
  EXPECT_EQ(games.size(), 30u);  // 15 pairs, 2 games each
  EXPECT_EQ(t["games_played"], 30);
  std::set<std::string> ids;
  std::map<std::string, std::map<std::string, int>> losses;  // name -> reason -> count
  for (const json& game : games) {
    ASSERT_TRUE(game["status"] == "win" || game["status"] == "draw") << game;
    EXPECT_TRUE(ids.insert(game["game_id"].get<std::string>()).second) << "a game twice";
    if (game["status"] == "win") {
      const std::string loser = game["players"][1 - game["winner"].get<int>()];
      losses[loser][game["reason"].is_null() ? "null" : game["reason"].get<std::string>()]++;
    }
  }
  // The silent bot loses only on time, the cheat only by its illegal moves,
  // the deserter (gone at its first move) only by leaving; each loses all but
  // the games the other misbehaving bots lose to it first.
  const auto only = [&](const std::string& name, const std::string& reason) {
    int total = 0;
    for (const auto& [why, count] : losses[name]) total += count;
    EXPECT_EQ(losses[name][reason], total) << name << " lost otherwise: " << t["standings"];
    EXPECT_GE(total, 7) << name;
  };
  only("silent", "timeout");
  only("cheat", "illegal_move");
  only("deserter", "disconnect");
  EXPECT_EQ(losses["steady"]["timeout"] + losses["steady"]["disconnect"], 0);
  // The one that came back within the grace period played on.
  EXPECT_TRUE(bots[5]->came_back());
  EXPECT_EQ(losses["returner"]["disconnect"], 0);
  EXPECT_GT(bots[5]->moves_sent(), 3);
  // Standings: every entrant with its 10 games, points as W + D/2.
  ASSERT_EQ(t["standings"].size(), names.size());
  for (const json& row : t["standings"]) {
    EXPECT_EQ(row["games"], 10) << row;
    EXPECT_DOUBLE_EQ(row["points"].get<double>(),
                     row["wins"].get<int>() + 0.5 * row["draws"].get<int>());
  }
  EXPECT_EQ(t["pairs"].size(), 15u);
  EXPECT_GE(t["reasons"].value("timeout", 0), 7);

  // Anchored: the same ratings shifted so that steady's is 1500; an anchor that
  // is not an entrant is refused.
  const json anchored = admin.request(
      {{"type", "tournament"}, {"name", "rr"}, {"anchor", {{"name", "steady"}, {"rating", 1500}}}});
  ASSERT_EQ(anchored["type"], "tournament") << anchored;
  const auto rating_of = [](const json& table, const std::string& name) {
    for (const json& row : table["standings"]) {
      if (row["name"] == name) return row["rating"].get<double>();
    }
    ADD_FAILURE() << name << " not in the standings";
    return 0.0;
  };
  EXPECT_NEAR(rating_of(anchored, "steady"), 1500, 1e-6);
  for (const std::string& name : names) {
    EXPECT_NEAR(rating_of(anchored, name) - rating_of(anchored, "steady"),
                rating_of(t, name) - rating_of(t, "steady"), 1e-6)
        << name;
  }
  EXPECT_EQ(admin.request({{"type", "tournament"},
                           {"name", "rr"},
                           {"anchor", {{"name", "nobody"}, {"rating", 0}}}})["code"],
            "bad_message");

  // The records are in the database: every slot with its game and result.
  // (Results reach it by the store's group commit, a moment after the
  // director has them; stop() writes everything queued.)
  server->stop();
  EXPECT_EQ(database_.query("SELECT COUNT(*) FROM tournament_games WHERE status IN ('win','draw')"),
            "30");
  EXPECT_EQ(database_.query("SELECT COUNT(DISTINCT game) FROM tournament_games WHERE status IN "
                            "('win','draw')"),
            "30");
}

// A game over on the board when the server died, its last move written but not
// its result: the restarted lobby finishes it at once, before the director has
// counted the games it resumes. The tournament must still finish with every
// game once (found under load by ServeCommand.SigkillMidTournament...: the
// director counted games fill() had just started as resumed ones, its count of
// running games never came down again, and the tournament hung).
TEST_P(TournamentOnBothTest, AResumedGameThatEndsAtOnceDoesNotStallTheTournament) {
  const std::string db = database_.url();
  const std::vector<std::string> names = {"p1", "p2", "p3", "p4"};
  const Accounts accounts = make_accounts(db, names);
  {
    auto server = start(options_for(db));
    WsClient admin(server->port());
    hello_with(admin, accounts.admin_token);
    json request = create_request("st", "tictactoe", names);
    request["games_per_pair"] = 2;
    request["concurrency"] = 2;
    ASSERT_EQ(admin.request(request)["games_total"], 12);
    admin.request({{"type", "start_tournament"}, {"name", "st"}});
    server->stop();  // no bot connected: two games ongoing, without moves
  }
  {
    const std::string game = database_.query(
        "SELECT game FROM tournament_games WHERE status = 'ongoing' "
        "ORDER BY round, pairing, game_index LIMIT 1");
    ASSERT_FALSE(game.empty());
    // The first mover wins on the top row: 0 3 1 4 2.
    const std::string moves = "INSERT INTO game_moves(game_id, ply, move) VALUES ('" + game +
                              "',0,'0'),('" + game + "',1,'3'),('" + game + "',2,'1'),('" + game +
                              "',3,'4'),('" + game + "',4,'2')";
    ASSERT_TRUE(database_.exec(moves));
  }
  auto server = start(options_for(db));
  std::vector<std::unique_ptr<TestBot>> bots;
  for (const auto& name : names) {
    bots.push_back(std::make_unique<TestBot>(server->port(), accounts.bot_tokens.at(name)));
  }
  WsClient admin(server->port());
  hello_with(admin, accounts.admin_token);
  const json t = wait_finished(admin, "st", 60s);
  ASSERT_EQ(t["status"], "finished") << t.dump(1);
  EXPECT_EQ(t["games_played"], 12);
  EXPECT_EQ(all_games(t).size(), 12u);
}

TEST(Tournament, CheckersPairsShareABallotWithColoursSwappedAndExportHasTheTimes) {
  testing::ScratchDir dir("tabula-tournament-");
  const std::string db = dir.file("t.db");
  const Accounts accounts = make_accounts(db, {"a", "b"});
  auto server = start(options_for(db));
  TestBot a(server->port(), accounts.bot_tokens.at("a"));
  TestBot b(server->port(), accounts.bot_tokens.at("b"));
  WsClient admin(server->port());
  hello_with(admin, accounts.admin_token);
  json request = create_request("ck", "checkers", {"a", "b"});
  request["games_per_pair"] = 4;
  request["move_time_ms"] = 1000;
  ASSERT_EQ(admin.request(request)["openings"], "ballots");
  admin.request({{"type", "start_tournament"}, {"name", "ck"}});
  const json t = wait_finished(admin, "ck", 60s);
  ASSERT_EQ(t["status"], "finished") << t.dump(1);
  const auto games = all_games(t);
  ASSERT_EQ(games.size(), 4u);
  for (int pair = 0; pair < 2; ++pair) {
    const json& first = games[2 * pair];
    const json& second = games[2 * pair + 1];
    EXPECT_FALSE(first["opening"].get<std::string>().empty());
    EXPECT_EQ(first["opening"], second["opening"]);
    EXPECT_EQ(first["players"][0], second["players"][1]);
    EXPECT_EQ(first["players"][1], second["players"][0]);
  }
  EXPECT_NE(games[0]["opening"], games[2]["opening"]);  // drawn without replacement
  const json exported = admin.request({{"type", "export_tournament"}, {"name", "ck"}});
  ASSERT_EQ(exported["games"].size(), 4u);
  for (const json& game : exported["games"]) {
    EXPECT_FALSE(game["start"].get<std::string>().empty());
    EXPECT_EQ(game["moves"].size(), game["move_ms"].size());
    EXPECT_EQ(game["moves"].size(), game["bot_ms"].size());
    EXPECT_TRUE(game["result"] == "1-0" || game["result"] == "0-1" || game["result"] == "1/2-1/2");
    // A first-legal-move bot never crowns a draw by the board: these end by the
    // draw rules or a win.
    if (game["result"] == "1/2-1/2") {
      EXPECT_TRUE(game["reason"] == "forty_move" || game["reason"] == "repetition") << game;
    }
    // Each game's times, within the tournament's (ISO 8601 UTC compares as text).
    ASSERT_TRUE(game["started_at"].is_string() && game["finished_at"].is_string()) << game;
    EXPECT_EQ(game["started_at"].get<std::string>().size(), 20u) << game;
    EXPECT_LE(t["started_at"].get<std::string>(), game["started_at"].get<std::string>());
    EXPECT_LE(game["started_at"].get<std::string>(), game["finished_at"].get<std::string>());
    EXPECT_LE(game["finished_at"].get<std::string>(), t["finished_at"].get<std::string>());
  }
  // The times are the games' own, stored: a restarted server exports the same.
  server->stop();
  server = start(options_for(db));
  WsClient again(server->port());
  hello_with(again, accounts.admin_token);
  const json reexported = again.request({{"type", "export_tournament"}, {"name", "ck"}});
  ASSERT_EQ(reexported["games"].size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(reexported["games"][i]["started_at"], exported["games"][i]["started_at"]);
    EXPECT_EQ(reexported["games"][i]["finished_at"], exported["games"][i]["finished_at"]);
  }
}

TEST_P(TournamentOnBothTest, SwissWithAnOddFieldGivesOneByeARoundAndGoesOnAfterARestart) {
  const std::string db = database_.url();
  const std::vector<std::string> names = {"s1", "s2", "s3", "s4", "s5"};
  const Accounts accounts = make_accounts(db, names);
  json t;
  {
    auto server = start(options_for(db));
    WsClient admin(server->port());
    hello_with(admin, accounts.admin_token);
    json request = create_request("sw", "tictactoe", names);
    request["format"] = "swiss";
    request["rounds"] = 3;
    request["games_per_pair"] = 1;
    request["concurrency"] = 1;
    ASSERT_EQ(admin.request(request)["rounds_total"], 3);
    admin.request({{"type", "start_tournament"}, {"name", "sw"}});
    // The bots are not connected yet: the server stops with games pending.
  }
  auto server = start(options_for(db));  // the same file, a new server
  std::vector<std::unique_ptr<TestBot>> bots;
  for (const auto& name : names) {
    bots.push_back(std::make_unique<TestBot>(server->port(), accounts.bot_tokens.at(name)));
  }
  WsClient admin(server->port());
  hello_with(admin, accounts.admin_token);
  t = wait_finished(admin, "sw", 60s);
  ASSERT_EQ(t["status"], "finished") << t.dump(1);
  ASSERT_EQ(t["schedule"].size(), 3u);
  std::set<std::string> byes;
  for (const auto& round : t["schedule"]) {
    int round_byes = 0;
    for (const auto& pairing : round["pairings"]) {
      if (pairing["b"].is_null()) {
        ++round_byes;
        EXPECT_TRUE(byes.insert(pairing["a"].get<std::string>()).second) << "a second bye";
      }
    }
    EXPECT_EQ(round_byes, 1);
  }
  double points = 0;
  for (const auto& row : t["standings"]) points += row["points"].get<double>();
  EXPECT_DOUBLE_EQ(points, 3 * 2 + 3);  // two games a round, and a bye's point
}

}  // namespace
}  // namespace tabula::server
