#include "server/protocol.h"

#include "engine/version.h"
#include "server/json_writer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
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

// Reads an integer field in [low, high], or `fallback` when it is absent.
std::int64_t integer_field(const json& object, const char* name, std::int64_t fallback,
                           std::int64_t low, std::int64_t high) {
  const auto it = object.find(name);
  if (it == object.end() || it->is_null()) return fallback;
  if (!it->is_number_integer()) {
    throw FieldError{std::string("field \"") + name + "\" must be an integer"};
  }
  const auto out_of_range = [&](const std::string& got) {
    return FieldError{std::string("field \"") + name + "\" must be in " + std::to_string(low) +
                      ".." + std::to_string(high) + " (got " + got + ")"};
  };
  // An unsigned value past int64's range would wrap when read as signed.
  if (it->is_number_unsigned() && it->get<std::uint64_t>() > std::uint64_t(high)) {
    throw out_of_range(it->dump());
  }
  const std::int64_t value = it->get<std::int64_t>();
  if (value < low || value > high) throw out_of_range(std::to_string(value));
  return value;
}

// A tournament's name: it appears in URLs, file names and PDN tags.
std::string tournament_name(const json& object) {
  std::string name = string_field(object, "name", nullptr, 64);
  const bool ok = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '_' || c == '.';
  });
  if (!ok) {
    throw FieldError{"field \"name\" must be 1-64 letters, digits, '-', '_' or '.'"};
  }
  return name;
}

// {"type":"tournament","name":..,"anchor":{"name":ENTRANT,"rating":R}}
TournamentRequest parse_tournament(const json& object) {
  TournamentRequest request{TournamentRequest::Kind::kGet, tournament_name(object), {}};
  const auto anchor = object.find("anchor");
  if (anchor == object.end() || anchor->is_null()) return request;
  const auto rating = anchor->is_object() ? anchor->find("rating") : anchor->end();
  if (!anchor->is_object() || !anchor->contains("name") || rating == anchor->end() ||
      !rating->is_number() || !std::isfinite(rating->get<double>()) ||
      std::abs(rating->get<double>()) > 1e6) {
    throw FieldError{
        "field \"anchor\" must be {\"name\":ENTRANT,\"rating\":R} with |R| <= 1000000"};
  }
  request.anchor =
      TournamentRequest::Anchor{string_field(*anchor, "name", nullptr, 64), rating->get<double>()};
  return request;
}

