// Several `tabula serve` instances over one PostgreSQL behind haproxy, as a
// host runs them (docs/deploy.md): one real PostgreSQL database, three real
// instances on loopback ports, Debian's haproxy in front with a test-local
// configuration, clients over real WebSockets, instances killed with SIGKILL.
// What is checked is what players, watchers and tournament hosts see, and
// what the database holds afterwards (read with psql, not through the store).
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "server/test_bot.h"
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

unsigned short free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address);
  socklen_t length = sizeof address;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  ::close(fd);
  return ntohs(address.sin_port);
}

std::string haproxy_binary() {
  for (const char* path : {"/usr/sbin/haproxy", "/usr/bin/haproxy"}) {
    if (::access(path, X_OK) == 0) return path;
  }
  return "";
}

// One PostgreSQL database, `size` instances and haproxy in front of them.
class Deployment {
 public:
  Deployment(const ScratchDir& scratch, int size, const TestDatabase& database)
      : scratch_(scratch), db_(database.url()) {
    for (int i = 0; i < size; ++i) start_instance(i);
    start_balancer();
  }
  ~Deployment() {
    for (auto& instance : instances_) {
      if (instance.pid > 0) {
        ::kill(instance.pid, SIGTERM);
        tabula::testing::wait_exit(instance.pid, 15);
      }
    }
    if (haproxy_ > 0) {
      ::kill(haproxy_, SIGTERM);
      tabula::testing::wait_exit(haproxy_, 5);
    }
  }

