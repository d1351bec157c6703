// The I/O threads never wait on slow work (issue 24), end to end against the
// real server on loopback: a hello that must read accounts while the store's
// writer is held does not stop other games' moves; HTTP answers come from a
// cache with an ETag (304 when unchanged), bounded in bytes; traces are capped
// lower for callers without a player's token; HTTP clients beyond their rate
// get 429 with Retry-After; AI searches queued behind others still answer
// within their time limit.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <thread>

#include "server/accounts.h"
#include "server/gzip.h"
#include "server/io_mailbox.h"
#include "server/server.h"
#include "server/test_server.h"
#include "server/ws_client.h"
#include "store/accounts.h"
#include "store/database.h"
#include "tests/scratch_dir.h"

namespace tabula::server {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

json hello(WsClient& client, const std::string& name) {
  json welcome = client.request({{"type", "hello"}, {"protocol", 1}, {"name", name}});
  EXPECT_EQ(welcome["type"], "welcome") << welcome;
  return welcome;
}

// Plays one tic-tac-toe game against the AI with the first legal move each
// turn; returns the number of moves it made.
int play_one_game(WsClient& client) {
  json state =
      client.request({{"type", "new_game"}, {"game", "tictactoe"}, {"side", "first"}})["state"];
  int moves = 0;
  while (state["status"] == "ongoing") {
    state = client.request(
        {{"type", "move"}, {"game_id", state["game_id"]}, {"move", state["legal_moves"][0]}});
    EXPECT_EQ(state["type"], "state") << state;
    ++moves;
    if (state["status"] == "ongoing") state = client.receive_type("state");  // the AI's reply
  }
  return moves;
}

// `data` decompressed by Python's gzip module: a decoder independent of ours.
std::string gunzip_with_python(const std::string& data,
                               const tabula::testing::ScratchDir& scratch) {
  const std::string in = scratch.file("in.gz"), out = scratch.file("out");
  std::ofstream(in, std::ios::binary) << data;
  const std::string command =
      "/usr/bin/python3 -c \"import gzip,sys; open(sys.argv[2],'wb')"
      ".write(gzip.decompress(open(sys.argv[1],'rb').read()))\" " +
      in + " " + out;
  if (std::system(command.c_str()) != 0) return "(python could not decompress it)";
  std::ifstream file(out, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(file), {});
}

json health(unsigned short port) {
  return json::parse(http_get(port, "/healthz").body);
}

TEST(ServerIo, MovesOfOtherGamesFlowWhileTheStoreWriterIsHeld) {
  const tabula::testing::ScratchDir scratch("tabula_server_io_test_");
  const std::string db = scratch.file("tabula.db");
  std::string bot_token;
  {
    auto connection = store::open_database(db, store::Access::kWrite);
    ASSERT_TRUE(connection.ok()) << connection.error();
    store::AccountRepository accounts(**connection);
    auto bot = add_bot(accounts, "waiting");
    ASSERT_TRUE(bot.ok()) << bot.error();
    bot_token = bot->token;
  }
  ServerOptions options = loopback_options(db);
  options.threads = 1;  // one I/O thread: anything that blocks it stops every connection
  auto server = start(options);
  WsClient player(server->port(), /*timeout_seconds=*/2);
  hello(player, "mover");
  play_one_game(player);  // the AI is loaded, the store has written

  // Another connection holds SQLite's write lock; the next game record makes
  // the server's writer wait on it (its busy timeout is 5 s), holding the
  // store's connection.
  auto other = store::open_database(db, store::Access::kWrite);
  ASSERT_TRUE(other.ok()) << other.error();
  auto held = store::Transaction::begin(**other);
  ASSERT_TRUE(held.ok()) << held.error();
  play_one_game(player);
  std::this_thread::sleep_for(100ms);  // past the writer's 10 ms group commit

  // A bot says hello: its token must be looked up in the store.
  std::atomic<bool> welcomed = false;
  auto bot = std::async(std::launch::async, [&] {
    WsClient client(server->port());
    const json welcome = client.request({{"type", "hello"}, {"protocol", 1}, {"token", bot_token}});
    welcomed = true;
    return welcome;
  });
  std::this_thread::sleep_for(100ms);  // the hello is in
  // Meanwhile the player's moves are answered (each within the client's 2 s).
  int moves = 0;
  for (int game = 0; game < 5; ++game) moves += play_one_game(player);
  EXPECT_GE(moves, 15);
  EXPECT_FALSE(welcomed) << "the lookup did not wait on the store: the test shows nothing";

  held->reset();  // rolled back: the writer goes on, and so does the lookup
  const json welcome = bot.get();
  EXPECT_EQ(welcome["type"], "welcome") << welcome;
  EXPECT_EQ(welcome["bot"], true);
  // Nothing was lost: every game is on file once the writer has caught up.
  server->stop();
  auto connection = store::open_database(db, store::Access::kRead);
  ASSERT_TRUE(connection.ok()) << connection.error();
  auto count =
      store::query_int(**connection, "SELECT COUNT(*) FROM games WHERE status != 'ongoing'");
  ASSERT_TRUE(count.ok()) << count.error();
  EXPECT_EQ(*count, 7);
}

// A web root of our own, to change a file under the server.
struct WebRoot {
  explicit WebRoot(const tabula::testing::ScratchDir& scratch) : path(scratch.file("web")) {
    std::filesystem::create_directories(path + "/js");
    write("index.html", "<html><body>tabula</body></html>\n");
    write("js/app.js", "console.log('first');\n");
  }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(path + "/" + name) << text;
  }
  std::string path;
};

