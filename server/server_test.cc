// End-to-end tests: the real server on a free loopback port, driven by a Beast
// WebSocket client (server/ws_client.h) the way any client would drive it.
// Ground truth: tic-tac-toe's perfect play is a draw, so an AI that plays
// perfectly (learned or minimax) never loses a game, whatever the human does.
#include <gtest/gtest.h>

#include <boost/asio/ip/tcp.hpp>
#include <chrono>
#include <filesystem>
#include <random>
#include <thread>

#include "engine/registry.h"
#include "engine/training.h"
#include "games/checkers/endgame_test_file.h"
#include "server/server.h"
#include "server/test_server.h"
#include "server/ws_client.h"
#include "store/game_store.h"
#include "store/models.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula::server {
namespace {

using nlohmann::json;

json hello(WsClient& client, const std::string& name) {
  json welcome = client.request({{"type", "hello"}, {"protocol", 1}, {"name", name}});
  EXPECT_EQ(welcome["type"], "welcome") << welcome;
  return welcome;
}

// The request that plays the first legal move of `started` (a game_started reply).
json first_move(const json& started) {
  return {{"type", "move"},
          {"game_id", started["game_id"]},
          {"move", started["state"]["legal_moves"][0]}};
}

// A random legal move of `state`.
std::string random_move(const json& state, std::mt19937& rng) {
  const auto& moves = state["legal_moves"];
  return moves[std::uniform_int_distribution<std::size_t>(0, moves.size() - 1)(rng)];
}

// Plays random legal moves for seat `you` against the AI until the game ends;
// every state must extend the previous one's move list by exactly one move.
json play_out_against_ai(WsClient& client, json state, int you, std::mt19937& rng) {
  while (state["status"] == "ongoing") {
    EXPECT_EQ(state["to_move"], you) << state;
    const auto before = state["moves"].size();
    state = client.request(
        {{"type", "move"}, {"game_id", state["game_id"]}, {"move", random_move(state, rng)}});
    EXPECT_EQ(state["type"], "state") << state;
    EXPECT_EQ(state["moves"].size(), before + 1);
    if (state["status"] == "ongoing") {
      state = client.receive_type("state");  // the AI's reply
      EXPECT_EQ(state["moves"].size(), before + 2);
      EXPECT_TRUE(state.contains("ai")) << state;
      const std::string source = state["ai"]["source"];
      EXPECT_TRUE(source == "q_table" || source == "search") << source;
    }
  }
  return state;
}

TEST(Server, AiNeverLosesATicTacToeGame) {
  auto server = start(loopback_options(""));
  WsClient client(server->port());
  const json welcome = hello(client, "alice");
  EXPECT_EQ(welcome["protocol"], 1);
  EXPECT_GE(welcome["token"].get<std::string>().size(), 32u);  // >= 128 bits in hex
  EXPECT_NE(std::find(welcome["games"].begin(), welcome["games"].end(), "tictactoe"),
            welcome["games"].end());
  std::mt19937 rng(12345);
  int draws = 0;
  for (int game = 0; game < 30; ++game) {
    const char* side = game % 3 == 0 ? "first" : game % 3 == 1 ? "second" : "random";
    const json started = client.request(
        {{"type", "new_game"}, {"game", "tictactoe"}, {"opponent", "ai"}, {"side", side}});
    ASSERT_EQ(started["type"], "game_started") << started;
    const int you = started["you"];
    if (side == std::string("first")) {
      EXPECT_EQ(you, 0);
    }
    if (side == std::string("second")) {
      EXPECT_EQ(you, 1);
      EXPECT_EQ(started["state"]["moves"].size(), 1u);  // the AI has opened
    }
    const json final_state = play_out_against_ai(client, started["state"], you, rng);
    ASSERT_NE(final_state["status"], "ongoing");
    if (final_state["status"] == "win") {
      EXPECT_NE(final_state["winner"], you) << "the AI lost: " << final_state;
    } else {
      EXPECT_TRUE(final_state["winner"].is_null());
      ++draws;
    }
    EXPECT_TRUE(final_state["legal_moves"].empty());
  }
  EXPECT_LT(draws, 30);  // random play loses some games to a perfect player
}

// The tests of what the server keeps, on both backends.
class ServerOnBothTest : public ::testing::TestWithParam<store::Backend> {
 protected:
  tabula::testing::ScratchDir scratch_{"tabula_server_test_"};
  tabula::testing::TestDatabase database_{GetParam(), scratch_};
};
INSTANTIATE_TEST_SUITE_P(Backends, ServerOnBothTest,
                         ::testing::ValuesIn(tabula::testing::both_backends()),
                         tabula::testing::backend_test_name);

TEST_P(ServerOnBothTest, TheLearnedModelAnswersAndNeverLoses) {
  // The model `tabula serve` trains on first start, with the learner's defaults.
  const std::string db = database_.url();
  auto game = make_game("tictactoe");
  ASSERT_TRUE(game.ok());
  TrainOptions train;
  train.model = "tictactoe";
  {
    auto sink = store::TrainingStore::open(db);
    ASSERT_TRUE(sink.ok()) << sink.error();
    auto trained = train_model(**game, train, **sink);
    ASSERT_TRUE(trained.ok()) << trained.error();
  }
  auto server = start(loopback_options(db));
  WsClient client(server->port());
  hello(client, "student");
  std::mt19937 rng(2024);
  int from_table = 0;
  for (int round = 0; round < 20; ++round) {
    const json started = client.request(
        {{"type", "new_game"}, {"game", "tictactoe"}, {"side", round % 2 ? "second" : "first"}});
    json state = started["state"];
    const int you = started["you"];
    while (state["status"] == "ongoing") {
      state = client.request(
          {{"type", "move"}, {"game_id", state["game_id"]}, {"move", random_move(state, rng)}});
      if (state["status"] != "ongoing") break;
      state = client.receive_type("state");
      if (state["ai"]["source"] == "q_table") ++from_table;
    }
    if (state["status"] == "win") {
      EXPECT_NE(state["winner"], you) << "the learned AI lost: " << state;
    }
  }
  EXPECT_GT(from_table, 0) << "the AI never answered from its Q-table";
  const json analysis = client.request({{"type", "analyze"}, {"game", "tictactoe"}});
  EXPECT_EQ(analysis["source"], "q_table");
  EXPECT_EQ(analysis["q"].size(), 9u);
}

TEST(Server, AGameFromAnEndgamePositionIsAnsweredFromTheDatabase) {
  const tabula::testing::ScratchDir scratch("tabula_server_test_");
  checkers::testing::write_endgame_dir(scratch.file("endgame"), 3);
  ServerOptions options = loopback_options("");
  options.endgame_dir = scratch.file("endgame");
  options.ai_movetime = 0.05;
  auto server = start(options);
  WsClient client(server->port());
  hello(client, "student");
  // Black's kings on 1 and 5 (the AI) against White's king on 14 (the
  // student), Black to move: the database's 3 pieces.
  const std::string position = "B:WK14:BK1,K5";
  const json started = client.request(
      {{"type", "new_game"}, {"game", "checkers"}, {"side", "second"}, {"position", position}});
  ASSERT_EQ(started["type"], "game_started") << started;
  EXPECT_EQ(started["state"]["start"], position);
  json state = started["state"];
  std::mt19937 rng(7);
  int ai_moves = 0;
  while (state["status"] == "ongoing") {
    if (state["to_move"] == 0) {
      state = client.receive_type("state");  // the AI's move, after its search
      ASSERT_TRUE(state.contains("ai")) << state;
      EXPECT_EQ(state["ai"]["source"], "endgame_db") << state;
      EXPECT_EQ(state["ai"]["agent"], "alphabeta");
      ++ai_moves;
    } else {
      state = client.request(
          {{"type", "move"}, {"game_id", state["game_id"]}, {"move", random_move(state, rng)}});
      ASSERT_EQ(state["type"], "state") << state;
    }
    ASSERT_LT(ai_moves, 60) << state;
  }
  // Two kings beat one, and the database plays the win out.
  EXPECT_EQ(state["status"], "win") << state;
  EXPECT_EQ(state["winner"], 0) << state;
  EXPECT_EQ(state["start"], position);
}

TEST(Server, ANewGameFromABadOrFinishedPositionIsRefused) {
  auto server = start(loopback_options(""));
  WsClient client(server->port());
  hello(client, "student");
  const json bad =
      client.request({{"type", "new_game"}, {"game", "checkers"}, {"position", "B:W99:B1"}});
  EXPECT_EQ(bad["type"], "error") << bad;
  EXPECT_EQ(bad["code"], "bad_position") << bad;
  const json over =
      client.request({{"type", "new_game"}, {"game", "tictactoe"}, {"position", "XXX/OO./..."}});
  EXPECT_EQ(over["type"], "error") << over;
  EXPECT_EQ(over["code"], "game_over") << over;
  // Tic-tac-toe from a position: O to move, and the AI (X) answers.
  const json started = client.request({{"type", "new_game"},
                                       {"game", "tictactoe"},
                                       {"side", "second"},
                                       {"position", "X../.../..."}});
  ASSERT_EQ(started["type"], "game_started") << started;
  EXPECT_EQ(started["state"]["start"], "X../.../...");
  EXPECT_EQ(started["state"]["to_move"], 1);
  EXPECT_TRUE(started["state"]["moves"].empty());
}

TEST(Server, HumanVersusHumanWithASpectatorWhoSeesEveryState) {
  auto server = start(loopback_options(""));
  WsClient alice(server->port()), bob(server->port()), carol(server->port());
  hello(alice, "alice");
  hello(bob, "bob");
  const json started = alice.request(
      {{"type", "new_game"}, {"game", "tictactoe"}, {"opponent", "human"}, {"side", "first"}});
  ASSERT_EQ(started["type"], "game_started");
  const std::string game_id = started["game_id"];
  EXPECT_TRUE(started["state"]["players"][1].is_null());  // the open seat

  const json list = bob.request({{"type", "list_games"}});
  ASSERT_EQ(list["type"], "game_list");
  bool listed_open = false;
  for (const auto& game : list["games"]) {
    listed_open = listed_open || (game["game_id"] == game_id && game["status"] == "open");
  }
  EXPECT_TRUE(listed_open) << list;

  const json watching = carol.request({{"type", "watch"}, {"game_id", game_id}});
  EXPECT_EQ(watching["type"], "state");
  const json joined = bob.request({{"type", "join"}, {"game_id", game_id}});
  ASSERT_EQ(joined["type"], "game_started") << joined;
  EXPECT_EQ(joined["you"], 1);
  EXPECT_EQ(alice.receive_type("state")["players"][1], "bob");
  EXPECT_EQ(carol.receive_type("state")["players"][1], "bob");

  // X takes the top row while O plays elsewhere: X wins on move 5.
  const std::vector<std::string> moves = {"0", "3", "1", "4", "2"};
  for (std::size_t i = 0; i < moves.size(); ++i) {
    WsClient& mover = i % 2 == 0 ? alice : bob;
    WsClient& other = i % 2 == 0 ? bob : alice;
    const json state = mover.request({{"type", "move"}, {"game_id", game_id}, {"move", moves[i]}});
    ASSERT_EQ(state["type"], "state") << state;
    EXPECT_EQ(other.receive_type("state")["moves"], state["moves"]);
    const json seen = carol.receive_type("state");
    EXPECT_EQ(seen["moves"].size(), i + 1) << "the spectator missed a state";
    EXPECT_EQ(seen["moves"], state["moves"]);
  }
  const json final_state = carol.request({{"type", "watch"}, {"game_id", game_id}});
  EXPECT_EQ(final_state["status"], "win");
  EXPECT_EQ(final_state["winner"], 0);
  EXPECT_EQ(final_state["position"], "XXX/OO./...");
}

TEST(Server, ResumeWithTheTokenAfterADisconnect) {
  auto server = start(loopback_options(""));
  std::string token, player, game_id;
  {
    WsClient client(server->port());
    const json welcome = hello(client, "alice");
    token = welcome["token"];
    player = welcome["player"];
    const json started = client.request({{"type", "new_game"}, {"game", "tictactoe"}});
    game_id = started["game_id"];
    client.request({{"type", "move"}, {"game_id", game_id}, {"move", "4"}});
    client.receive_type("state");  // the AI's reply
  }                                // the connection drops without a close frame
  WsClient client(server->port());
  const json bad = client.request({{"type", "hello"}, {"protocol", 1}, {"token", "0000"}});
  EXPECT_EQ(bad["code"], "unauthorized");
  const json welcome = client.request({{"type", "hello"}, {"protocol", 1}, {"token", token}});
  EXPECT_EQ(welcome["player"], player);
  const json resumed = client.receive_type("game_started");
  EXPECT_EQ(resumed["game_id"], game_id);
  EXPECT_EQ(resumed["resumed"], true);
  EXPECT_EQ(resumed["state"]["moves"].size(), 2u);
  std::mt19937 rng(7);
  const json final_state = play_out_against_ai(client, resumed["state"], resumed["you"], rng);
  EXPECT_NE(final_state["status"], "ongoing");
}

TEST_P(ServerOnBothTest, NewGameIdsExceedEveryIdOnFileWhateverTheClock) {
  // A finished game whose id is far ahead of today's clock (a clock set back
  // since, or a random id from the first server): new ids must still be new.
  const std::string db = database_.url();
  const std::string ahead = "gfff0000000000000";
  {
    auto store = store::GameStore::open(db);
    ASSERT_TRUE(store.ok()) << store.error();
    store::StoredGame game;
    game.id = ahead;
    game.game = "tictactoe";
    game.seats = {"p1", "p2"};
    (*store)->save_game(game);
    (*store)->finish_game(ahead, store::GameStatus::kDraw, -1, "");
  }
  auto server = start(loopback_options(db));
  WsClient client(server->port());
  hello(client, "later");
  std::string previous = ahead;
  for (int i = 0; i < 3; ++i) {
    const json started =
        client.request({{"type", "new_game"}, {"game", "tictactoe"}, {"opponent", "human"}});
    ASSERT_EQ(started["type"], "game_started") << started;
    const std::string id = started["game_id"];
    EXPECT_EQ(id.size(), ahead.size()) << id;
    EXPECT_GT(id, previous);
    previous = id;
  }
}

TEST_P(ServerOnBothTest, AGameSurvivesAServerRestart) {
  const std::string db = database_.url();
  ServerOptions options = loopback_options(db);
  std::string token, game_id;
  json state;
  {
    auto server = start(options);
    WsClient client(server->port());
    token = hello(client, "alice")["token"];
    const json started = client.request({{"type", "new_game"}, {"game", "tictactoe"}});
    game_id = started["game_id"];
    client.request({{"type", "move"}, {"game_id", game_id}, {"move", "0"}});
    state = client.receive_type("state");
    ASSERT_EQ(state["moves"].size(), 2u);
    std::thread stopper([&] { server->stop(); });
    const auto close = client.wait_close();
    stopper.join();
    EXPECT_EQ(close.code, 1012);  // service restart
    EXPECT_EQ(close.reason, "service restart");
  }
  auto server = start(options);
  WsClient client(server->port());
  const json welcome = client.request({{"type", "hello"}, {"protocol", 1}, {"token", token}});
  ASSERT_EQ(welcome["type"], "welcome") << welcome;
  const json resumed = client.receive_type("game_started");
  EXPECT_EQ(resumed["game_id"], game_id);
  EXPECT_EQ(resumed["state"]["moves"], state["moves"]);
  EXPECT_EQ(resumed["state"]["position"], state["position"]);
  std::mt19937 rng(99);
  const json final_state = play_out_against_ai(client, resumed["state"], resumed["you"], rng);
  EXPECT_NE(final_state["status"], "ongoing");
  client.close();
  server->stop();
  // The finished game is no longer restored.
  auto again = start(options);
  WsClient late(again->port());
  late.request({{"type", "hello"}, {"protocol", 1}, {"token", token}});
  const json list = late.request({{"type", "list_games"}});
  EXPECT_TRUE(list["games"].empty()) << list;
}

// Every error code, provoked; after each the same connection still plays.
class ErrorCodes : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerOptions options = loopback_options("");
    options.max_games_per_connection = 2;
    server_ = start(options);
    client_ = std::make_unique<WsClient>(server_->port());
  }

  void expect_error(const json& request, const std::string& code) {
    const json reply = client_->request(request);
    EXPECT_EQ(reply["type"], "error") << request << " -> " << reply;
    EXPECT_EQ(reply["code"], code) << request << " -> " << reply;
    EXPECT_FALSE(reply.value("message", "").empty());
    plays_a_legal_move();
  }

  // Resigns the current game if it is still on and starts a new one (you move first).
  void fresh_game() {
    if (!game_id_.empty() && state_["status"] == "ongoing") {
      client_->request({{"type", "resign"}, {"game_id", game_id_}});
    }
    const json started = client_->request({{"type", "new_game"}, {"game", "tictactoe"}});
    ASSERT_EQ(started["type"], "game_started") << started;
    game_id_ = started["game_id"];
    state_ = started["state"];
  }

  // Makes one legal move in the current game (a new one when it is over).
  void plays_a_legal_move() {
    if (!said_hello_) return;
    if (game_id_.empty() || state_["status"] != "ongoing") {
      const json started = client_->request({{"type", "new_game"}, {"game", "tictactoe"}});
      ASSERT_EQ(started["type"], "game_started") << started;
      game_id_ = started["game_id"];
      state_ = started["state"];
    }
    const std::string move = state_["legal_moves"][0];
    state_ = client_->request({{"type", "move"}, {"game_id", game_id_}, {"move", move}});
    ASSERT_EQ(state_["type"], "state") << state_;
    if (state_["status"] == "ongoing") state_ = client_->receive_type("state");
  }

  std::unique_ptr<Server> server_;
  std::unique_ptr<WsClient> client_;
  bool said_hello_ = false;
  std::string game_id_;
  json state_;
};

