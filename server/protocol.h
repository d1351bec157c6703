// Protocol v1: the one JSON codec for the server's messages (docs/protocol.md
// is the full description). Text frames, one JSON object per frame, each with a
// "type". A request may carry "id" (a number or a string), echoed in its direct
// reply. Parsing never throws: a bad frame becomes an ErrorReply naming what is
// wrong. Unknown fields are ignored so that clients and servers can grow.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace tabula::server::protocol {

inline constexpr int kVersion = 1;

enum class ErrorCode {
  kBadJson,       // the frame is not JSON
  kBadMessage,    // not an object, or a field missing / of the wrong type / out of range
  kUnknownType,   // "type" names no request
  kUnknownGame,   // "game" names no registered game
  kNotFound,      // no game with this "game_id" (or no such model)
  kIllegalMove,   // the move is not legal in the position
  kNotYourTurn,   // the player's opponent is to move (or its seat is still open)
  kGameOver,      // the game has ended
  kUnauthorized,  // not allowed: no hello yet, a bad token, not a player of the game
  kTooLarge,      // the frame is over the size limit (the connection is then closed)
  kRateLimited,   // too many messages per second (a flood closes the connection)
  kGameFull,      // join: the game has no open seat
  kTooManyGames,  // new_game/join: the connection's player has the most games allowed
  kBadPosition,   // analyze: the position text does not parse
};
std::string_view code_name(ErrorCode code);

// "id" of a request as its JSON text ("7", "\"abc\""), empty when absent.
using RequestId = std::string;

struct Hello {
  int protocol = kVersion;
  std::string name;
  std::optional<std::string> token;
};
struct NewGame {
  std::string game;
  std::string opponent = "ai";  // ai | human
  std::string side = "first";   // first | second | random
  std::string model;            // "" = the server's default for the game
};
struct MoveRequest {
  std::string game_id;
  std::string move;
};
struct Resign {
  std::string game_id;
};
struct Watch {
  std::string game_id;
};
struct Join {
  std::string game_id;
};
struct ListGames {};
struct Analyze {
  std::string game;
  std::string position;  // "" = the start position
  std::string model;
};

using RequestBody =
    std::variant<Hello, NewGame, MoveRequest, Resign, Watch, Join, ListGames, Analyze>;

struct Request {
  RequestId id;
  RequestBody body;
};

struct ErrorReply {
  ErrorCode code;
  std::string message;
  RequestId id;
};

// One frame's text to a request, or the error to send back.
std::variant<Request, ErrorReply> parse_request(std::string_view frame);

// ---- server -> client ----

struct AiInfo {
  std::string source;  // q_table | search
  std::string agent;   // the agent or model that chose the move
};

// A seat as clients see it: a player's name, "AI", or open (nullopt).
using SeatView = std::optional<std::string>;

struct StateView {
  std::string game_id;
  std::string game;
  std::string position;
  int to_move = -1;  // -1 once the game is over
  std::vector<std::string> legal_moves;
  std::vector<std::string> moves;
  std::string status = "ongoing";  // ongoing | win | draw
  int winner = -1;                 // -1: null
  std::string reason;              // "": null
  std::vector<SeatView> players;
  std::optional<AiInfo> ai;  // set when the last move was the AI's
};

struct GameSummary {
  std::string game_id;
  std::string game;
  std::string status;  // open (a seat is free) | ongoing
  std::vector<SeatView> players;
  int moves = 0;
};

struct MoveAnalysis {
  std::string move;
  double q = 0.0;
  std::int64_t visits = 0;
};

struct Analysis {
  std::string game;
  std::string position;
  std::vector<MoveAnalysis> moves;
  std::string best;
  std::string source;  // q_table | solver
  std::string model;
};

std::string welcome(const std::string& player, const std::string& name, const std::string& token,
                    const std::vector<std::string>& games, const RequestId& id);
std::string game_started(const StateView& state, int you, bool resumed, const RequestId& id);
std::string state(const StateView& state, const RequestId& id);
std::string game_list(const std::vector<GameSummary>& games, const RequestId& id);
std::string analysis(const Analysis& analysis, const RequestId& id);
std::string error(ErrorCode code, const std::string& message, const RequestId& id);

// HTTP: GET /api/games (registered games as (name, description) pairs, and the
// open and running games) and GET /healthz.
std::string api_games(const std::vector<std::pair<std::string, std::string>>& games,
                      const std::vector<GameSummary>& active);
std::string health(std::int64_t connections, std::int64_t ongoing_games);
inline std::string error(const ErrorReply& reply) {
  return error(reply.code, reply.message, reply.id);
}

}  // namespace tabula::server::protocol