TEST(Gzip, WhatItWritesIsWhatPythonReadsBack) {
  const tabula::testing::ScratchDir scratch("tabula_server_io_test_");
  std::string json_text = "{\"episodes\":[";
  for (int i = 0; i < 5000; ++i) json_text += "{\"q\":" + std::to_string(i * 0.37) + "},";
  json_text += "{}]}";
  std::string noise(100'000, '\0');
  std::uint64_t x = 88172645463325252ull;
  for (char& c : noise) {  // xorshift: nothing to compress
    x ^= x << 13, x ^= x >> 7, x ^= x << 17;
    c = static_cast<char>(x);
  }
  for (const std::string& data : {std::string(), std::string("a"), json_text, noise}) {
    const std::string packed = gzip(data);
    EXPECT_EQ(gunzip_with_python(packed, scratch), data) << data.size() << " bytes";
  }
  EXPECT_LT(gzip(json_text).size() * 4, json_text.size());
}

TEST(Gzip, AcceptEncodingIsRead) {
  EXPECT_TRUE(accepts_gzip("gzip"));
  EXPECT_TRUE(accepts_gzip("gzip, deflate, br"));
  EXPECT_TRUE(accepts_gzip("br;q=1.0, gzip;q=0.8, *;q=0.1"));
  EXPECT_TRUE(accepts_gzip("*"));
  EXPECT_FALSE(accepts_gzip(""));
  EXPECT_FALSE(accepts_gzip("identity"));
  EXPECT_FALSE(accepts_gzip("br, deflate"));
  EXPECT_FALSE(accepts_gzip("gzip;q=0"));
  EXPECT_FALSE(accepts_gzip("gzip; q=0.000"));
  EXPECT_FALSE(accepts_gzip("xgzip, gzipped"));
}

TEST(ServerIo, StaticFilesCarryAnETagAndAnUnchangedOneIsA304) {
  const tabula::testing::ScratchDir scratch("tabula_server_io_test_");
  const WebRoot web(scratch);
  ServerOptions options = loopback_options("");
  options.web_root = web.path;
  auto server = start(options);
  const auto first = http_get(server->port(), "/js/app.js");
  ASSERT_EQ(first.status, 200);
  EXPECT_EQ(first.body, "console.log('first');\n");
  const std::string etag = first.headers.at("etag");
  EXPECT_EQ(etag.front(), '"');
  EXPECT_EQ(etag.back(), '"');
  EXPECT_EQ(http_get(server->port(), "/js/app.js").headers.at("etag"), etag);

  const auto unchanged = http_get(server->port(), "/js/app.js", {{"If-None-Match", etag}});
  EXPECT_EQ(unchanged.status, 304);
  EXPECT_TRUE(unchanged.body.empty());
  EXPECT_EQ(unchanged.headers.at("etag"), etag);
  EXPECT_EQ(http_get(server->port(), "/js/app.js", {{"If-None-Match", "\"x\", W/" + etag}}).status,
            304);
  EXPECT_EQ(http_get(server->port(), "/js/app.js", {{"If-None-Match", "\"other\""}}).status, 200);

  // A changed file (another size) is read anew, with another ETag.
  web.write("js/app.js", "console.log('second version');\n");
  const auto changed = http_get(server->port(), "/js/app.js", {{"If-None-Match", etag}});
  EXPECT_EQ(changed.status, 200);
  EXPECT_EQ(changed.body, "console.log('second version');\n");
  EXPECT_NE(changed.headers.at("etag"), etag);
  EXPECT_EQ(http_get(server->port(), "/").body, "<html><body>tabula</body></html>\n");
  EXPECT_EQ(http_get(server->port(), "/missing.js").status, 404);
}

TEST(ServerIo, ApiRequestsBeyondTheRateGet429WithRetryAfterHeldBackASecond) {
  ServerOptions options = loopback_options("");
  options.http_rate = 3;  // 3 a second, burst 3
  auto server = start(options);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(http_get(server->port(), "/api/games").status, 200) << i;
  const auto asked = std::chrono::steady_clock::now();
  const auto refused = http_get(server->port(), "/api/gridworld/trace?episodes=5");
  const auto waited = std::chrono::steady_clock::now() - asked;
  EXPECT_EQ(refused.status, 429);
  ASSERT_TRUE(refused.headers.contains("retry-after"));
  EXPECT_GE(std::stoi(refused.headers.at("retry-after")), 1);
  EXPECT_NE(refused.body.find("requests per second"), std::string::npos) << refused.body;
  // Held back, so that a client asking again at once cannot make the server
  // answer refusals as fast as it sends.
  EXPECT_GE(waited, 500ms);
  // Files (from memory) and health checks are not counted; WebSocket games go on.
  EXPECT_EQ(http_get(server->port(), "/js/app.js").status, 200);
  EXPECT_EQ(http_get(server->port(), "/healthz").status, 200);
  WsClient client(server->port());
  hello(client, "still here");
  std::this_thread::sleep_for(1100ms);  // a token or more again
  EXPECT_EQ(http_get(server->port(), "/api/games").status, 200);
}

TEST(ServerIo, TracesAreCachedWithinTheirBoundAndCappedForCallersWithoutAToken) {
  ServerOptions options = loopback_options("");
  options.trace_anonymous_steps = 20'000;
  options.trace_max_steps = 200'000;
  options.http_cache_bytes = 400 * 1024;
  auto server = start(options);
  const unsigned short port = server->port();

  // Over the anonymous cap (2,000 episodes are about 80,000 steps): refused,
  // saying how to ask for more.
  const std::string heavy = "/api/gridworld/trace?episodes=2000&seed=1";
  const auto capped = http_get(port, heavy);
  EXPECT_EQ(capped.status, 400);
  EXPECT_NE(capped.body.find("over 20000 steps"), std::string::npos) << capped.body;
  EXPECT_NE(capped.body.find("Authorization: Bearer"), std::string::npos) << capped.body;
  EXPECT_EQ(http_get(port, heavy, {{"Authorization", "Bearer not-a-token"}}).status, 400);
  // With a player's token the same query is answered.
  WsClient client(port);
  const std::string token = hello(client, "student")["token"];
  const std::vector<std::pair<std::string, std::string>> bearer = {
      {"Authorization", "Bearer " + token}};
  const auto full = http_get(port, heavy, bearer);
  ASSERT_EQ(full.status, 200) << full.body;
  EXPECT_EQ(json::parse(full.body)["episodes"].size(), 2000u);

  // The same query again (spelt otherwise) is computed once: the second
  // answer is the cache's, and with its ETag a 304.
  const std::string light = "/api/gridworld/trace?episodes=60&seed=1";
  const auto first = http_get(port, light);
  ASSERT_EQ(first.status, 200) << first.body;
  const json before = health(port);
  const auto again = http_get(port, "/api/gridworld/trace?seed=1&episodes=60");
  EXPECT_EQ(again.body, first.body);
  EXPECT_EQ(again.headers.at("etag"), first.headers.at("etag"));
  const json after = health(port);
  EXPECT_EQ(after["http_cache_misses"], before["http_cache_misses"]);
  EXPECT_EQ(after["http_cache_hits"].get<int>(), before["http_cache_hits"].get<int>() + 1);
  EXPECT_EQ(http_get(port, light, {{"If-None-Match", first.headers.at("etag")}}).status, 304);

  // A client that accepts gzip gets the same trace gzipped, with its own ETag.
  const auto packed = http_get(port, light, {{"Accept-Encoding", "gzip, deflate"}});
  ASSERT_EQ(packed.status, 200);
  EXPECT_EQ(packed.headers.at("content-encoding"), "gzip");
  EXPECT_EQ(packed.headers.at("vary"), "Accept-Encoding");
  EXPECT_EQ(first.headers.at("vary"), "Accept-Encoding");
  EXPECT_NE(packed.headers.at("etag"), first.headers.at("etag"));
  EXPECT_LT(packed.body.size() * 3, first.body.size());
  {
    const tabula::testing::ScratchDir scratch("tabula_server_io_test_");
    EXPECT_EQ(gunzip_with_python(packed.body, scratch), first.body);
  }
  EXPECT_EQ(http_get(port, light,
                     {{"Accept-Encoding", "gzip"}, {"If-None-Match", packed.headers.at("etag")}})
                .status,
            304);
  EXPECT_EQ(http_get(port, light, {{"If-None-Match", packed.headers.at("etag")}}).status, 200);

  // Many different traces: the cache keeps within its bound, dropping the oldest.
  for (int seed = 2; seed < 30; ++seed) {
    const auto answer =
        http_get(port, "/api/gridworld/trace?episodes=60&seed=" + std::to_string(seed));
    ASSERT_EQ(answer.status, 200) << answer.body;
    ASSERT_LE(health(port)["http_cache_bytes"].get<std::int64_t>(), 400 * 1024) << seed;
  }
  EXPECT_LT(health(port)["http_cache_entries"].get<int>(), 28);
  const json end = health(port);
  EXPECT_GE(end["http_cache_misses"].get<int>(), 28 + 2);
}

TEST(ServerIo, SearchesQueuedBehindOthersStillAnswerWithinTheirLimit) {
  // One search thread, four checkers games whose AI must search at once: run
  // one after another for their full 0.4 s they would take 1.6 s; each is
  // given what is left of its own limit when its turn comes.
  ServerOptions options = loopback_options("");
  options.ai_threads = 1;
  options.ai_movetime = 0.4;
  auto server = start(options);
  std::vector<std::unique_ptr<WsClient>> clients;
  std::vector<json> started;
  for (int i = 0; i < 4; ++i) {
    clients.push_back(std::make_unique<WsClient>(server->port()));
    hello(*clients.back(), "player" + std::to_string(i));
    started.push_back(clients.back()->request(
        {{"type", "new_game"}, {"game", "checkers"}, {"opponent", "ai"}, {"side", "first"}}));
    ASSERT_EQ(started.back()["type"], "game_started") << started.back();
  }
  const auto moved = std::chrono::steady_clock::now();
  for (int i = 0; i < 4; ++i) {
    clients[i]->send({{"type", "move"},
                      {"game_id", started[i]["game_id"]},
                      {"move", started[i]["state"]["legal_moves"][0]}});
  }
  for (auto& client : clients) {
    client->receive_type("state");  // the move
    const json reply = client->receive_type("state");
    EXPECT_EQ(reply["ai"]["source"], "search") << reply;
    EXPECT_EQ(reply["moves"].size(), 2u);
  }
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - moved).count();
  EXPECT_LT(waited, 1.2) << "the searches ran one after another, each for its whole limit";
}