TEST_F(ErrorCodes, EachIsReportedAndTheConnectionStaysUsable) {
  expect_error({{"type", "new_game"}, {"game", "tictactoe"}}, "unauthorized");  // no hello yet
  hello(*client_, "eve");
  said_hello_ = true;
  plays_a_legal_move();

  client_->send_text("{this is not json");
  EXPECT_EQ(client_->receive()["code"], "bad_json");
  plays_a_legal_move();
  expect_error({{"type", "move"}, {"game_id", game_id_}}, "bad_message");  // no move
  expect_error({{"type", "move"}, {"game_id", game_id_}, {"move", 4}}, "bad_message");
  expect_error({{"type", "teleport"}}, "unknown_type");
  expect_error({{"type", "new_game"}, {"game", "chess"}}, "unknown_game");
  expect_error({{"type", "move"}, {"game_id", "g-nope"}, {"move", "4"}}, "not_found");
  expect_error({{"type", "watch"}, {"game_id", "g-nope"}}, "not_found");
  expect_error({{"type", "new_game"}, {"game", "tictactoe"}, {"model", "no-such-model"}},
               "not_found");
  expect_error({{"type", "analyze"}, {"game", "tictactoe"}, {"position", "XXXX"}}, "bad_position");
  expect_error({{"type", "analyze"}, {"game", "tictactoe"}, {"position", "XXX/OO./..."}},
               "game_over");

  // Moves that the game refuses: a taken cell, a cell off the board, out of turn.
  fresh_game();
  state_ = client_->request({{"type", "move"}, {"game_id", game_id_}, {"move", "4"}});
  state_ = client_->receive_type("state");
  const std::string taken = "4";
  expect_error({{"type", "move"}, {"game_id", game_id_}, {"move", taken}}, "illegal_move");
  expect_error({{"type", "move"}, {"game_id", game_id_}, {"move", "9"}}, "illegal_move");

  // not_your_turn: a human game whose second seat is open, then taken by another.
  const json open = client_->request(
      {{"type", "new_game"}, {"game", "tictactoe"}, {"opponent", "human"}, {"side", "second"}});
  const std::string human_game = open["game_id"];
  expect_error({{"type", "move"}, {"game_id", human_game}, {"move", "4"}}, "not_your_turn");
  expect_error({{"type", "join"}, {"game_id", human_game}}, "game_full");  // own game
  WsClient other(server_->port());
  hello(other, "mallory");
  EXPECT_EQ(other.request({{"type", "join"}, {"game_id", human_game}})["type"], "game_started");
  expect_error({{"type", "move"}, {"game_id", human_game}, {"move", "4"}}, "not_your_turn");
  // A spectator (or any non-player) cannot move.
  const json refused = other.request({{"type", "move"}, {"game_id", game_id_}, {"move", "8"}});
  EXPECT_EQ(refused["code"], "unauthorized") << refused;
  WsClient third(server_->port());
  hello(third, "trent");
  EXPECT_EQ(third.request({{"type", "join"}, {"game_id", human_game}})["code"], "game_full");

  // too_many_games: the limit is 2 ongoing games (the AI game and the human one).
  if (state_["status"] != "ongoing") plays_a_legal_move();
  expect_error({{"type", "new_game"}, {"game", "tictactoe"}}, "too_many_games");
  // game_over: resign the human game, then move in it.
  EXPECT_EQ(client_->request({{"type", "resign"}, {"game_id", human_game}})["status"], "win");
  expect_error({{"type", "move"}, {"game_id", human_game}, {"move", "0"}}, "game_over");
  expect_error({{"type", "resign"}, {"game_id", human_game}}, "game_over");
}

