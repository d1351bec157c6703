// Two `tabula serve` instances over one PostgreSQL (issue 26), for the two
// figures of a server of several that server_load does not give:
//
//   --latency N    N moves of a tic-tac-toe game between two people, first
//                  both on the game's instance, then the mover on the other
//                  one: the round trip of the mover's move (request -> its
//                  state) and the time until the opponent, on the game's
//                  instance, sees it. The difference is what a move gains
//                  when the players sit on different instances.
//   --failover K   K times: a game between a player on instance i1 (its
//                  owner) and one on i2; SIGKILL of i1; the player comes back
//                  on i2 with its token and moves until the move is accepted:
//                  the time from the kill to that move (the game's take-over).
//                  i1 is started again for the next round.
//
//   build/bench/cluster_bench --tabula build/tabula --db postgresql://... --latency 2000
//   build/bench/cluster_bench --tabula build/tabula --db postgresql://... --failover 20
//
// The database must be empty (or this tool's from an earlier run).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "bench/load_client.h"
#include "server/ws_client.h"

namespace {

using nlohmann::json;
using tabula::bench::Clock;
using tabula::bench::percentile;
using tabula::server::WsClient;

struct Options {
  std::string tabula = "build/tabula";
  std::string db;
  int latency = 0, failover = 0;
  double lease = 3.0;
};

struct Instance {
  pid_t pid = -1;
  unsigned short port = 0;
};

Instance start(const Options& options, const std::string& name, bool train) {
  tabula::bench::ServerChild child;
  child.tabula = options.tabula;
  child.db = options.db;
  child.extra_args = {"--instance", name, "--lease-seconds", std::to_string(options.lease)};
  if (!train) child.extra_args.push_back("--no-train");
  const auto [pid, port] = tabula::bench::spawn_server(child);
  return {pid, port};
}

void stop(Instance& instance, int signal) {
  kill(instance.pid, signal);
  waitpid(instance.pid, nullptr, 0);
  instance.pid = -1;
}

json hello(WsClient& client, const std::string& name) {
  return client.request({{"type", "hello"}, {"protocol", 1}, {"name", name}});
}

// A game `first` (on its owner's instance) opened and `second` joined (the
// other instance may not have heard of it yet: then again).
std::string open_game(WsClient& first, WsClient& second) {
  const std::string game = first.request({{"type", "new_game"},
                                          {"game", "tictactoe"},
                                          {"opponent", "human"},
                                          {"side", "first"}})["game_id"];
  for (int i = 0; i < 500; ++i) {
    const json joined = second.request({{"type", "join"}, {"game_id", game}});
    if (joined["type"] == "game_started") return game;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::cerr << "cluster_bench: cannot join game " << game << "\n";
  std::exit(1);
}

// `moves` moves, alternating, in games played to their end and opened again:
// each move's round trip for the mover, and the time until the other player
// has the state.
void measure(WsClient& a, WsClient& b, int moves, const char* what) {
  std::vector<double> mover_ms, opponent_ms;
  while (static_cast<int>(mover_ms.size()) < moves) {
    const std::string game = open_game(a, b);
    json state = a.request({{"type", "watch"}, {"game_id", game}});
    while (state["status"] == "ongoing") {
      WsClient& mover = state["to_move"] == 0 ? a : b;
      WsClient& other = state["to_move"] == 0 ? b : a;
      const auto sent = Clock::now();
      state =
          mover.request({{"type", "move"}, {"game_id", game}, {"move", state["legal_moves"][0]}});
      mover_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - sent).count());
      const std::size_t plies = state["moves"].size();
      json seen;
      do seen = other.receive_type("state");
      while (seen["game_id"] != game || seen["moves"].size() < plies);
      opponent_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - sent).count());
    }
  }
  std::printf(
      "%s: %zu moves; mover's round trip p50 %.2f ms, p99 %.2f ms; opponent has it after p50 "
      "%.2f ms, p99 %.2f ms\n",
      what, mover_ms.size(), percentile(mover_ms, 0.5), percentile(mover_ms, 0.99),
      percentile(opponent_ms, 0.5), percentile(opponent_ms, 0.99));
}

int run_latency(const Options& options) {
  Instance one = start(options, "i1", true), two = start(options, "i2", false);
  {
    // Alice opens every game (on i1, which owns it); Bob on i1, then on i2.
    WsClient alice(one.port), bob_local(one.port), bob_remote(two.port);
    hello(alice, "alice");
    hello(bob_local, "bob");
    hello(bob_remote, "bob2");
    measure(alice, bob_local, options.latency, "both players on the game's instance");
    measure(alice, bob_remote, options.latency, "the second player on the other instance");
  }
  stop(one, SIGTERM);
  stop(two, SIGTERM);
  return 0;
}

int run_failover(const Options& options) {
  Instance one = start(options, "i1", true), two = start(options, "i2", false);
  std::vector<double> seconds;
  for (int round = 0; round < options.failover; ++round) {
    std::string token, game;
    json state;
    {
      WsClient alice(one.port), bob(two.port);
      token = hello(alice, "alice")["token"];
      hello(bob, "bob");
      game = open_game(alice, bob);
      state = alice.request({{"type", "move"}, {"game_id", game}, {"move", "4"}});
      state = bob.request({{"type", "move"}, {"game_id", game}, {"move", "0"}});
      std::this_thread::sleep_for(std::chrono::milliseconds(50));  // committed
      stop(one, SIGKILL);
    }
    const auto killed = Clock::now();
    WsClient alice(two.port);
    alice.request({{"type", "hello"}, {"protocol", 1}, {"token", token}});
    json reply;
    do {
      reply = alice.request({{"type", "move"}, {"game_id", game}, {"move", "8"}});
      if (reply["type"] != "state") std::this_thread::sleep_for(std::chrono::milliseconds(10));
    } while (reply["type"] != "state" && Clock::now() - killed < std::chrono::seconds(60));
    seconds.push_back(std::chrono::duration<double>(Clock::now() - killed).count());
    std::printf("kill %d: first move accepted again after %.3f s\n", round + 1, seconds.back());
    std::fflush(stdout);
    one = start(options, "i1", false);
  }
  std::vector<double> sorted = seconds;
  std::printf("failover over %zu kills: min %.3f s, median %.3f s, max %.3f s (lease %.1f s)\n",
              seconds.size(), percentile(sorted, 0), percentile(sorted, 0.5),
              percentile(sorted, 1.0), options.lease);
  stop(one, SIGTERM);
  stop(two, SIGTERM);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--tabula") {
      options.tabula = value;
    } else if (flag == "--db") {
      options.db = value;
    } else if (flag == "--latency") {
      options.latency = std::stoi(value);
    } else if (flag == "--failover") {
      options.failover = std::stoi(value);
    } else if (flag == "--lease-seconds") {
      options.lease = std::stod(value);
    } else {
      std::cerr << "cluster_bench: unknown flag " << flag << "\n";
      return 2;
    }
  }
  if (options.db.rfind("postgresql://", 0) != 0 ||
      (options.latency == 0) == (options.failover == 0)) {
    std::cerr << "usage: cluster_bench [--tabula PATH] --db postgresql://... "
                 "(--latency MOVES | --failover KILLS) [--lease-seconds S]\n";
    return 2;
  }
  return options.latency > 0 ? run_latency(options) : run_failover(options);
}
