// Clients that no one on this project wrote drive the real server: the Python
// `websockets` library (clients/bots/tictactoe_bot.py, Debian python3-websockets)
// and Debian's headless Chromium running the web page (tests/browser/, driven by
// npm's playwright-core). Each plays full tic-tac-toe games against the AI; the
// AI plays perfectly, so the bot and the page never win.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <thread>

#include "server/server.h"
#include "server/test_bot.h"
#include "server/ws_client.h"
#include "tests/postgres_server.h"
#include "tests/process.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula::server {
namespace {

struct Output {
  int exit_code = -1;
  std::string text;  // stdout and stderr
};

Output run(const std::string& command) {
  Output output;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return output;
  char buffer[4096];
  while (std::size_t n = fread(buffer, 1, sizeof buffer, pipe)) output.text.append(buffer, n);
  const int status = pclose(pipe);
  output.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return output;
}

std::unique_ptr<Server> start_server() {
  ServerOptions options;
  options.port = 0;
  options.db_path = "";
  options.threads = 2;
  options.log = false;
  auto server = std::make_unique<Server>(options);
  auto started = server->start();
  if (!started) throw std::runtime_error(started.error());
  return server;
}

int count(const std::string& text, const std::string& word) {
  int n = 0;
  for (auto at = text.find(word); at != std::string::npos; at = text.find(word, at + 1)) ++n;
  return n;
}

TEST(ExternalClients, PythonWebsocketsBotPlaysFullGames) {
  auto server = start_server();
  const std::string url = "ws://127.0.0.1:" + std::to_string(server->port()) + "/ws";
  const Output out =
      run("/usr/bin/python3 " TABULA_SOURCE_DIR "/clients/bots/tictactoe_bot.py --url " + url +
          " --games 4 --seed 11");
  ASSERT_EQ(out.exit_code, 0) << out.text;
  EXPECT_EQ(count(out.text, "game g"), 4) << out.text;
  EXPECT_NE(out.text.find(" 0 won,"), std::string::npos) << "the bot beat the AI:\n" << out.text;
}

TEST(ExternalClients, HeadlessChromiumPlaysOnTheWebPage) {
  const std::string dir = TABULA_SOURCE_DIR "/tests/browser";
  if (!std::filesystem::exists(dir + "/node_modules/playwright-core")) {
    // scripts/test installs it; a plain ctest run installs it here (npm registry).
    const Output install = run("npm ci --prefix " + dir + " --no-audit --no-fund");
    ASSERT_EQ(install.exit_code, 0) << "cannot install playwright-core:\n" << install.text;
  }
  auto server = start_server();
  const std::string url = "http://127.0.0.1:" + std::to_string(server->port()) + "/";
  for (const char* side : {"first", "second"}) {
    const Output out =
        run("node " + dir + "/play_tictactoe.mjs " + url + " " + side + " " TABULA_SCREENSHOT_DIR);
    ASSERT_EQ(out.exit_code, 0) << out.text;
    EXPECT_NE(out.text.find("result: "), std::string::npos) << out.text;
    EXPECT_EQ(out.text.find("result: win"), std::string::npos) << "the page beat the AI:\n"
                                                               << out.text;
    const bool shown = out.text.find("You lose.") != std::string::npos ||
                       out.text.find("Draw.") != std::string::npos;
    EXPECT_TRUE(shown) << out.text;
  }
}

// Moves for the terminal client: every cell in order; those taken are refused
// by the server and the client asks again.
const char* kEveryCell = "printf '0\\n1\\n2\\n3\\n4\\n5\\n6\\n7\\n8\\n' | ";

TEST(TerminalClient, PlaysTheServersAiToTheEnd) {
  // The server's AI (no model: minimax) plays perfectly, so it never loses.
  auto server = start_server();
  const std::string url = "ws://127.0.0.1:" + std::to_string(server->port()) + "/ws";
  for (const char* side : {"first", "second"}) {
    const Output out = run(std::string(kEveryCell) + TABULA_BINARY " play --server " + url +
                           " --game tictactoe --side " + side);
    ASSERT_EQ(out.exit_code, 0) << out.text;
    EXPECT_NE(out.text.find(std::string("you play ") + side), std::string::npos) << out.text;
    EXPECT_NE(out.text.find("waiting for AI"), std::string::npos) << out.text;
    const bool ended = out.text.find("You lose.") != std::string::npos ||
                       out.text.find("Draw.") != std::string::npos;
    EXPECT_TRUE(ended) << out.text;
    EXPECT_EQ(out.text.find("You win"), std::string::npos) << "it beat the AI:\n" << out.text;
  }
}

TEST(TerminalClient, JoinsAHumanGameAndSeesTheSameResult) {
  auto server = start_server();
  const std::string url = "ws://127.0.0.1:" + std::to_string(server->port()) + "/ws";
  WsClient host(server->port());
  host.request({{"type", "hello"}, {"protocol", 1}, {"name", "host"}});
  const auto started = host.request(
      {{"type", "new_game"}, {"game", "tictactoe"}, {"opponent", "human"}, {"side", "first"}});
  const std::string game_id = started["game_id"];
  Output out;
  std::thread terminal([&] {
    out = run(std::string(kEveryCell) + TABULA_BINARY " play --server " + url +
              " --game tictactoe --name guest --join " + game_id);
  });
  // The host plays the last free cell each turn, the guest (the terminal) the first.
  nlohmann::json state;
  do {
    state = host.receive_type("state");
    if (state["status"] == "ongoing" && state["to_move"] == 0 && !state["players"][1].is_null()) {
      host.send({{"type", "move"}, {"game_id", game_id}, {"move", state["legal_moves"].back()}});
    }
  } while (state["status"] == "ongoing");
  terminal.join();
  ASSERT_EQ(out.exit_code, 0) << out.text;
  EXPECT_NE(out.text.find("you play second"), std::string::npos) << out.text;
  const std::string expected = state["winner"].is_null() ? "Draw."
                               : state["winner"] == 1    ? "You win."
                                                         : "You lose.";
  EXPECT_NE(out.text.find(expected), std::string::npos) << expected << "\n" << out.text;
}

// `tabula serve` on `db` as a user runs it: started, played, stopped with SIGTERM.
tabula::testing::ServeProcess spawn_serve(const std::string& db, unsigned short port = 0,
                                          const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"serve", "--port", std::to_string(port), "--db", db};
  args.insert(args.end(), extra.begin(), extra.end());
  return tabula::testing::spawn_server(TABULA_BINARY, args);
}
using tabula::testing::wait_exit;

