// What a hostile client cannot do, on the real server over loopback with a real
// SQLite file: move or resign in another's game, act as another player, bot or
// admin, read a token from a log line, an error or an export, or hurt the
// server with frames built to break parsers (deep nesting, huge numbers,
// invalid UTF-8, control characters). After each try the server still serves.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "server/log.h"
#include "server/server.h"
#include "server/test_bot.h"
#include "server/test_server.h"
#include "server/ws_client.h"
#include "tests/scratch_dir.h"

namespace tabula::server {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

ServerOptions options_for(const std::string& db) {
  return loopback_options(db);
}

json hello(WsClient& client, const std::string& name) {
  return client.request({{"type", "hello"}, {"protocol", 1}, {"name", name}});
}

// The server answers a plain request: the connection (or a new one) is usable.
void expect_serving(unsigned short port) {
  WsClient client(port);
  EXPECT_EQ(client.request({{"type", "list_games"}})["type"], "game_list");
}

TEST(Security, NoClientMovesOrResignsInAnotherPlayersGame) {
  testing::ScratchDir dir("tabula-security-");
  auto server = start(options_for(dir.file("s.db")));
  WsClient alice(server->port()), bob(server->port()), mallory(server->port()),
      spectator(server->port());
  hello(alice, "alice");
  hello(bob, "bob");
  hello(mallory, "mallory");
  // Alice against Bob: mallory is not in the game, the spectator said no hello.
  const json started =
      alice.request({{"type", "new_game"}, {"game", "tictactoe"}, {"opponent", "human"}});
  ASSERT_EQ(started["type"], "game_started") << started;
  const std::string game = started["game_id"];
  ASSERT_EQ(bob.request({{"type", "join"}, {"game_id", game}})["type"], "game_started");
  EXPECT_EQ(mallory.request({{"type", "join"}, {"game_id", game}})["code"], "game_full");
  spectator.request({{"type", "watch"}, {"game_id", game}});
  for (WsClient* intruder : {&mallory, &spectator}) {
    EXPECT_EQ(intruder->request({{"type", "move"}, {"game_id", game}, {"move", "4"}})["code"],
              "unauthorized");
    EXPECT_EQ(intruder->request({{"type", "resign"}, {"game_id", game}})["code"], "unauthorized");
  }
  // The game is as alice left it: her first move is the first move of the game.
  const json state = alice.request({{"type", "move"}, {"game_id", game}, {"move", "4"}});
  ASSERT_EQ(state["type"], "state") << state;
  EXPECT_EQ(state["moves"].size(), 1u);
  EXPECT_EQ(state["status"], "ongoing");
}

TEST(Security, NobodyActsAsAnotherPlayerBotOrAdmin) {
  testing::ScratchDir dir("tabula-security-");
  const std::string db = dir.file("s.db");
  const Accounts accounts = make_accounts(db, {"deepblue"});
  auto server = start(options_for(db));
  const auto port = server->port();
  {
    // A made-up token, a token of the wrong length, the hash instead of the token.
    for (const std::string& token :
         {std::string(64, 'a'), std::string("00"), std::string(65, 'f')}) {
      WsClient client(port);
      EXPECT_EQ(hello_with(client, token)["code"], "unauthorized") << token;
    }
  }
  // Taking a bot's name does not make a connection that bot.
  WsClient impostor(port);
  const json welcome = hello(impostor, "deepblue");
  ASSERT_EQ(welcome["type"], "welcome");
  EXPECT_EQ(welcome["bot"], false);
  EXPECT_EQ(welcome["admin"], false);
  // Neither a player nor a bot reaches the admin requests.
  WsClient bot(port);
  EXPECT_EQ(hello_with(bot, accounts.bot_tokens.at("deepblue"))["bot"], true);
  for (WsClient* client : {&impostor, &bot}) {
    EXPECT_EQ(client->request({{"type", "create_tournament"},
                               {"name", "t"},
                               {"game", "tictactoe"},
                               {"entrants", {"deepblue", "other"}}})["code"],
              "unauthorized");
    EXPECT_EQ(client->request({{"type", "start_tournament"}, {"name", "t"}})["code"],
              "unauthorized");
    EXPECT_EQ(client->request({{"type", "cancel_tournament"}, {"name", "t"}})["code"],
              "unauthorized");
  }
}

// Everything the server writes to standard error while `body` runs.
template <typename Body>
std::string captured_stderr(Body body) {
  std::fflush(stderr);
  char path[] = "/tmp/tabula-security-stderr-XXXXXX";
  const int file = mkstemp(path);
  const int saved = dup(STDERR_FILENO);
  dup2(file, STDERR_FILENO);
  body();
  flush_log();
  std::fflush(stderr);
  dup2(saved, STDERR_FILENO);
  close(saved);
  close(file);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::remove(path);
  return text.str();
}

TEST(Security, TokensNeverAppearInLogsErrorsOrExports) {
  testing::ScratchDir dir("tabula-security-");
  const std::string db = dir.file("s.db");
  const Accounts accounts = make_accounts(db, {"a1", "b2"});
  std::vector<std::string> tokens = {accounts.admin_token, accounts.bot_tokens.at("a1"),
                                     accounts.bot_tokens.at("b2")};
  std::string seen;  // every frame a client received
  const std::string log = captured_stderr([&] {
    ServerOptions options = options_for(db);
    options.log = true;
    auto server = start(options);
    const auto port = server->port();
    {
      WsClient player(port);
      const json welcome = hello(player, "carol");
      tokens.push_back(welcome["token"]);
      const json game = player.request({{"type", "new_game"}, {"game", "tictactoe"}});
      seen +=
          player.request({{"type", "move"}, {"game_id", game["game_id"]}, {"move", "99"}}).dump();
      // A token where a game id belongs, and a wrong token in hello: the errors
      // do not echo it back.
      seen += player.request({{"type", "move"}, {"game_id", tokens[0]}, {"move", "1"}}).dump();
      WsClient again(port);
      std::string wrong = tokens[3];
      wrong[0] = wrong[0] == '0' ? '1' : '0';
      seen += hello_with(again, wrong).dump();
    }
    std::vector<std::unique_ptr<TestBot>> bots;
    bots.push_back(std::make_unique<TestBot>(port, tokens[1]));
    bots.push_back(std::make_unique<TestBot>(port, tokens[2]));
    std::this_thread::sleep_for(200ms);
    WsClient admin(port);
    hello_with(admin, tokens[0]);
    seen += admin
                .request({{"type", "create_tournament"},
                          {"name", "t"},
                          {"game", "tictactoe"},
                          {"entrants", {"a1", "b2"}},
                          {"move_time_ms", 500}})
                .dump();
    admin.request({{"type", "start_tournament"}, {"name", "t"}});
    json t;
    for (int i = 0; i < 200 && t["status"] != "finished"; ++i) {
      std::this_thread::sleep_for(50ms);
      t = admin.request({{"type", "tournament"}, {"name", "t"}});
    }
    ASSERT_EQ(t["status"], "finished") << t;
    seen += t.dump();
    seen += admin.request({{"type", "export_tournament"}, {"name", "t"}}).dump();
  });
  EXPECT_NE(log.find("tournament t started"), std::string::npos) << "nothing was logged:\n" << log;
  for (const std::string& token : tokens) {
    ASSERT_EQ(token.size(), 64u);
    // Not the token, nor any 16 characters of it.
    for (std::size_t at = 0; at + 16 <= token.size(); at += 16) {
      const std::string piece = token.substr(at, 16);
      EXPECT_EQ(log.find(piece), std::string::npos) << "a token in the log:\n" << log;
      EXPECT_EQ(seen.find(piece), std::string::npos) << "a token in a reply: " << seen;
    }
  }
}

TEST(Security, FramesBuiltToBreakParsersAreRefusedAndTheServerGoesOn) {
  testing::ScratchDir dir("tabula-security-");
  auto server = start(options_for(dir.file("s.db")));
  const auto port = server->port();
  WsClient client(port);
  hello(client, "fuzzy");
  const auto code_of = [&](const std::string& text) {
    client.send_text(text);
    return client.receive().value("code", std::string("(no error)"));
  };
  // Nesting 30,000 deep fits in a frame; the parser must not recurse on it.
  EXPECT_EQ(code_of(std::string(30000, '[') + std::string(30000, ']')), "bad_message");
  EXPECT_EQ(code_of(std::string(30000, '[')), "bad_json");
  EXPECT_EQ(code_of("{\"a\":" + std::string(20000, '[') + std::string(20000, ']') + "}"),
            "bad_message");
  // Numbers beyond every integer type, and beyond double.
  const json game = client.request({{"type", "new_game"}, {"game", "tictactoe"}});
  const std::string id = game["game_id"];
  EXPECT_EQ(code_of(R"({"type":"move","game_id":")" + id + R"(","move":"4","ms":1e400})"),
            "bad_json");
  EXPECT_EQ(code_of(R"({"type":"move","game_id":")" + id +
                    R"(","move":"4","ms":123456789012345678901234567890})"),
            "bad_message");
  EXPECT_EQ(code_of(R"({"type":"hello","protocol":1e308})"), "bad_message");
  EXPECT_EQ(code_of(R"({"type":"create_tournament","name":"t","game":"tictactoe",
                       "entrants":["a","b"],"seed":-99999999999999999999})"),
            "bad_message");
  // A move that is a number, an object, a string of 60 KB.
  EXPECT_EQ(code_of(R"({"type":"move","game_id":")" + id + R"(","move":4})"), "bad_message");
  EXPECT_EQ(code_of(R"({"type":"move","game_id":")" + id + R"(","move":{"a":1}})"), "bad_message");
  EXPECT_EQ(code_of(R"({"type":"move","game_id":")" + id + R"(","move":")" +
                    std::string(60000, '4') + "\"}"),
            "bad_message");
  // Escapes that are not characters: a lone surrogate, a NUL.
  EXPECT_EQ(code_of(R"({"type":"move","game_id":")" + id + R"(","move":"\ud800"})"), "bad_json");
  EXPECT_EQ(code_of(R"({"type":"move","game_id":")" + id + R"(","move":"4\u0000"})"),
            "illegal_move");
  // The connection still plays.
  const json state = client.request({{"type", "move"}, {"game_id", id}, {"move", "4"}});
  EXPECT_EQ(state["type"], "state") << state;

  // Invalid UTF-8 in a text frame breaks the WebSocket protocol itself: the
  // server closes that connection with 1007 (invalid payload) and serves on.
  WsClient broken(port);
  broken.send_text("{\"type\":\"hello\",\"name\":\"\xff\xfe\"}");
  EXPECT_EQ(broken.wait_close().code, 1007);
  expect_serving(port);
}