CreateTournament parse_create_tournament(const json& object) {
  CreateTournament request;
  request.name = tournament_name(object);
  request.game = required(object, "game");
  request.format = *store::parse_tournament_format(
      one_of(object, "format", "round_robin", {"round_robin", "gauntlet", "swiss"}));
  const auto entrants = object.find("entrants");
  if (entrants == object.end() || !entrants->is_array()) {
    throw FieldError{"field \"entrants\" must be an array of bot names"};
  }
  if (entrants->size() < 2 || entrants->size() > 256) {
    throw FieldError{"field \"entrants\" must name 2 to 256 bots (got " +
                     std::to_string(entrants->size()) + ")"};
  }
  for (const json& entrant : *entrants) {
    if (!entrant.is_string() || entrant.get_ref<const std::string&>().empty() ||
        entrant.get_ref<const std::string&>().size() > kMaxNameLength) {
      throw FieldError{"field \"entrants\" must hold bot names (strings of 1-32 characters)"};
    }
    const auto& name = entrant.get_ref<const std::string&>();
    if (std::find(request.entrants.begin(), request.entrants.end(), name) !=
        request.entrants.end()) {
      throw FieldError{"field \"entrants\" names \"" + name + "\" twice"};
    }
    request.entrants.push_back(name);
  }
  request.rounds = static_cast<int>(integer_field(object, "rounds", 1, 1, 1000));
  request.games_per_pair = static_cast<int>(integer_field(object, "games_per_pair", 2, 1, 1000));
  request.concurrency = static_cast<int>(integer_field(object, "concurrency", 4, 1, 256));
  if (const auto clock = object.find("clock"); clock != object.end() && !clock->is_null()) {
    if (!clock->is_object()) {
      throw FieldError{"field \"clock\" must be {\"base_ms\":..,\"increment_ms\":..}"};
    }
    request.clock.base_ms = integer_field(*clock, "base_ms", -1, 1, 86'400'000);
    if (request.clock.base_ms < 0) throw FieldError{"field \"clock\" needs \"base_ms\""};
    request.clock.increment_ms = integer_field(*clock, "increment_ms", 0, 0, 3'600'000);
  }
  request.clock.move_ms =
      integer_field(object, "move_time_ms", request.clock.base_ms > 0 ? 0 : 1000, 0, 3'600'000);
  if (!request.clock.timed()) {
    throw FieldError{"a tournament needs a clock: \"move_time_ms\" > 0 or a \"clock\""};
  }
  if (const auto openings = object.find("openings");
      openings != object.end() && !openings->is_null()) {
    if (openings->is_string()) {
      request.openings = one_of(object, "openings", "", {"ballots", "start"});
    } else if (openings->is_array()) {
      if (openings->empty() || openings->size() > 10'000) {
        throw FieldError{"field \"openings\" must list 1 to 10000 positions"};
      }
      for (const json& position : *openings) {
        if (!position.is_string() || position.get_ref<const std::string&>().size() > 256) {
          throw FieldError{"field \"openings\" must list positions as strings"};
        }
        request.positions.push_back(position.get<std::string>());
      }
      request.openings = "";
    } else {
      throw FieldError{"field \"openings\" must be \"ballots\", \"start\" or a list of positions"};
    }
  }
  request.seed = static_cast<std::uint64_t>(
      integer_field(object, "seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
  return request;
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
    // Names reach log lines and other players' screens: no line breaks, escapes
    // or other control characters in them.
    if (std::any_of(hello.name.begin(), hello.name.end(),
                    [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; })) {
      throw FieldError{"field \"name\" must not contain control characters"};
    }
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
    request.position = optional(object, "position", "");
    return request;
  }
  if (type == "move") {
    MoveRequest request{required(object, "game_id"), required(object, "move"), std::nullopt};
    if (object.contains("ms") && !object["ms"].is_null()) {
      request.ms = integer_field(object, "ms", 0, 0, 86'400'000);
    }
    return request;
  }
  if (type == "subscribe" || type == "unsubscribe") {
    Subscribe request;
    request.on = type == "subscribe";
    const auto flag = [&](const char* name) {
      const auto field = object.find(name);
      return field != object.end() && field->is_boolean() && field->get<bool>();
    };
    request.lobby = flag("lobby");
    request.tournaments = !request.lobby && flag("tournaments");
    request.training = !request.lobby && !request.tournaments && flag("training");
    if (!request.lobby && !request.tournaments && !request.training) {
      if (!object.contains("tournament")) {
        throw FieldError{
            "say which: \"tournament\":NAME, \"tournaments\":true, \"lobby\":true or "
            "\"training\":true"};
      }
      request.tournament = string_field(object, "tournament", nullptr, 64);
    }
    return request;
  }
  if (type == "create_tournament") return parse_create_tournament(object);
  if (type == "start_tournament") {
    return TournamentRequest{TournamentRequest::Kind::kStart, tournament_name(object), {}};
  }
  if (type == "cancel_tournament") {
    return TournamentRequest{TournamentRequest::Kind::kCancel, tournament_name(object), {}};
  }
  if (type == "tournament") return parse_tournament(object);
  if (type == "export_tournament") {
    return TournamentRequest{TournamentRequest::Kind::kExport, tournament_name(object), {}};
  }
  if (type == "list_tournaments") return ListTournaments{};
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

// The fields of a state message (a frame of its own, or nested in game_started).
void write_state_fields(Writer& out, const StateView& view) {
  out.key("game_id").value(view.game_id);
  out.key("game").value(view.game);
  out.key("position").value(view.position);
  out.key("to_move").value_or_null(view.to_move);
  out.key("legal_moves").value(view.legal_moves);
  out.key("moves").value(view.moves);
  out.key("status").value(store::name_of(view.status));
  out.key("winner").value_or_null(view.winner);
  out.key("reason").value_or_null(view.reason);
  out.key("players").value(view.players);
  if (view.ai) {
    out.key("ai").begin_object();
    out.key("source").value(view.ai->source);
    out.key("agent").value(view.ai->agent);
    out.end_object();
  }
  if (!view.tournament.empty()) {
    out.key("tournament").value(view.tournament);
    out.key("round").value(view.round);
  }
  if (!view.start.empty()) out.key("start").value(view.start);
  if (view.clock) {
    out.key("clock").begin_object();
    out.key("move_ms").value(view.clock->move_ms);
    out.key("left_ms");
    if (view.clock->left_ms) {
      out.begin_array().value((*view.clock->left_ms)[0]).value((*view.clock->left_ms)[1]);
      out.end_array();
    } else {
      out.null();
    }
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
    case ErrorCode::kAlreadyExists:
      return "already_exists";
    case ErrorCode::kWrongStatus:
      return "wrong_status";
    case ErrorCode::kUnavailable:
      return "unavailable";
    case ErrorCode::kBusy:
      return "busy";
  }
  return "unknown";
}

// The hot path: a `move` request that is one flat object of plain fields is
// read by a small scanner straight into its MoveRequest, with no DOM (a map
// node, a key and a value per field, the lexer's buffers: two fifths of the
// server's allocations per move, and most of the parse's time). It accepts a
// strict subset of JSON: an object whose values are strings without escapes
// or bytes outside printable ASCII, integers, true, false and null. Anything
// else (an escape, a float, a nested value, a field of the wrong type,
// another type, malformed text) makes it give up, and parse_request reads the
// frame through the DOM, so every answer, errors included, is the DOM path's
// (protocol_test compares the two on thousands of frames).
namespace {

class MoveScanner {
 public:
  explicit MoveScanner(std::string_view text) : text_(text) {}

  std::optional<Request> scan() {
    if (!object() || !is_move_ || !game_id_ || !move_) return std::nullopt;
    return Request{std::move(id_), MoveRequest{std::move(*game_id_), std::move(*move_), ms_}, {}};
  }

 private:
  enum class Field { kOther, kType, kGameId, kMove, kId, kMs };

  void space() {
    while (at_ < text_.size() &&
           (text_[at_] == ' ' || text_[at_] == '\t' || text_[at_] == '\n' || text_[at_] == '\r')) {
      ++at_;
    }
  }
  bool take(char c) {
    space();
    if (at_ >= text_.size() || text_[at_] != c) return false;
    ++at_;
    return true;
  }
  // A string with no escape and nothing outside printable ASCII.
  std::optional<std::string_view> string() {
    if (!take('"')) return std::nullopt;
    const std::size_t start = at_;
    for (; at_ < text_.size(); ++at_) {
      const char c = text_[at_];
      if (c == '"') return text_.substr(start, at_++ - start);
      if (c == '\\' || c < 0x20 || c > 0x7e) return std::nullopt;
    }
    return std::nullopt;
  }
  // -?(0|[1-9][0-9]*) within int64, then something that is not part of a number.
  std::optional<std::int64_t> integer() {
    const std::size_t start = at_;
    if (at_ < text_.size() && text_[at_] == '-') ++at_;
    if (at_ >= text_.size() || text_[at_] < '0' || text_[at_] > '9') return std::nullopt;
    if (text_[at_] == '0' && at_ + 1 < text_.size() && text_[at_ + 1] >= '0' &&
        text_[at_ + 1] <= '9') {
      return std::nullopt;  // a leading zero
    }
    while (at_ < text_.size() && text_[at_] >= '0' && text_[at_] <= '9') ++at_;
    if (at_ < text_.size() && (text_[at_] == '.' || text_[at_] == 'e' || text_[at_] == 'E')) {
      return std::nullopt;  // a float
    }
    std::int64_t value = 0;
    const auto [end, error] = std::from_chars(text_.data() + start, text_.data() + at_, value);
    if (error != std::errc() || end != text_.data() + at_) return std::nullopt;  // past int64
    return value;
  }
  bool literal(std::string_view word) {
    if (text_.substr(at_, word.size()) != word) return false;
    at_ += word.size();
    return true;
  }

  bool object() {
    if (!take('{')) return false;
    space();
    if (at_ < text_.size() && text_[at_] == '}') {
      ++at_;
    } else {
      do {
        const auto name = string();
        if (!name || !take(':') || !value(field_of(*name))) return false;
      } while (take(','));
      if (!take('}')) return false;
    }
    space();
    return at_ == text_.size();  // nothing after the object
  }

  static Field field_of(std::string_view name) {
    return name == "type"      ? Field::kType
           : name == "game_id" ? Field::kGameId
           : name == "move"    ? Field::kMove
           : name == "id"      ? Field::kId
           : name == "ms"      ? Field::kMs
                               : Field::kOther;
  }

  // One value of `field`; false to give up. A later duplicate replaces an
  // earlier one, as in the DOM.
  bool value(Field field) {
    space();
    if (at_ >= text_.size()) return false;
    const char c = text_[at_];
    if (c == '"') {
      const auto text = string();
      if (!text) return false;
      switch (field) {
        case Field::kOther:
          return true;
        case Field::kType:
          is_move_ = *text == "move";
          return is_move_;
        case Field::kGameId:
        case Field::kMove:
          if (text->size() > kMaxFieldLength) return false;
          (field == Field::kGameId ? game_id_ : move_).emplace(*text);
          return true;
        case Field::kId:  // dump() of a string that needs no escape: the string in quotes
          if (text->size() + 2 > kMaxIdLength) return false;
          id_.assign(1, '"').append(*text).push_back('"');
          return true;
        case Field::kMs:
          return false;
      }
      return false;
    }
    if (c == '-' || (c >= '0' && c <= '9')) {
      const auto number = integer();
      if (!number) return false;
      if (field == Field::kId) {  // dump() of an integer is its decimal text ("-0" is "0")
        char digits[24];
        id_.assign(digits, std::to_chars(digits, digits + sizeof digits, *number).ptr);
        return true;
      }
      if (field == Field::kMs) {  // integer_field's range for "ms"
        if (*number < 0 || *number > 86'400'000) return false;
        ms_ = *number;
        return true;
      }
      return field == Field::kOther;
    }
    if (literal("null")) {
      // A null id or ms is an absent one; a null type, game_id or move is an error.
      if (field == Field::kId) id_.clear();
      if (field == Field::kMs) ms_.reset();
      return field == Field::kOther || field == Field::kId || field == Field::kMs;
    }
    if (literal("true") || literal("false")) return field == Field::kOther;
    return false;  // a nested value, or not JSON
  }

  std::string_view text_;
  std::size_t at_ = 0;
  bool is_move_ = false;
  std::optional<std::string> game_id_, move_;
  std::optional<std::int64_t> ms_;
  RequestId id_;
};

}  // namespace

std::variant<Request, ErrorReply> parse_request(std::string_view frame) {
  if (auto request = MoveScanner(frame).scan()) return std::move(*request);
  return parse_request_through_dom(frame);
}

std::variant<Request, ErrorReply> parse_request_through_dom(std::string_view frame) {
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
    return Request{id, parse_body(name, object), {}};
  } catch (const FieldError& e) {
    return ErrorReply{ErrorCode::kBadMessage, name + ": " + e.message, id};
  } catch (const std::string&) {
    return ErrorReply{ErrorCode::kUnknownType,
                      "unknown message type \"" + name.substr(0, kMaxNameLength) +
                          "\" (known: hello, new_game, move, resign, watch, join, list_games, "
                          "analyze, subscribe, unsubscribe, create_tournament, start_tournament, "
                          "cancel_tournament, tournament, list_tournaments, export_tournament)",
                      id};
  }
}

std::string welcome(const WelcomeView& welcome, const RequestId& id) {
  Writer out = message("welcome");
  out.key("protocol").value(kVersion);
  out.key("player").value(welcome.player);
  out.key("name").value(welcome.name);
  out.key("token").value(welcome.token);
  out.key("games").value(welcome.games);
  out.key("bot").value(welcome.bot);
  out.key("admin").value(welcome.admin);
  return end_message(out, id);
}

std::string ok(const RequestId& id) {
  Writer out = message("ok");
  return end_message(out, id);
}

std::string game_started(const StateView& view, int you, bool resumed, const RequestId& id) {
  Writer out = message("game_started");
  out.key("game_id").value(view.game_id);
  out.key("game").value(view.game);
  out.key("you").value(you);
  if (resumed) out.key("resumed").value(true);
  if (!view.tournament.empty()) {
    out.key("tournament").value(view.tournament);
    out.key("round").value(view.round);
  }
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

std::string health(const Health& health) {
  Writer out;
  out.begin_object();
  const auto& database = health.database;
  out.key("status").value(database && !database->connected ? "degraded" : "ok");
  out.key("version").value(kTabulaVersion);
  out.key("connections").value(health.connections);
  out.key("ongoing_games").value(health.ongoing_games);
  const bool sqlite = database && database->backend == store::Backend::kSqlite;
  out.key("sqlite_memory_bytes").value(sqlite ? database->memory_bytes : std::int64_t{0});
  out.key("database");
  if (!database) {
    out.null();
  } else {
    out.begin_object();
    out.key("backend").value(store::backend_name(database->backend));
    out.key("connected").value(database->connected);
    out.key("accepting_new_games").value(database->accepting_new_games);
    out.key("queued_writes").value(database->queued_writes);
    out.key("reconnects").value(database->reconnects);
    out.key("write_failures").value(database->write_failures);
    out.end_object();
  }
  out.key("http_cache_entries").value(health.http_cache_entries);
  out.key("http_cache_bytes").value(health.http_cache_bytes);
  out.key("http_cache_hits").value(health.http_cache_hits);
  out.key("http_cache_misses").value(health.http_cache_misses);
  out.key("instance").value(health.instance);
  out.key("owned_games").value(health.owned_games);
  out.key("director").value(health.director);
  out.key("cluster");
  if (!health.cluster) {
    out.null();
  } else {
    out.begin_object();
    out.key("instances_alive").value(health.cluster->instances_alive);
    out.key("connected").value(health.cluster->connected);
    out.key("events_heard").value(health.cluster->events_heard);
    out.key("forwarded").value(health.cluster->forwarded);
    out.key("adopted").value(health.cluster->adopted);
    out.end_object();
  }
  return end_message(out, {});
}

}  // namespace tabula::server::protocol