TEST(ServeCommand, SigtermClosesClientsAndExitsZeroAndTheGameResumes) {
  const tabula::testing::ScratchDir scratch("tabula_external_clients_");
  const std::string db = scratch.file("tabula.db");
  auto first = spawn_serve(db);
  ASSERT_GT(first.port, 0) << "tabula serve printed no URL";
  EXPECT_NE(first.output.find(": training '"), std::string::npos) << first.output;
  std::string token, game_id;
  {
    WsClient client(first.port);
    token = client.request({{"type", "hello"}, {"protocol", 1}, {"name", "ops"}})["token"];
    const auto started = client.request({{"type", "new_game"}, {"game", "tictactoe"}});
    game_id = started["game_id"];
    client.request({{"type", "move"}, {"game_id", game_id}, {"move", "4"}});
    client.receive_type("state");
    const auto sent = std::chrono::steady_clock::now();
    kill(first.pid, SIGTERM);
    const auto close = client.wait_close();
    EXPECT_EQ(close.code, 1012);
    EXPECT_EQ(close.reason, "service restart");
    EXPECT_EQ(wait_exit(first.pid, 5), 0);
    EXPECT_LT(std::chrono::steady_clock::now() - sent, std::chrono::seconds(5));
  }
  auto second = spawn_serve(db);  // the model exists now: no training
  ASSERT_GT(second.port, 0);
  EXPECT_EQ(second.output.find(": training '"), std::string::npos) << second.output;
  {
    WsClient client(second.port);
    client.request({{"type", "hello"}, {"protocol", 1}, {"token", token}});
    const auto resumed = client.receive_type("game_started");
    EXPECT_EQ(resumed["game_id"], game_id);
    EXPECT_EQ(resumed["state"]["moves"].size(), 2u);
    client.close();
  }
  kill(second.pid, SIGINT);
  EXPECT_EQ(wait_exit(second.pid, 5), 0);
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
}

}  // namespace
}  // namespace tabula::server