TEST(ServerIo, ASilentConnectionIsPingedThenClosedButOneThatAnswersPingsStays) {
  ServerOptions options = loopback_options("");
  options.idle_timeout = 1.0;  // a ping after 0.5 s of silence, the close 0.5 s later
  auto server = start(options);
  WsClient listening(server->port());
  hello(listening, "spectator");
  WsClient deaf(server->port());
  hello(deaf, "vanished");
  EXPECT_EQ(health(server->port())["connections"], 3);  // the two and this request
  // The spectator reads (so its client answers the server's pings) but sends
  // nothing; the other neither reads nor sends.
  listening.set_timeout(0);
  auto reader = std::async(std::launch::async, [&] {
    try {
      listening.receive();
    } catch (const std::runtime_error&) {
    }
  });
  std::this_thread::sleep_for(2600ms);
  EXPECT_EQ(health(server->port())["connections"], 2) << "the silent one is closed, not the other";
  EXPECT_THROW(deaf.receive(), std::runtime_error);
  listening.abort();
  reader.get();
}

TEST(IoMailbox, RunsEveryJobOnTheIoThreadInTheOrderEachThreadPostedIt) {
  boost::asio::io_context io;
  auto guard = boost::asio::make_work_guard(io);
  IoMailbox mailbox(io);
  mailbox.start();
  std::thread runner([&] {
    on_io_thread = true;
    io.run();
  });
  constexpr int kPosters = 4, kJobs = 20'000;
  std::vector<std::vector<int>> seen(kPosters);  // touched by the I/O thread only
  std::atomic<int> done = 0, elsewhere = 0;
  std::vector<std::thread> posters;
  for (int p = 0; p < kPosters; ++p) {
    posters.emplace_back([&, p] {
      for (int i = 0; i < kJobs; ++i) {
        mailbox.post([&, p, i] {
          if (!on_io_thread) ++elsewhere;
          seen[p].push_back(i);
          ++done;
        });
      }
    });
  }
  for (auto& poster : posters) poster.join();
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (done < kPosters * kJobs && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(1ms);
  }
  mailbox.stop();
  guard.reset();
  io.stop();
  runner.join();
  EXPECT_EQ(done, kPosters * kJobs);
  EXPECT_EQ(elsewhere, 0);
  std::vector<int> in_order(kJobs);
  for (int i = 0; i < kJobs; ++i) in_order[i] = i;
  for (int p = 0; p < kPosters; ++p) EXPECT_EQ(seen[p], in_order) << "poster " << p;
}

}  // namespace
}  // namespace tabula::server