TEST(Faults, ASecondServerOnTheSameDatabaseIsRefusedWithAClearMessage) {
  testing::ScratchDir dir("tabula-security-");
  const std::string db = dir.file("s.db");
  auto first = start(options_for(db));
  Server second(options_for(db));
  const auto refused = second.start();
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("in use by another tabula serve (pid "), std::string::npos)
      << refused.error();
  EXPECT_NE(refused.error().find(db), std::string::npos) << refused.error();
  expect_serving(first->port());  // the first goes on
  first->stop();
  // Once the first has stopped, the database is free.
  auto third = start(options_for(db));
  expect_serving(third->port());
}

TEST(Security, NamesWithControlCharactersAreRefused) {
  testing::ScratchDir dir("tabula-security-");
  auto server = start(options_for(dir.file("s.db")));
  for (const std::string& name :
       {std::string("eve\nconnection 1.2.3.4 opened"), std::string("a\tb"), std::string("\x1b[2J"),
        std::string("nul\0byte", 8), std::string("del\x7f")}) {
    WsClient client(server->port());
    const json reply = hello(client, name);
    EXPECT_EQ(reply["code"], "bad_message") << json(name).dump();
    EXPECT_NE(reply.value("message", "").find("control"), std::string::npos) << reply;
  }
  // Names outside ASCII are names.
  WsClient client(server->port());
  const json welcome = hello(client, "Zoë 🙂");
  EXPECT_EQ(welcome["type"], "welcome") << welcome;
  EXPECT_EQ(welcome["name"], "Zoë 🙂");
}

}  // namespace
}  // namespace tabula::server