  unsigned short port(int i) const { return instances_[i].port; }
  unsigned short balancer() const { return balancer_; }
  const std::string& name(int i) const { return instances_[i].name; }
  int size() const { return static_cast<int>(instances_.size()); }
  json health(int i) const { return json::parse(http_get(port(i), "/healthz").body); }
  void kill(int i) {
    ASSERT_EQ(::kill(instances_[i].pid, SIGKILL), 0);
    ::waitpid(instances_[i].pid, nullptr, 0);
    instances_[i].pid = -1;
  }
  // SIGSTOP, and back once the kernel says it is stopped (state T).
  void pause(int i) {
    ASSERT_EQ(::kill(instances_[i].pid, SIGSTOP), 0);
    const std::string stat = "/proc/" + std::to_string(instances_[i].pid) + "/stat";
    for (int tries = 0; tries < 1000; ++tries) {
      std::ifstream in(stat);
      std::string text((std::istreambuf_iterator<char>(in)), {});
      const auto close = text.rfind(')');
      if (close != std::string::npos && close + 2 < text.size() && text[close + 2] == 'T') return;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    FAIL() << instances_[i].name << " did not stop";
  }
  void resume(int i) { ASSERT_EQ(::kill(instances_[i].pid, SIGCONT), 0); }
  std::string log(int i) const {
    std::ifstream in(scratch_.file(instances_[i].name + ".log"));
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

 private:
  struct Instance {
    std::string name;
    pid_t pid = -1;
    unsigned short port = 0;
  };

  void start_instance(int i) {
    Instance instance;
    instance.name = "i";
    instance.name += std::to_string(i + 1);
    auto served =
        tabula::testing::spawn_server(tabula::testing::tabula_binary(),
                                      {"serve", "--db", db_, "--port", "0", "--instance",
                                       instance.name, "--no-train", "--lease-seconds", "1.5"},
                                      "", {}, scratch_.file(instance.name + ".log"));
    ASSERT_GT(served.port, 0) << instance.name << ": " << served.output;
    instance.pid = served.pid;
    instance.port = served.port;
    instances_.push_back(instance);
  }

  // haproxy as docs/deploy.md configures it: HTTP health checks on
  // /healthz, WebSocket upgrades passed through, tunnels kept for an hour.
  void start_balancer() {
    const std::string haproxy = haproxy_binary();
    ASSERT_FALSE(haproxy.empty()) << "haproxy is not installed (scripts/setup installs it)";
    balancer_ = free_port();
    const std::string config = scratch_.file("haproxy.cfg");
    {
      std::ofstream out(config);
      out << "global\n  maxconn 4096\n"
          << "defaults\n  mode http\n  timeout connect 2s\n  timeout client 60s\n"
          << "  timeout server 60s\n  timeout tunnel 1h\n  option redispatch\n  retries 3\n"
          << "frontend tabula\n  bind 127.0.0.1:" << balancer_ << "\n  default_backend servers\n"
          << "backend servers\n  balance roundrobin\n  option httpchk GET /healthz\n"
          << "  default-server inter 300ms fall 2 rise 1\n";
      for (const auto& instance : instances_) {
        out << "  server " << instance.name << " 127.0.0.1:" << instance.port << " check\n";
      }
    }
    haproxy_ = ::fork();
    if (haproxy_ == 0) {
      const std::string log = scratch_.file("haproxy.log");
      std::freopen(log.c_str(), "w", stdout);
      std::freopen(log.c_str(), "a", stderr);
      ::execl(haproxy.c_str(), "haproxy", "-db", "-f", config.c_str(), nullptr);
      ::_exit(127);
    }
    // Up once it answers and has found every instance healthy.
    std::set<std::string> answered;
    for (int i = 0; i < 200 && static_cast<int>(answered.size()) < size(); ++i) {
      try {
        const auto reply = http_get(balancer_, "/healthz");
        if (reply.status == 200) answered.insert(json::parse(reply.body)["instance"]);
      } catch (const std::exception&) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ASSERT_EQ(static_cast<int>(answered.size()), size()) << "haproxy did not reach every instance";
  }

  const ScratchDir& scratch_;
  std::string db_;
  std::vector<Instance> instances_;
  pid_t haproxy_ = -1;
  unsigned short balancer_ = 0;
};

json hello(WsClient& client, const std::string& name) {
  return client.request({{"type", "hello"}, {"protocol", 1}, {"name", name}});
}

// Sends `message` until the answer is not `code` (a game another instance
// has not heard of yet: not_found; an owner being replaced: unavailable).
json request_until_not(WsClient& client, const json& message, const std::string& code,
                       double seconds = 10) {
  const auto deadline = SteadyClock::now() + std::chrono::duration<double>(seconds);
  json reply;
  do {
    reply = client.request(message);
    if (reply.value("code", "") != code) return reply;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  } while (SteadyClock::now() < deadline);
  return reply;
}

class ClusterTest : public ::testing::Test {
 protected:
  ScratchDir scratch_{"tabula_cluster_"};
  TestDatabase database_{store::Backend::kPostgres, scratch_};
};

// Two people on two instances play a whole game of checkers; a watcher on the
// third sees every move in order; the same move sent through two instances at
// once is applied once; the balancer spreads its clients over all three.
TEST_F(ClusterTest, TwoPlayersOnTwoInstancesAndAWatcherOnTheThirdAreOneGame) {
  Deployment deployment(scratch_, 3, database_);
  std::set<std::string> through_balancer;
  for (int i = 0; i < 6; ++i) {
    through_balancer.insert(
        json::parse(http_get(deployment.balancer(), "/healthz").body)["instance"]);
  }
  EXPECT_EQ(through_balancer.size(), 3u) << "roundrobin through haproxy reaches every instance";

  WsClient alice(deployment.port(0)), bob(deployment.port(1)), watcher(deployment.port(2));
  const std::string token = hello(alice, "alice")["token"];
  hello(bob, "bob");
  const json started = alice.request(
      {{"type", "new_game"}, {"game", "checkers"}, {"opponent", "human"}, {"side", "first"}});
  const std::string game = started["game_id"];
  const json joined = request_until_not(bob, {{"type", "join"}, {"game_id", game}}, "not_found");
  ASSERT_EQ(joined["type"], "game_started") << joined;
  EXPECT_EQ(joined["you"], 1);
  // The watcher's instance has heard of the join (or hears of it next).
  const json watched =
      request_until_not(watcher, {{"type", "watch"}, {"game_id", game}}, "not_found");
  ASSERT_EQ(watched["type"], "state") << watched;
  // Alice also on the third instance, for the same move sent twice at once.
  WsClient alice_again(deployment.port(2));
  ASSERT_EQ(alice_again.request({{"type", "hello"}, {"protocol", 1}, {"token", token}})["type"],
            "welcome");

  json state = joined["state"];
  std::vector<std::string> moves;
  int duplicates_sent = 0;
  while (state["status"] == "ongoing" && moves.size() < 300) {
    const int mover = state["to_move"];
    const std::string move = state["legal_moves"][0];
    WsClient& client = mover == 0 ? alice : bob;
    if (mover == 0 && moves.size() == 10) {
      // The same move through the owner's instance and through another.
      alice.send({{"type", "move"}, {"game_id", game}, {"move", move}, {"id", 501}});
      alice_again.send({{"type", "move"}, {"game_id", game}, {"move", move}, {"id", 502}});
      json first, second;
      do first = alice.receive();
      while (first.value("id", 0) != 501);
      do second = alice_again.receive();
      while (second.value("id", 0) != 502);
      const int applied = (first["type"] == "state") + (second["type"] == "state");
      EXPECT_EQ(applied, 1) << first << "\n" << second;
      const json& refused = first["type"] == "state" ? second : first;
      EXPECT_EQ(refused["type"], "error") << refused;
      state = first["type"] == "state" ? first : second;
      ++duplicates_sent;
    } else {
      state = client.request({{"type", "move"}, {"game_id", game}, {"move", move}});
      ASSERT_EQ(state["type"], "state") << state;
    }
    moves = state["moves"].get<std::vector<std::string>>();
  }
  ASSERT_EQ(duplicates_sent, 1);
  if (state["status"] == "ongoing") {  // a long draw: ended by a resignation
    state = alice.request({{"type", "resign"}, {"game_id", game}});
  }
  ASSERT_NE(state["status"], "ongoing") << state;

  // The watcher saw every move, one at a time, in order, and the end.
  std::size_t seen = watched["moves"].size();
  json last = watched;
  while (last["status"] == "ongoing") {
    last = watcher.receive_type("state");
    const std::size_t now = last["moves"].size();
    EXPECT_TRUE(now == seen || now == seen + 1) << "from " << seen << " to " << now;
    for (std::size_t i = 0; i < now; ++i) ASSERT_EQ(last["moves"][i], moves[i]) << i;
    seen = now;
  }
  EXPECT_EQ(seen, moves.size());
  EXPECT_EQ(last["status"], state["status"]);

  // The database has each move once, in order, and the game's end.
  for (int i = 0; i < 300; ++i) {
    if (database_.query("SELECT status FROM games WHERE id = '" + game + "'") != "ongoing") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(database_.query("SELECT status FROM games WHERE id = '" + game + "'"),
            std::string(state["status"]));
  const auto rows = database_.rows("SELECT ply, move FROM game_moves WHERE game_id = '" + game +
                                   "' ORDER BY ply");
  ASSERT_EQ(rows.size(), moves.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i], std::to_string(i) + "|" + moves[i]);
  }
  EXPECT_EQ(database_.query("SELECT owner FROM games WHERE id = '" + game + "'"), "i1");
  EXPECT_GE(deployment.health(1)["cluster"]["forwarded"].get<int>(), 1);
  EXPECT_EQ(deployment.health(0)["instance"], "i1");
}

// SIGKILL of the instance that runs a game: its players come back through
// the balancer with their tokens, another instance has taken the game over
// from its committed moves, and it is played to the end, no move twice.
TEST_F(ClusterTest, KillingTheOwnerOfAGameLosesNoCommittedMoveAndTheGameGoesOn) {
  Deployment deployment(scratch_, 3, database_);
  std::string alice_token, bob_token, game;
  std::vector<std::string> moves;
  {
    WsClient alice(deployment.port(0)), bob(deployment.port(1));
    alice_token = hello(alice, "alice")["token"];
    bob_token = hello(bob, "bob")["token"];
    game = alice.request({{"type", "new_game"},
                          {"game", "checkers"},
                          {"opponent", "human"},
                          {"side", "first"}})["game_id"];
    const json joined = request_until_not(bob, {{"type", "join"}, {"game_id", game}}, "not_found");
    ASSERT_EQ(joined["type"], "game_started") << joined;
    json state = joined["state"];
    for (int ply = 0; ply < 12; ++ply) {
      WsClient& client = state["to_move"] == 0 ? alice : bob;
      const std::string move = state["legal_moves"][0];
      const json before = state;
      state = client.request({{"type", "move"}, {"game_id", game}, {"move", move}});
      ASSERT_EQ(state["type"], "state") << state << "\nafter " << before;
    }
    moves = state["moves"].get<std::vector<std::string>>();
    // What counts is what was committed: wait until the database holds it all.
    const std::string count = "SELECT COUNT(*) FROM game_moves WHERE game_id = '" + game + "'";
    for (int i = 0; i < 300 && database_.query(count) != "12"; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_EQ(database_.query(count), "12");
    deployment.kill(0);  // alice's connection and the game's owner
  }
  const auto killed = SteadyClock::now();
  WsClient alice(deployment.balancer()), bob(deployment.balancer());
  ASSERT_EQ(alice.request({{"type", "hello"}, {"protocol", 1}, {"token", alice_token}})["type"],
            "welcome");
  const json resumed = alice.receive_type("game_started");
  EXPECT_EQ(resumed["game_id"], game);
  EXPECT_EQ(resumed["state"]["moves"].get<std::vector<std::string>>(), moves);
  ASSERT_EQ(bob.request({{"type", "hello"}, {"protocol", 1}, {"token", bob_token}})["type"],
            "welcome");
  json state = resumed["state"];
  bool first_move = true;
  double failover_seconds = 0;
  while (state["status"] == "ongoing" && state["moves"].size() < 300) {
    WsClient& client = state["to_move"] == 0 ? alice : bob;
    state = request_until_not(
        client, {{"type", "move"}, {"game_id", game}, {"move", state["legal_moves"][0]}},
        "unavailable");
    ASSERT_EQ(state["type"], "state") << state;
    if (first_move) {
      failover_seconds = std::chrono::duration<double>(SteadyClock::now() - killed).count();
      first_move = false;
    }
  }
  // Within the lease (1.5 s here) and a heartbeat: the process's exit frees
  // its lock, which the others see at their next heartbeat.
  EXPECT_LT(failover_seconds, 3.0);
  if (state["status"] == "ongoing") state = alice.request({{"type", "resign"}, {"game_id", game}});
  ASSERT_NE(state["status"], "ongoing");
  const auto final_moves = state["moves"].get<std::vector<std::string>>();
  for (std::size_t i = 0; i < moves.size(); ++i) EXPECT_EQ(final_moves[i], moves[i]);
  for (int i = 0; i < 300; ++i) {
    if (database_.query("SELECT status FROM games WHERE id = '" + game + "'") != "ongoing") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const auto rows = database_.rows("SELECT ply, move FROM game_moves WHERE game_id = '" + game +
                                   "' ORDER BY ply");
  ASSERT_EQ(rows.size(), final_moves.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i], std::to_string(i) + "|" + final_moves[i]);
  }
  EXPECT_NE(database_.query("SELECT owner FROM games WHERE id = '" + game + "'"), "i1");
  std::cerr << "failover (kill -> first move accepted): " << failover_seconds << " s\n";
}

// An instance that hangs (SIGSTOP) keeps its connection and its lock, but
// stops beating: after the lease another takes its games; when it runs again
// it hears the new owner, registers again, and its own clients' moves in the
// game go to the new owner.
TEST_F(ClusterTest, AHungInstanceLosesItsGamesAfterTheLeaseAndFollowsTheNewOwner) {
  Deployment deployment(scratch_, 2, database_);
  WsClient alice(deployment.port(0)), bob(deployment.port(1));
  hello(alice, "alice");
  hello(bob, "bob");
  const std::string game = alice.request({{"type", "new_game"},
                                          {"game", "tictactoe"},
                                          {"opponent", "human"},
                                          {"side", "first"}})["game_id"];
  const json joined = request_until_not(bob, {{"type", "join"}, {"game_id", game}}, "not_found");
  ASSERT_EQ(joined["type"], "game_started") << joined;
  ASSERT_EQ(alice.request({{"type", "move"}, {"game_id", game}, {"move", "4"}})["type"], "state");
  // What is taken over is what was committed: the move first.
  const std::string count = "SELECT COUNT(*) FROM game_moves WHERE game_id = '" + game + "'";
  for (int i = 0; i < 300 && database_.query(count) != "1"; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(database_.query(count), "1");
  deployment.pause(0);
  const auto hung = SteadyClock::now();
  const json moved = request_until_not(bob, {{"type", "move"}, {"game_id", game}, {"move", "0"}},
                                       "unavailable", 15);
  const double seconds = std::chrono::duration<double>(SteadyClock::now() - hung).count();
  ASSERT_EQ(moved["type"], "state") << moved << deployment.log(1);
  EXPECT_EQ(moved["moves"], json({"4", "0"}));
  // Not before the lease (1.5 s) from its last heartbeat (one every 0.25 s):
  // its lock was held all along (a process that exits is taken in 0.25 s).
  EXPECT_GE(seconds, 1.25);
  EXPECT_LT(seconds, 5.0);
  EXPECT_EQ(database_.query("SELECT owner FROM games WHERE id = '" + game + "'"), "i2");
  deployment.resume(0);
  // Alice's connection to the instance that hung: her move goes to the new owner.
  const json again = request_until_not(alice, {{"type", "move"}, {"game_id", game}, {"move", "8"}},
                                       "unavailable", 10);
  ASSERT_EQ(again["type"], "state") << again << deployment.log(0);
  EXPECT_EQ(again["moves"], json({"4", "0", "8"}));
  for (int i = 0;
       i < 300 &&
       database_.rows("SELECT ply FROM game_moves WHERE game_id = '" + game + "'").size() < 3;
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(database_.rows("SELECT ply, move FROM game_moves WHERE game_id = '" + game +
                           "' ORDER BY ply"),
            (std::vector<std::string>{"0|4", "1|0", "2|8"}));
  // It beats again, under its name.
  json health;
  for (int i = 0; i < 100; ++i) {
    health = deployment.health(0);
    if (health["cluster"]["instances_alive"] == 2) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(health["cluster"]["instances_alive"], 2) << health;
  EXPECT_EQ(health["owned_games"], 0) << health;
}

// A round robin whose bots sit on all three instances; SIGKILL of the
// director's instance halfway: another takes the director over and the
// tournament completes, one result per slot, nobody charged for the gap, and
// its standings are those the games give.
TEST_F(ClusterTest, KillingTheDirectorsInstanceMidTournamentCompletesItOncePerSlot) {
  const std::vector<std::string> names = {"ann", "bob", "cid", "dot"};
  const Accounts accounts = make_accounts(database_.url(), names);
  Deployment deployment(scratch_, 3, database_);
  int director = -1;
  for (int i = 0; i < deployment.size(); ++i) {
    if (deployment.health(i)["director"] == true) director = i;
  }
  ASSERT_GE(director, 0) << "no instance runs the director";
  std::vector<std::unique_ptr<TestBot>> bots;
  for (const auto& [name, token] : accounts.bot_tokens) {
    bots.push_back(std::make_unique<TestBot>(deployment.balancer(), token, Behaviour::kFirstMove,
                                             std::chrono::milliseconds(20)));
  }
  // The admin on an instance that is not the director's: its requests are
  // forwarded there (and it stays connected through the kill).
  const int admin_instance = (director + 1) % deployment.size();
  WsClient admin(deployment.port(admin_instance));
  ASSERT_EQ(hello_with(admin, accounts.admin_token)["admin"], true);
  const json created = admin.request({{"type", "create_tournament"},
                                      {"name", "spread"},
                                      {"game", "tictactoe"},
                                      {"entrants", names},
                                      {"games_per_pair", 4},
                                      {"move_time_ms", 3000},
                                      {"concurrency", 2}});
  ASSERT_EQ(created.value("games_total", 0), 24) << created;
  ASSERT_EQ(admin.request({{"type", "start_tournament"}, {"name", "spread"}})["status"], "running");
  const auto played = [&] {
    return request_until_not(admin, {{"type", "tournament"}, {"name", "spread"}}, "unavailable")
        .value("games_played", 0);
  };
  for (int i = 0; i < 2000 && played() < 10; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_GE(played(), 10);
  deployment.kill(director);
  json t;
  const auto deadline = SteadyClock::now() + std::chrono::seconds(90);
  while (SteadyClock::now() < deadline) {
    t = request_until_not(admin, {{"type", "tournament"}, {"name", "spread"}}, "unavailable");
    if (t.value("status", "") == "finished") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(t["status"], "finished") << t.dump(1) << deployment.log(admin_instance);
  EXPECT_EQ(t["games_played"], 24);
  int directors = 0;
  for (int i = 0; i < deployment.size(); ++i) {
    if (i != director) directors += deployment.health(i)["director"] == true;
  }
  EXPECT_EQ(directors, 1) << "one instance took the director over";
  bots.clear();
  // One game and one result per slot; nobody lost on time or by a disconnect.
  EXPECT_EQ(database_.query("SELECT COUNT(*) FROM tournament_games WHERE status IN ('win','draw')"),
            "24");
  EXPECT_EQ(database_.query("SELECT COUNT(DISTINCT game) FROM tournament_games"), "24");
  EXPECT_EQ(database_.query("SELECT COUNT(*) FROM games WHERE tournament != 0"), "24");
  EXPECT_EQ(database_.query("SELECT COUNT(*) FROM tournament_games WHERE reason IN "
                            "('timeout','disconnect','illegal_move')"),
            "0")
      << ::testing::PrintToString(
             database_.rows("SELECT s.game, s.reason, g.owner FROM tournament_games s JOIN games g "
                            "ON g.id = s.game "
                            "WHERE s.reason IN ('timeout','disconnect','illegal_move')"))
      << deployment.log(0) << deployment.log(1) << deployment.log(2);
  // The standings are those the recorded games give.
  std::map<std::string, double> points;
  for (const std::string& row : database_.rows(
           "SELECT a.name, b.name, s.status, s.winner FROM tournament_games s "
           "JOIN tournament_entrants a ON a.tournament = s.tournament AND a.entrant = s.first "
           "JOIN tournament_entrants b ON b.tournament = s.tournament AND b.entrant = s.second")) {
    std::vector<std::string> cells;
    std::size_t at = 0;
    for (std::size_t bar; (bar = row.find('|', at)) != std::string::npos; at = bar + 1) {
      cells.push_back(row.substr(at, bar - at));
    }
    cells.push_back(row.substr(at));
    ASSERT_EQ(cells.size(), 4u) << row;
    points[cells[0]] += 0;
    points[cells[1]] += 0;
    if (cells[2] == "draw") {
      points[cells[0]] += 0.5;
      points[cells[1]] += 0.5;
    } else {
      points[cells[cells[3] == "0" ? 0 : 1]] += 1;
    }
  }
  ASSERT_EQ(t["standings"].size(), names.size());
  for (const json& row : t["standings"]) {
    EXPECT_DOUBLE_EQ(row["points"].get<double>(), points[row["name"]]) << row;
  }
}

}  // namespace
}  // namespace tabula::server