TEST(Limits, AFrameOverTheSizeLimitGetsTooLargeAndACloseFrame) {
  ServerOptions options = loopback_options("");
  options.max_frame_bytes = 1024;
  auto server = start(options);
  WsClient client(server->port());
  const std::string token = hello(client, "big")["token"];
  // Just under the limit is served (an error for the unknown type, not a close).
  json padded = {{"type", "noop"}, {"pad", std::string(900, 'x')}};
  client.send(padded);
  EXPECT_EQ(client.receive()["code"], "unknown_type");
  client.send_text(json({{"type", "list_games"}, {"pad", std::string(5000, 'x')}}).dump());
  const json error = client.receive();
  EXPECT_EQ(error["code"], "too_large") << error;
  EXPECT_EQ(client.wait_close().code, 1009);  // message too big
  // The player is not lost: a new connection resumes it and plays.
  WsClient again(server->port());
  EXPECT_EQ(again.request({{"type", "hello"}, {"protocol", 1}, {"token", token}})["type"],
            "welcome");
  const json started = again.request({{"type", "new_game"}, {"game", "tictactoe"}});
  EXPECT_EQ(again.request(first_move(started))["type"], "state");
}

TEST(Limits, RateLimitRefusesThenAFloodCloses) {
  ServerOptions options = loopback_options("");
  options.max_messages_per_second = 20;
  auto server = start(options);
  {
    WsClient client(server->port());
    hello(client, "fast");
    const json started = client.request({{"type", "new_game"}, {"game", "tictactoe"}});
    // 25 requests at once: the burst of 20 (less the two above) is served, then refusals.
    for (int i = 0; i < 25; ++i) client.send({{"type", "list_games"}});
    int served = 0, limited = 0;
    for (int i = 0; i < 25; ++i) {
      const json reply = client.receive();
      (reply["type"] == "game_list" ? served : limited) += 1;
      if (reply["type"] == "error") {
        EXPECT_EQ(reply["code"], "rate_limited");
      }
    }
    EXPECT_GE(limited, 5);
    EXPECT_GE(served, 15);
    // After a pause the same connection plays again.
    std::this_thread::sleep_for(std::chrono::milliseconds(1100));
    EXPECT_EQ(client.request(first_move(started))["type"], "state");
  }
  WsClient flooder(server->port());
  for (int i = 0; i < 100; ++i) flooder.send({{"type", "list_games"}});
  EXPECT_EQ(flooder.wait_close().code, 1008);  // policy violation
}

