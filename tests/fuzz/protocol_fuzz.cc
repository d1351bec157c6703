// Protocol v1 frames through the server's real request handling (the parser,
// the lobby, the tournament director), on a connection without a socket: each
// input is one connection, each line of it one text frame. "$GAME" in a frame
// stands for the id of the last game the connection was told of, so inputs
// reach into games and not only into "no such game". Invariants: nothing
// crashes or leaks, every parse error has a message, and every frame the
// server sends is a JSON object with a "type".
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "server/lobby.h"
#include "server/log.h"
#include "server/protocol.h"
#include "server/tournaments.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

using tabula::fuzz::check;
using namespace tabula::server;

class FakeClient final : public Client {
 public:
  void send(std::shared_ptr<const std::string> frame) override {
    const auto message = nlohmann::json::parse(*frame, nullptr, false);
    check(message.is_object() && message.contains("type"), "the server sent a frame without type");
    std::lock_guard lock(mutex_);
    if (message.contains("game_id") && message["game_id"].is_string()) {
      game_id_ = message["game_id"].get<std::string>();
    }
  }
  std::string game_id() {
    std::lock_guard lock(mutex_);
    return game_id_;
  }

 private:
  std::mutex mutex_;
  std::string game_id_ = "g0000000000000000";
};

struct Server {
  Server() : lobby(options(), nullptr), tournaments(lobby, nullptr) {
    set_logging(false);  // a line per player and game would be most of the time
    lobby.set_tournament_host(&tournaments);
  }
  static LobbyOptions options() {
    LobbyOptions options;
    options.ai.search_movetime = 0.001;  // the AI answers at once
    options.finished_games_kept = 64;
    return options;
  }
  Lobby lobby;
  Tournaments tournaments;
};

// Whether two parses of a frame agree (the move fast path against the DOM).
bool same(const std::variant<protocol::Request, protocol::ErrorReply>& a,
          const std::variant<protocol::Request, protocol::ErrorReply>& b) {
  if (a.index() != b.index()) return false;
  if (const auto* error = std::get_if<protocol::ErrorReply>(&a)) {
    const auto& other = std::get<protocol::ErrorReply>(b);
    return error->code == other.code && error->message == other.message && error->id == other.id;
  }
  const auto& request = std::get<protocol::Request>(a);
  const auto& other = std::get<protocol::Request>(b);
  if (request.id != other.id || request.body.index() != other.body.index()) return false;
  const auto* move = std::get_if<protocol::MoveRequest>(&request.body);
  if (!move) return true;
  const auto& other_move = std::get<protocol::MoveRequest>(other.body);
  return move->game_id == other_move.game_id && move->move == other_move.move &&
         move->ms == other_move.ms;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Server* server = new Server;  // one server for every connection, as in real life
  auto client = std::make_shared<FakeClient>();
  std::string_view input(reinterpret_cast<const char*>(data), size);
  for (int n = 0; n < 32 && !input.empty(); ++n) {
    const auto end = input.find('\n');
    std::string frame(input.substr(0, end));
    input.remove_prefix(end == std::string_view::npos ? input.size() : end + 1);
    for (auto at = frame.find("$GAME"); at != std::string::npos; at = frame.find("$GAME")) {
      frame.replace(at, 5, client->game_id());
    }
    auto parsed = protocol::parse_request(frame);
    check(same(parsed, protocol::parse_request_through_dom(frame)),
          "the move fast path and the DOM read a frame differently");
    if (const auto* error = std::get_if<protocol::ErrorReply>(&parsed)) {
      check(!error->message.empty(), "a parse error without a message");
      continue;
    }
    server->lobby.handle(client, std::get<protocol::Request>(parsed));
  }
  server->lobby.disconnected(client);
  return 0;
}
