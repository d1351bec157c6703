#include "server/protocol.h"

#include <nlohmann/json.hpp>

namespace tabula::server::protocol {
namespace {

using nlohmann::json;

// Longest accepted "id" text and name: requests are small, and an id is echoed
// into every reply, so it must not be a way to amplify traffic.
constexpr std::size_t kMaxIdLength = 64;
constexpr std::size_t kMaxNameLength = 32;
constexpr std::size_t kMaxFieldLength = 1024;

struct FieldError {
  std::string message;
};

// Reads field `name` of `object` as a string: required, or optional with a default.
std::string string_field(const json& object, const char* name, const std::string* fallback,
                         std::size_t max_length = kMaxFieldLength) {
  const auto it = object.find(name);
  if (it == object.end() || it->is_null()) {
    if (fallback) return *fallback;
    throw FieldError{std::string("missing field \"") + name + "\""};
  }
  if (!it->is_string()) throw FieldError{std::string("field \"") + name + "\" must be a string"};
  const auto& text = it->get_ref<const std::string&>();
  if (text.size() > max_length) {
    throw FieldError{std::string("field \"") + name + "\" is longer than " +
                     std::to_string(max_length) + " characters"};
  }
  return text;
}

std::string required(const json& object, const char* name) {
  return string_field(object, name, nullptr);
}

std::string optional(const json& object, const char* name, const std::string& fallback,
                     std::size_t max_length = kMaxFieldLength) {
  return string_field(object, name, &fallback, max_length);
}

std::string one_of(const json& object, const char* name, const std::string& fallback,
                   std::initializer_list<const char*> allowed) {
  std::string value = optional(object, name, fallback);
  std::string list;
  for (const char* option : allowed) {
    if (value == option) return value;
    list += (list.empty() ? "" : ", ") + std::string(option);
  }
  throw FieldError{std::string("field \"") + name + "\" must be one of " + list + " (got \"" +
                   value + "\")"};
}

RequestBody parse_body(const std::string& type, const json& object) {
  if (type == "hello") {
    Hello hello;
    const auto version = object.find("protocol");
    if (version == object.end() || !version->is_number_integer()) {
      throw FieldError{"field \"protocol\" must be an integer (this server speaks 1)"};
    }
    if (version->get<std::int64_t>() != kVersion) {
      throw FieldError{"unsupported protocol " + version->dump() + " (this server speaks 1)"};
    }
    hello.name = optional(object, "name", "anonymous", kMaxNameLength);
    if (object.contains("token") && !object["token"].is_null()) {
      hello.token = required(object, "token");
    }
    return hello;
  }
  if (type == "new_game") {
    NewGame request;
    request.game = required(object, "game");
    request.opponent = one_of(object, "opponent", "ai", {"ai", "human"});
    request.side = one_of(object, "side", "first", {"first", "second", "random"});
    request.model = optional(object, "model", "");
    return request;
  }
  if (type == "move") return MoveRequest{required(object, "game_id"), required(object, "move")};
  if (type == "resign") return Resign{required(object, "game_id")};
  if (type == "watch") return Watch{required(object, "game_id")};
  if (type == "join") return Join{required(object, "game_id")};
  if (type == "list_games") return ListGames{};
  if (type == "analyze") {
    return Analyze{required(object, "game"), optional(object, "position", ""),
                   optional(object, "model", "")};
  }
  throw type;  // caught as unknown_type by the caller
}

json seats_json(const std::vector<SeatView>& seats) {
  json out = json::array();
  for (const SeatView& seat : seats) out.push_back(seat ? json(*seat) : json(nullptr));
  return out;
}

json state_json(const StateView& view) {
  json out = {{"type", "state"},
              {"game_id", view.game_id},
              {"game", view.game},
              {"position", view.position},
              {"to_move", view.to_move < 0 ? json(nullptr) : json(view.to_move)},
              {"legal_moves", view.legal_moves},
              {"moves", view.moves},
              {"status", view.status},
              {"winner", view.winner < 0 ? json(nullptr) : json(view.winner)},
              {"reason", view.reason.empty() ? json(nullptr) : json(view.reason)},
              {"players", seats_json(view.players)}};
  if (view.ai) out["ai"] = {{"source", view.ai->source}, {"agent", view.ai->agent}};
  return out;
}

std::string finish(json message, const RequestId& id) {
  if (!id.empty()) message["id"] = json::parse(id);
  // replace: a name cut at a length limit may end inside a UTF-8 sequence.
  return message.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace

std::string_view code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::kBadJson:
      return "bad_json";
    case ErrorCode::kBadMessage:
      return "bad_message";
    case ErrorCode::kUnknownType:
      return "unknown_type";
    case ErrorCode::kUnknownGame:
      return "unknown_game";
    case ErrorCode::kNotFound:
      return "not_found";
    case ErrorCode::kIllegalMove:
      return "illegal_move";
    case ErrorCode::kNotYourTurn:
      return "not_your_turn";
    case ErrorCode::kGameOver:
      return "game_over";
    case ErrorCode::kUnauthorized:
      return "unauthorized";
    case ErrorCode::kTooLarge:
      return "too_large";
    case ErrorCode::kRateLimited:
      return "rate_limited";
    case ErrorCode::kGameFull:
      return "game_full";
    case ErrorCode::kTooManyGames:
      return "too_many_games";
    case ErrorCode::kBadPosition:
      return "bad_position";
  }
  return "unknown";
}

std::variant<Request, ErrorReply> parse_request(std::string_view frame) {
  const json object = json::parse(frame, nullptr, /*allow_exceptions=*/false);
  if (object.is_discarded()) {
    return ErrorReply{ErrorCode::kBadJson, "the frame is not valid JSON", ""};
  }
  if (!object.is_object()) {
    return ErrorReply{ErrorCode::kBadMessage, "a message must be a JSON object", ""};
  }
  RequestId id;
  if (const auto it = object.find("id"); it != object.end() && !it->is_null()) {
    if (!it->is_number() && !it->is_string()) {
      return ErrorReply{ErrorCode::kBadMessage, "field \"id\" must be a number or a string", ""};
    }
    id = it->dump();
    if (id.size() > kMaxIdLength) {
      return ErrorReply{
          ErrorCode::kBadMessage,
          "field \"id\" is longer than " + std::to_string(kMaxIdLength) + " characters", ""};
    }
  }
  const auto type = object.find("type");
  if (type == object.end() || !type->is_string()) {
    return ErrorReply{ErrorCode::kBadMessage, "field \"type\" must be a string", id};
  }
  const auto& name = type->get_ref<const std::string&>();
  try {
    return Request{id, parse_body(name, object)};
  } catch (const FieldError& e) {
    return ErrorReply{ErrorCode::kBadMessage, name + ": " + e.message, id};
  } catch (const std::string&) {
    return ErrorReply{ErrorCode::kUnknownType,
                      "unknown message type \"" + name.substr(0, kMaxNameLength) +
                          "\" (known: hello, new_game, move, resign, watch, join, list_games, "
                          "analyze)",
                      id};
  }
}

std::string welcome(const std::string& player, const std::string& name, const std::string& token,
                    const std::vector<std::string>& games, const RequestId& id) {
  return finish({{"type", "welcome"},
                 {"protocol", kVersion},
                 {"player", player},
                 {"name", name},
                 {"token", token},
                 {"games", games}},
                id);
}

std::string game_started(const StateView& view, int you, bool resumed, const RequestId& id) {
  json message = {{"type", "game_started"},
                  {"game_id", view.game_id},
                  {"game", view.game},
                  {"you", you},
                  {"state", state_json(view)}};
  if (resumed) message["resumed"] = true;
  return finish(std::move(message), id);
}

std::string state(const StateView& view, const RequestId& id) {
  return finish(state_json(view), id);
}

std::string game_list(const std::vector<GameSummary>& games, const RequestId& id) {
  json list = json::array();
  for (const GameSummary& game : games) {
    list.push_back({{"game_id", game.game_id},
                    {"game", game.game},
                    {"status", game.status},
                    {"players", seats_json(game.players)},
                    {"moves", game.moves}});
  }
  return finish({{"type", "game_list"}, {"games", std::move(list)}}, id);
}

std::string analysis(const Analysis& result, const RequestId& id) {
  json q = json::object(), visits = json::object();
  for (const MoveAnalysis& move : result.moves) {
    q[move.move] = move.q;
    visits[move.move] = move.visits;
  }
  return finish({{"type", "analysis"},
                 {"game", result.game},
                 {"position", result.position},
                 {"q", std::move(q)},
                 {"best", result.best},
                 {"visits", std::move(visits)},
                 {"source", result.source},
                 {"model", result.model}},
                id);
}

std::string error(ErrorCode code, const std::string& message, const RequestId& id) {
  return finish({{"type", "error"}, {"code", code_name(code)}, {"message", message}}, id);
}

std::string api_games(const std::vector<std::pair<std::string, std::string>>& games,
                      const std::vector<GameSummary>& active) {
  json list = json::array();
  for (const auto& [name, description] : games) {
    list.push_back({{"name", name}, {"description", description}});
  }
  json message = json::parse(game_list(active, {}));
  return finish({{"protocol", kVersion}, {"games", std::move(list)}, {"active", message["games"]}},
                {});
}

std::string health(std::int64_t connections, std::int64_t ongoing_games) {
  return finish({{"status", "ok"}, {"connections", connections}, {"ongoing_games", ongoing_games}},
                {});
}

}  // namespace tabula::server::protocol