TEST(Limits, AClientThatDoesNotReadIsDroppedAndTheServerGoesOn) {
  ServerOptions options = loopback_options("");
  options.max_messages_per_second = 1000000;
  auto server = start(options);
  WsClient hoarder(server->port());
  hello(hoarder, "hoarder");
  for (int i = 0; i < 16; ++i) {  // open games make each game_list reply about 1.6 KB
    hoarder.request({{"type", "new_game"}, {"game", "tictactoe"}, {"opponent", "human"}});
  }
  hoarder.set_receive_buffer(4096);
  // 8,000 replies are some 13 MB: more than the server queues for one client
  // (4 MiB) plus what the kernel's socket buffers hold.
  constexpr int kRequests = 8000;
  int sent = 0;
  try {
    for (; sent < kRequests; ++sent) hoarder.send({{"type", "list_games"}});
  } catch (const std::runtime_error&) {
    // The server dropped the connection while we were still sending.
  }
  EXPECT_GT(sent, 100);
  // The hoarder is still open on this side, unread; the server lets it go.
  // (The health request's own connection is the one left.)
  int connections = -1;
  for (int attempt = 0; attempt < 100; ++attempt) {
    const auto health = json::parse(http_get(server->port(), "/healthz").body);
    connections = health["connections"].get<int>();
    if (connections <= 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(connections, 1) << "the server kept the client that does not read";
  // And goes on serving.
  WsClient next(server->port());
  hello(next, "next");
}

TEST(Limits, ConnectionsBeyondTheLimitAreRefused) {
  ServerOptions options = loopback_options("");
  options.max_connections = 3;
  auto server = start(options);
  std::vector<std::unique_ptr<WsClient>> clients;
  for (int i = 0; i < 3; ++i) clients.push_back(std::make_unique<WsClient>(server->port()));
  try {
    WsClient fourth(server->port());
    ADD_FAILURE() << "a fourth connection was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("503"), std::string::npos) << e.what();
  }
  hello(*clients[0], "still-served");
  clients[2]->close();
  clients.pop_back();
  // The slot frees once the server has seen the close.
  for (int attempt = 0;; ++attempt) {
    try {
      WsClient again(server->port());
      hello(again, "later");
      break;
    } catch (const std::runtime_error&) {
      ASSERT_LT(attempt, 50) << "the freed slot was never reused";
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
}

TEST(Limits, GamesPerConnection) {
  ServerOptions options = loopback_options("");
  options.max_games_per_connection = 2;
  auto server = start(options);
  WsClient client(server->port());
  hello(client, "busy");
  const json first = client.request({{"type", "new_game"}, {"game", "tictactoe"}});
  client.request({{"type", "new_game"}, {"game", "tictactoe"}, {"opponent", "human"}});
  EXPECT_EQ(client.request({{"type", "new_game"}, {"game", "tictactoe"}})["code"],
            "too_many_games");
  client.request({{"type", "resign"}, {"game_id", first["game_id"]}});
  EXPECT_EQ(client.request({{"type", "new_game"}, {"game", "tictactoe"}})["type"], "game_started");
}

// A checkers AI without a model searches for a fixed time; with one I/O thread the
// server must still answer other requests meanwhile (the search runs on a worker).
TEST(Server, AnAiSearchDoesNotHoldUpTheIoThread) {
  ServerOptions options = loopback_options("");
  options.threads = 1;
  options.ai_movetime = 0.6;
  auto server = start(options);
  WsClient client(server->port());
  hello(client, "patient");
  const json started = client.request(
      {{"type", "new_game"}, {"game", "checkers"}, {"opponent", "ai"}, {"side", "first"}});
  ASSERT_EQ(started["type"], "game_started") << started.dump();
  const std::string game_id = started["game_id"];
  const json moved = client.request(first_move(started));
  ASSERT_EQ(moved["type"], "state") << moved.dump();
  const auto asked = std::chrono::steady_clock::now();
  const json listed = client.request({{"type", "list_games"}});
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - asked).count();
  EXPECT_EQ(listed["type"], "game_list") << listed.dump();
  EXPECT_LT(waited, 0.3) << "list_games waited for the AI's search";
  const json reply = client.receive_type("state");  // the AI's move, when its search ends
  EXPECT_EQ(reply["moves"].size(), 2u);
  EXPECT_EQ(reply["ai"]["source"], "search");
  EXPECT_EQ(reply["to_move"], 0);
}

TEST(WsClientDeadline, AServerThatNeverAnswersFailsTheTestInsteadOfHangingIt) {
  // A listening socket that completes TCP connections (the kernel does) but
  // never answers the WebSocket upgrade: the client must give up at its deadline.
  boost::asio::io_context io;
  boost::asio::ip::tcp::acceptor silent(
      io, {boost::asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(0)});
  const auto port = silent.local_endpoint().port();
  const auto start = std::chrono::steady_clock::now();
  try {
    WsClient client(port, 0.3);
    ADD_FAILURE() << "the handshake succeeded against a silent socket";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("handshake"), std::string::npos) << e.what();
  }
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(waited, 0.25);
  EXPECT_LT(waited, 5.0);
}

TEST(Http, ServesTheWebClientHealthAndGames) {
  auto server = start(loopback_options(""));
  const auto index = http_get(server->port(), "/");
  EXPECT_EQ(index.status, 200);
  EXPECT_EQ(index.content_type, "text/html; charset=utf-8");
  EXPECT_NE(index.body.find("<html"), std::string::npos);
  const auto script = http_get(server->port(), "/js/app.js");
  EXPECT_EQ(script.status, 200);
  EXPECT_EQ(script.content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(http_get(server->port(), "/../server/server.cc").status, 400);
  EXPECT_EQ(http_get(server->port(), "/js/../../README.md").status, 400);
  EXPECT_EQ(http_get(server->port(), "/missing.html").status, 404);
  const auto health = http_get(server->port(), "/healthz");
  EXPECT_EQ(health.status, 200);
  EXPECT_EQ(json::parse(health.body)["status"], "ok");
  EXPECT_GE(json::parse(health.body)["sqlite_memory_bytes"].get<std::int64_t>(), 0);
  EXPECT_TRUE(json::parse(health.body)["database"].is_null());  // it keeps none
  const auto games = json::parse(http_get(server->port(), "/api/games").body);
  EXPECT_EQ(games["games"][0]["name"], "tictactoe");
  EXPECT_TRUE(games["active"].is_array());
}

TEST(Analyze, GivesAValueForEveryLegalMove) {
  auto server = start(loopback_options(""));
  WsClient client(server->port());
  // X to move can win at once in cell 2: its value is the best, +1.
  const json analysis =
      client.request({{"type", "analyze"}, {"game", "tictactoe"}, {"position", "XX./OO./..."}});
  ASSERT_EQ(analysis["type"], "analysis") << analysis;
  EXPECT_EQ(analysis["q"].size(), 5u);
  EXPECT_EQ(analysis["best"], "2");
  EXPECT_TRUE(analysis["visits"].is_object());
}

}  // namespace
}  // namespace tabula::server
