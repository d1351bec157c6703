#include "server/protocol.h"

#include <algorithm>
#include <charconv>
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

// Writes one JSON message front to back into a string: replies are built on
// every move, and a DOM (a map node per key, then a dump) cost more than the
// rest of a move. Strings that need escaping go through nlohmann's serializer,
// so there is still one authority on JSON text.
class Writer {
 public:
  Writer() { out_.reserve(256); }

  Writer& begin_object() { return open('{'); }
  Writer& end_object() { return close('}'); }
  Writer& begin_array() { return open('['); }
  Writer& end_array() { return close(']'); }

  // A key is a JSON string like any other (analysis keys are move texts).
  Writer& key(std::string_view name) {
    separate();
    string(name);
    out_ += ':';
    need_comma_ = false;
    return *this;
  }

  Writer& value(std::string_view text) {
    separate();
    string(text);
    return done();
  }
  Writer& value(const char* text) { return value(std::string_view(text)); }
  Writer& value(const std::string& text) { return value(std::string_view(text)); }
  Writer& value(std::int64_t number) {
    separate();
    char digits[24];
    const auto end = std::to_chars(digits, digits + sizeof digits, number).ptr;
    out_.append(digits, end);
    return done();
  }
  Writer& value(int number) { return value(static_cast<std::int64_t>(number)); }
  Writer& value(double number) {
    separate();
    out_ += json(number).dump();  // shortest round-trip form; NaN and infinities as null
    return done();
  }
  Writer& value(bool flag) {
    separate();
    out_ += flag ? "true" : "false";
    return done();
  }
  Writer& null() {
    separate();
    out_ += "null";
    return done();
  }
  // A seat, a winner or a side to move: null when absent (negative or empty).
  Writer& value_or_null(int number) { return number < 0 ? null() : value(number); }
  Writer& value_or_null(const std::string& text) { return text.empty() ? null() : value(text); }
  Writer& value(const std::vector<std::string>& texts) {
    begin_array();
    for (const std::string& text : texts) value(text);
    return end_array();
  }
  Writer& value(const std::vector<SeatView>& seats) {
    begin_array();
    for (const SeatView& seat : seats) seat ? value(*seat) : null();
    return end_array();
  }
  // A request's id: already JSON text (parse_request dumped it), echoed as is.
  Writer& id(const RequestId& id) {
    if (id.empty()) return *this;
    key("id");
    separate();
    out_ += id;
    return done();
  }

  std::string take() { return std::move(out_); }

 private:
  static bool plain(std::string_view text) {
    return std::all_of(text.begin(), text.end(), [](char c) {
      const auto byte = static_cast<unsigned char>(c);
      return byte >= 0x20 && byte < 0x80 && c != '"' && c != '\\';
    });
  }
  void string(std::string_view text) {
    if (plain(text)) {
      out_ += '"';
      out_ += text;
      out_ += '"';
      return;
    }
    // replace: a name cut at a length limit may end inside a UTF-8 sequence.
    out_ += json(std::string(text)).dump(-1, ' ', false, json::error_handler_t::replace);
  }
  void separate() {
    if (need_comma_) out_ += ',';
  }
  Writer& open(char bracket) {
    separate();
    out_ += bracket;
    need_comma_ = false;
    return *this;
  }
  Writer& close(char bracket) {
    out_ += bracket;
    return done();
  }
  Writer& done() {
    need_comma_ = true;
    return *this;
  }

  std::string out_;
  bool need_comma_ = false;
};

// The fields of a state message (a frame of its own, or nested in game_started).
void write_state_fields(Writer& out, const StateView& view) {
  out.key("game_id").value(view.game_id);
  out.key("game").value(view.game);
  out.key("position").value(view.position);
  out.key("to_move").value_or_null(view.to_move);
  out.key("legal_moves").value(view.legal_moves);
  out.key("moves").value(view.moves);
  out.key("status").value(view.status);
  out.key("winner").value_or_null(view.winner);
  out.key("reason").value_or_null(view.reason);
  out.key("players").value(view.players);
  if (view.ai) {
    out.key("ai").begin_object();
    out.key("source").value(view.ai->source);
    out.key("agent").value(view.ai->agent);
    out.end_object();
  }
}

void write_game_list(Writer& out, const std::vector<GameSummary>& games) {
  out.begin_array();
  for (const GameSummary& game : games) {
    out.begin_object();
    out.key("game_id").value(game.game_id);
    out.key("game").value(game.game);
    out.key("status").value(game.status);
    out.key("players").value(game.players);
    out.key("moves").value(game.moves);
    out.end_object();
  }
  out.end_array();
}

// Starts a message of `type`; the caller adds its fields and calls end_message.
Writer message(std::string_view type) {
  Writer out;
  out.begin_object();
  out.key("type").value(type);
  return out;
}

std::string end_message(Writer& out, const RequestId& id) {
  out.id(id);
  out.end_object();
  return out.take();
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
  Writer out = message("welcome");
  out.key("protocol").value(kVersion);
  out.key("player").value(player);
  out.key("name").value(name);
  out.key("token").value(token);
  out.key("games").value(games);
  return end_message(out, id);
}

std::string game_started(const StateView& view, int you, bool resumed, const RequestId& id) {
  Writer out = message("game_started");
  out.key("game_id").value(view.game_id);
  out.key("game").value(view.game);
  out.key("you").value(you);
  if (resumed) out.key("resumed").value(true);
  out.key("state").begin_object();
  out.key("type").value("state");
  write_state_fields(out, view);
  out.end_object();
  return end_message(out, id);
}

std::string state(const StateView& view, const RequestId& id) {
  Writer out = message("state");
  write_state_fields(out, view);
  return end_message(out, id);
}

std::string game_list(const std::vector<GameSummary>& games, const RequestId& id) {
  Writer out = message("game_list");
  out.key("games");
  write_game_list(out, games);
  return end_message(out, id);
}

std::string analysis(const Analysis& result, const RequestId& id) {
  Writer out = message("analysis");
  out.key("game").value(result.game);
  out.key("position").value(result.position);
  out.key("q").begin_object();  // keys in the order the moves are listed
  for (const MoveAnalysis& move : result.moves) out.key(move.move).value(move.q);
  out.end_object();
  out.key("best").value(result.best);
  out.key("visits").begin_object();
  for (const MoveAnalysis& move : result.moves) out.key(move.move).value(move.visits);
  out.end_object();
  out.key("source").value(result.source);
  out.key("model").value(result.model);
  return end_message(out, id);
}

std::string error(ErrorCode code, const std::string& message_text, const RequestId& id) {
  Writer out = message("error");
  out.key("code").value(code_name(code));
  out.key("message").value(message_text);
  return end_message(out, id);
}

std::string api_games(const std::vector<std::pair<std::string, std::string>>& games,
                      const std::vector<GameSummary>& active) {
  Writer out;
  out.begin_object();
  out.key("protocol").value(kVersion);
  out.key("games").begin_array();
  for (const auto& [name, description] : games) {
    out.begin_object();
    out.key("name").value(name);
    out.key("description").value(description);
    out.end_object();
  }
  out.end_array();
  out.key("active");
  write_game_list(out, active);
  return end_message(out, {});
}

std::string health(std::int64_t connections, std::int64_t ongoing_games) {
  Writer out;
  out.begin_object();
  out.key("status").value("ok");
  out.key("connections").value(connections);
  out.key("ongoing_games").value(ongoing_games);
  return end_message(out, {});
}

}  // namespace tabula::server::protocol
