// An example tournament bot for Tabula in C++ (Boost.Beast, nlohmann/json): hello with its
// token, then a random legal move for every state of every game the server starts for it
// (docs/protocol.md, "What a bot does"), several at once; after a drop it says hello again.
// Write your own by replacing choose_move().  TABULA_URL=ws://... TABULA_TOKEN=... example_bot
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <map>
#include <random>
#include <string>
#include <thread>

namespace beast = boost::beast;
using boost::asio::ip::tcp;
using nlohmann::json;

// The move to play in `state` (a protocol state frame, our turn).
std::string choose_move(const json& state, std::mt19937& rng) {
  const json& moves = state["legal_moves"];
  return moves[std::uniform_int_distribution<std::size_t>(0, moves.size() - 1)(rng)];
}

// One connection: hello, then frames until it drops (throws) or the token is refused (false).
bool play(const std::string& host, const std::string& port, const std::string& path,
          const std::string& token, std::mt19937& rng, bool& connected) {
  boost::asio::io_context io;
  beast::websocket::stream<tcp::socket> ws(io);
  boost::asio::connect(ws.next_layer(), tcp::resolver(io).resolve(host, port));
  ws.handshake(host + ":" + port, path);
  ws.text(true);
  connected = true;
  ws.write(boost::asio::buffer(
      json{{"type", "hello"}, {"protocol", 1}, {"token", token}, {"id", 1}}.dump()));
  std::map<std::string, int> seats;  // game_id -> our seat
  while (true) {
    beast::flat_buffer buffer;
    ws.read(buffer);
    json message = json::parse(beast::buffers_to_string(buffer.data()));
    if (message["type"] == "error") {
      std::cerr << "server: " << message["code"] << ": " << message["message"] << "\n";
      if (message.value("id", 0) == 1) return false;  // the token was refused
    }
    if (message["type"] == "game_started") {
      seats[message["game_id"]] = message["you"];
      message = message["state"];
    }
    if (message["type"] != "state" || !seats.count(message["game_id"])) continue;
    if (message["status"] != "ongoing") {
      seats.erase(message["game_id"]);
      continue;
    }
    if (message["to_move"] != seats[message["game_id"]]) continue;
    const auto started = std::chrono::steady_clock::now();
    const std::string move = choose_move(message, rng);
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
        std::chrono::steady_clock::now() - started);
    ws.write(boost::asio::buffer(
        json{{"type", "move"}, {"game_id", message["game_id"]}, {"move", move}, {"ms", ms.count()}}
            .dump()));
  }
}

int main(int argc, char** argv) {
  const char* url_env = std::getenv("TABULA_URL");
  const char* token_env = std::getenv("TABULA_TOKEN");
  const std::string url = argc > 1 ? argv[1] : url_env ? url_env : "ws://127.0.0.1:8080/ws";
  const std::string token = argc > 2 ? argv[2] : token_env ? token_env : "";
  if (url.rfind("ws://", 0) != 0 || url.find(':', 5) == std::string::npos || token.empty()) {
    std::cerr << "usage: example_bot [ws://HOST:PORT/ws TOKEN] (or TABULA_URL, TABULA_TOKEN)\n";
    return 2;
  }
  // ws://HOST:PORT/PATH
  const std::string rest = url.substr(5), authority = rest.substr(0, rest.find('/'));
  const std::string path = rest.size() > authority.size() ? rest.substr(authority.size()) : "/ws";
  const std::string host = authority.substr(0, authority.rfind(':'));
  const std::string port = authority.substr(authority.rfind(':') + 1);
  std::mt19937 rng(std::random_device{}());
  auto gone_since = std::chrono::steady_clock::now();
  while (true) {
    bool connected = false;
    try {
      if (!play(host, port, path, token, rng, connected)) return 1;
    } catch (const std::exception& e) {
      if (connected) gone_since = std::chrono::steady_clock::now();
      if (std::chrono::steady_clock::now() - gone_since > std::chrono::seconds(10)) {
        std::cerr << "example_bot: " << url << ": " << e.what() << "\n";
        return 0;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // say hello again
  }
}
