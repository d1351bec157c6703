#include "clients/cli/remote_play.h"

#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "clients/cli/common.h"
#include "clients/cli/ws_url.h"
#include "server/ws_client.h"

namespace tabula::cli {
namespace {

using nlohmann::json;

// The board as the game draws it; the server's position text if it cannot be read.
void show(const DynGame& game, const json& state) {
  const std::string position = state.value("position", "");
  auto parsed = game.parse_state(position);
  std::cout << "\n" << (parsed ? game.render(**parsed) : position + "\n");
}

// Reads frames until the next state of `game_id` (another player's move, the
// AI's reply, a resignation).
json next_state(server::WsClient& client, const std::string& game_id) {
  while (true) {
    json message = client.receive();
    if (message.value("type", "") == "state" && message.value("game_id", "") == game_id) {
      return message;
    }
  }
}

}  // namespace

void play_remote(const DynGame& game, const RemotePlayOptions& options) {
  const WsUrl url = parse_ws_url(options.server, "--server");
  try {
    server::WsClient client(url.host, url.port, url.path, 10);
    expect_no_error(client.request({{"type", "hello"}, {"protocol", 1}, {"name", options.name}}),
                    "hello");
    json started;
    if (!options.join.empty()) {
      started = expect_no_error(client.request({{"type", "join"}, {"game_id", options.join}}),
                                "join " + options.join);
      if (started.value("game", "") != game.name()) {
        throw UsageError("game " + options.join + " is " + started.value("game", "?") + ", not " +
                         std::string(game.name()));
      }
    } else {
      json request = {{"type", "new_game"},
                      {"game", game.name()},
                      {"opponent", options.opponent},
                      {"side", options.side}};
      if (!options.model.empty()) request["model"] = options.model;
      started = expect_no_error(client.request(request), "new_game");
    }
    const std::string game_id = started["game_id"];
    const int you = started["you"];
    json state = started["state"];
    std::cout << "Game " << game_id << " on " << url.host << ":" << url.port << ": you play "
              << (you == 0 ? "first" : "second") << ". Type a move, 'resign' or 'quit'.\n";
    if (options.join.empty() && options.opponent == "human") {
      std::cout << "Waiting for an opponent. They join with:\n  tabula play --server "
                << options.server << " --game " << game.name() << " --join " << game_id << "\n";
    }
    client.set_timeout(0);  // from here on the wait is for people
    while (state.value("status", "") == "ongoing") {
      show(game, state);
      if (state["to_move"] != you || state["players"].size() < 2 ||
          state["players"][1 - you].is_null()) {
        const json& opponent = state["players"][1 - you];
        std::cout << "waiting for "
                  << (opponent.is_string() ? std::string(opponent) : "an opponent") << "...\n"
                  << std::flush;
        state = next_state(client, game_id);
        continue;
      }
      std::cout << "your move> " << std::flush;
      std::string line;
      if (!std::getline(std::cin, line)) {
        std::cout << "\nLeaving game " << game_id << "; it stays open on the server.\n";
        return;
      }
      line = trim(line);
      if (line.empty()) continue;
      if (line == "quit" || line == "exit") {
        std::cout << "Leaving game " << game_id << "; it stays open on the server.\n";
        return;
      }
      const json reply =
          line == "resign"
              ? client.request({{"type", "resign"}, {"game_id", game_id}})
              : client.request({{"type", "move"}, {"game_id", game_id}, {"move", line}});
      if (reply.value("type", "") == "error") {
        std::cout << reply.value("message", "refused") << "\n";  // illegal move and the like
        continue;
      }
      state = reply;
    }
    show(game, state);
    const json winner = state["winner"];
    const std::string reason =
        state["reason"].is_string() ? " " + reason_in_words(state["reason"]) : "";
    std::cout << (winner.is_null() ? "Draw"
                  : winner == you  ? "You win"
                                   : "You lose")
              << reason << ".\n";
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const UsageError*>(&e) || dynamic_cast<const RunError*>(&e)) throw;
    throw RunError(options.server + ": " + e.what());
  }
}

}  // namespace tabula::cli