namespace tabula::server {
namespace {

// The last line of a command's output (a token printed alone on its line).
std::string last_line(const std::string& text) {
  std::string trimmed = text;
  while (!trimmed.empty() && trimmed.back() == '\n') trimmed.pop_back();
  return trimmed.substr(trimmed.rfind('\n') + 1);
}

using nlohmann::json;
using tabula::testing::TestDatabase;

// `tabula serve` killed and restarted, on both backends.
class ServeCommandOnBothTest : public ::testing::TestWithParam<store::Backend> {
 protected:
  std::string query_one(const std::string& sql) const { return database_.query(sql); }
  tabula::testing::ScratchDir scratch_{"tabula_external_clients_"};
  TestDatabase database_{GetParam(), scratch_};
};
INSTANTIATE_TEST_SUITE_P(Backends, ServeCommandOnBothTest,
                         ::testing::ValuesIn(tabula::testing::both_backends()),
                         tabula::testing::backend_test_name);

const std::vector<std::string> kFour = {"ann", "bob", "cid", "dot"};

// Four bots and an admin token in `db`, made with the command line as a user
// makes them.
struct CommandLineAccounts {
  std::map<std::string, std::string> bot_tokens;
  std::string admin_token;
};
CommandLineAccounts accounts_by_command_line(const std::string& db) {
  const std::string tabula = TABULA_BINARY;
  CommandLineAccounts accounts;
  for (const std::string& name : kFour) {
    const Output added = run(tabula + " bot add " + name + " --json --db " + db);
    EXPECT_EQ(added.exit_code, 0) << added.text;
    if (added.exit_code == 0) {
      accounts.bot_tokens[name] = nlohmann::json::parse(added.text)["token"];
    }
  }
  const Output admin = run(tabula + " admin token --db " + db);
  EXPECT_EQ(admin.exit_code, 0) << admin.text;
  accounts.admin_token = last_line(admin.text);
  return accounts;
}

// The bots, each on its connection to `port`, thinking `think` a move.
std::vector<std::unique_ptr<TestBot>> connect_bots(unsigned short port,
                                                   const CommandLineAccounts& accounts,
                                                   std::chrono::milliseconds think) {
  std::vector<std::unique_ptr<TestBot>> bots;
  for (const auto& [name, token] : accounts.bot_tokens) {
    bots.push_back(std::make_unique<TestBot>(port, token, Behaviour::kFirstMove, think));
  }
  return bots;
}

// A tic-tac-toe round robin of the four, created and started by `admin`;
// its games_total.
int start_round_robin(WsClient& admin, const std::string& name, int games_per_pair,
                      int move_time_ms) {
  const json created = admin.request({{"type", "create_tournament"},
                                      {"name", name},
                                      {"game", "tictactoe"},
                                      {"entrants", kFour},
                                      {"games_per_pair", games_per_pair},
                                      {"move_time_ms", move_time_ms},
                                      {"concurrency", 2}});
  EXPECT_EQ(admin.request({{"type", "start_tournament"}, {"name", name}})["status"], "running");
  return created.value("games_total", 0);
}

// Waits until `admin` sees `games_played` of the tournament reach `games`.
void wait_played(WsClient& admin, const std::string& name, int games) {
  for (int i = 0; i < 1000; ++i) {
    if (admin.request({{"type", "tournament"}, {"name", name}})["games_played"] >= games) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

// The tournament once it is no longer running (or after `seconds`).
json wait_over(WsClient& admin, const std::string& name, int seconds) {
  json t;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  while (std::chrono::steady_clock::now() < deadline) {
    t = admin.request({{"type", "tournament"}, {"name", name}});
    if (t["status"] != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return t;
}

// SIGKILL in the middle of a game against the AI: what was committed (the
// moves, once the database holds them) is there after a restart, the file
// passes integrity_check, and the player's token resumes the game, which goes on.
TEST_P(ServeCommandOnBothTest, SigkillMidGameKeepsWhatWasCommittedAndTheGameGoesOn) {
  const std::string db = database_.url();
  auto first = spawn_serve(db);
  ASSERT_GT(first.port, 0) << "tabula serve printed no URL";
  std::string token, game_id;
  {
    WsClient client(first.port);
    token = client.request({{"type", "hello"}, {"protocol", 1}, {"name", "ops"}})["token"];
    game_id = client.request({{"type", "new_game"}, {"game", "tictactoe"}})["game_id"];
    client.request({{"type", "move"}, {"game_id", game_id}, {"move", "4"}});
    client.receive_type("state");  // the AI's answer
    // The writer commits in groups: wait until the file holds both moves.
    const std::string count = "SELECT COUNT(*) FROM game_moves WHERE game_id = '" + game_id + "'";
    for (int i = 0; i < 500 && query_one(count) != "2"; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(query_one(count), "2");
    ASSERT_EQ(kill(first.pid, SIGKILL), 0);
    waitpid(first.pid, nullptr, 0);
  }
  EXPECT_EQ(database_.integrity(), "ok");
  auto second = spawn_serve(db, first.port);
  ASSERT_EQ(second.port, first.port) << second.output;
  {
    WsClient client(second.port);
    client.request({{"type", "hello"}, {"protocol", 1}, {"token", token}});
    const json resumed = client.receive_type("game_started");
    EXPECT_EQ(resumed["game_id"], game_id);
    const json moves = resumed["state"]["moves"];
    ASSERT_EQ(moves.size(), 2u) << resumed;
    EXPECT_EQ(moves[0], "4");
    std::string free_cell;
    for (const char* cell : {"0", "1", "2", "3", "5", "6", "7", "8"}) {
      if (moves[1] != cell) {
        free_cell = cell;
        break;
      }
    }
    const json played =
        client.request({{"type", "move"}, {"game_id", game_id}, {"move", free_cell}});
    EXPECT_EQ(played["type"], "state") << played;
    EXPECT_GE(played["moves"].size(), 3u) << played;
    client.close();
  }
  kill(second.pid, SIGTERM);
  EXPECT_EQ(wait_exit(second.pid, 10), 0);
  EXPECT_EQ(database_.integrity(), "ok");
}

TEST_P(ServeCommandOnBothTest, SigkillMidTournamentThenARestartFinishesItWithEveryGameOnce) {
  const std::string db = database_.url();
  const CommandLineAccounts accounts = accounts_by_command_line(db);
  const std::vector<std::string> flags = {"--no-train", "--disconnect-grace", "3"};
  auto first = spawn_serve(db, 0, flags);
  ASSERT_GT(first.port, 0) << "tabula serve printed no URL";
  auto bots = connect_bots(first.port, accounts, std::chrono::milliseconds(15));
  {
    WsClient admin(first.port);
    ASSERT_EQ(hello_with(admin, accounts.admin_token)["admin"], true);
    ASSERT_EQ(start_round_robin(admin, "kill", 4, 2000), 24);
    // Killed outright once a few games are in, with others running.
    wait_played(admin, "kill", 3);
  }
  ASSERT_EQ(kill(first.pid, SIGKILL), 0);
  waitpid(first.pid, nullptr, 0);
  const int played_before =
      std::stoi(query_one("SELECT COUNT(*) FROM tournament_games WHERE status IN ('win', 'draw')"));
  EXPECT_LT(played_before, 24);

  auto second = spawn_serve(db, first.port, flags);
  ASSERT_EQ(second.port, first.port) << second.output;
  json t;
  {
    WsClient admin(second.port);
    hello_with(admin, accounts.admin_token);
    t = wait_over(admin, "kill", 60);
  }
  bots.clear();
  kill(second.pid, SIGTERM);
  EXPECT_EQ(wait_exit(second.pid, 10), 0);
  ASSERT_EQ(t["status"], "finished") << t.dump(1);
  EXPECT_EQ(t["games_played"], 24);
  // Every slot has one game and one result; no game was played twice.
  EXPECT_EQ(query_one("SELECT COUNT(*) FROM tournament_games WHERE status IN ('win','draw')"),
            "24");
  EXPECT_EQ(query_one("SELECT COUNT(DISTINCT game) FROM tournament_games"), "24");
  EXPECT_EQ(query_one("SELECT COUNT(*) FROM games WHERE tournament != 0"), "24");
  EXPECT_EQ(query_one("SELECT COUNT(*) FROM games WHERE tournament != 0 AND status = "
                      "'ongoing'"),
            "0");
  EXPECT_EQ(database_.integrity(), "ok");
  // Nobody lost by disconnect: the bots came back within the grace period.
  EXPECT_EQ(t["reasons"].value("disconnect", 0), 0) << t["reasons"];
}

// PostgreSQL restarted in the middle of a tournament under a running `tabula
// serve` (a server of this test's own, so the others' are not disturbed):
// the games in progress go on, /healthz says the database is away while it
// is, the server reconnects and writes what it queued, and the tournament
// finishes with one game and one result per slot, every game's moves written
// once and without a gap, the same as the server's own record of them.
TEST(ServeCommand, APostgresRestartMidTournamentLosesNothingAndWritesNothingTwice) {
  auto postgres = tabula::testing::PostgresServer::start_new();
  ASSERT_TRUE(postgres.ok()) << postgres.error();
  auto url = (*postgres)->create_database();
  ASSERT_TRUE(url.ok()) << url.error();
  const std::string db = *url;
  const CommandLineAccounts accounts = accounts_by_command_line(db);
  auto serve = spawn_serve(db, 0, {"--no-train", "--disconnect-grace", "5"});
  ASSERT_GT(serve.port, 0) << "tabula serve printed no URL";
  // 30 ms a move: the tournament's 48 games take several seconds, the
  // database's absence a part of them.
  auto bots = connect_bots(serve.port, accounts, std::chrono::milliseconds(30));
  WsClient admin(serve.port);
  ASSERT_EQ(hello_with(admin, accounts.admin_token)["admin"], true);
  ASSERT_EQ(start_round_robin(admin, "restart", 8, 3000), 48);
  wait_played(admin, "restart", 4);
  ASSERT_TRUE((*postgres)->stop(/*immediate=*/true).ok());
  // The server notices at its next write and says so; the games go on.
  json health;
  for (int i = 0; i < 300; ++i) {
    health = json::parse(http_get(serve.port, "/healthz").body);
    if (health["status"] == "degraded") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(health["status"], "degraded") << health;
  EXPECT_EQ(health["database"]["backend"], "postgresql") << health;
  EXPECT_EQ(health["database"]["connected"], false) << health;
  const int played_while_away =
      admin.request({{"type", "tournament"}, {"name", "restart"}})["games_played"];
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  EXPECT_GT(admin.request({{"type", "tournament"}, {"name", "restart"}})["games_played"].get<int>(),
            played_while_away)
      << "no game went on while the database was away";
  ASSERT_TRUE((*postgres)->start().ok());
  for (int i = 0; i < 500; ++i) {  // it reconnects within its longest wait (1 s)
    health = json::parse(http_get(serve.port, "/healthz").body);
    if (health["status"] == "ok") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(health["status"], "ok") << health;
  EXPECT_GE(health["database"]["reconnects"].get<int>(), 1) << health;
  EXPECT_EQ(admin.request({{"type", "tournament"}, {"name", "restart"}})["status"], "running")
      << "the tournament ended while the database was away: no restart in its middle";
  const json t = wait_over(admin, "restart", 90);
  ASSERT_EQ(t["status"], "finished") << t.dump(1);
  EXPECT_EQ(t["games_played"], 48);
  const json exported = admin.request({{"type", "export_tournament"}, {"name", "restart"}});
  admin.close();
  bots.clear();
  kill(serve.pid, SIGTERM);
  EXPECT_EQ(wait_exit(serve.pid, 15), 0);
  const TestDatabase database(db);
  EXPECT_EQ(database.query("SELECT COUNT(*) FROM tournament_games WHERE status IN ('win','draw')"),
            "48");
  EXPECT_EQ(database.query("SELECT COUNT(DISTINCT game) FROM tournament_games"), "48");
  EXPECT_EQ(database.query("SELECT COUNT(*) FROM games WHERE tournament != 0"), "48");
  EXPECT_EQ(database.query("SELECT COUNT(*) FROM games WHERE status = 'ongoing'"), "0");
  // Every move the server played is there once: as many rows as the server's
  // own record has moves, without a gap (db check), none twice (the key).
  std::size_t moves = 0;
  for (const json& game : exported["games"]) moves += game["moves"].size();
  EXPECT_EQ(exported["games"].size(), 48u);
  EXPECT_EQ(database.query("SELECT COUNT(*) FROM game_moves"), std::to_string(moves));
  const Output checked = run(std::string(TABULA_BINARY) + " db check " + db);
  EXPECT_EQ(checked.exit_code, 0) << checked.text;
}

}  // namespace
}  // namespace tabula::server
