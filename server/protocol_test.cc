// Protocol v1 codec: every request parses into its typed form, every bad frame
// becomes the documented error code, and replies carry the request's id.
#include "server/protocol.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>

#include "engine/version.h"

namespace tabula::server::protocol {
namespace {

using nlohmann::json;

ErrorReply parse_error(std::string_view frame) {
  auto parsed = parse_request(frame);
  EXPECT_TRUE(std::holds_alternative<ErrorReply>(parsed)) << frame;
  return std::holds_alternative<ErrorReply>(parsed) ? std::get<ErrorReply>(parsed)
                                                    : ErrorReply{ErrorCode::kBadJson, "", ""};
}

Request parse_ok(std::string_view frame) {
  auto parsed = parse_request(frame);
  EXPECT_TRUE(std::holds_alternative<Request>(parsed))
      << frame << ": "
      << (std::holds_alternative<ErrorReply>(parsed) ? std::get<ErrorReply>(parsed).message : "");
  return std::holds_alternative<Request>(parsed) ? std::get<Request>(parsed) : Request{};
}

TEST(Protocol, ParsesEveryRequestType) {
  auto hello = parse_ok(R"({"type":"hello","protocol":1,"name":"alice","id":7})");
  EXPECT_EQ(hello.id, "7");
  EXPECT_EQ(std::get<Hello>(hello.body).name, "alice");
  EXPECT_FALSE(std::get<Hello>(hello.body).token.has_value());
  EXPECT_EQ(*std::get<Hello>(parse_ok(R"({"type":"hello","protocol":1,"token":"ab"})").body).token,
            "ab");
  auto game = std::get<NewGame>(
      parse_ok(R"({"type":"new_game","game":"tictactoe","opponent":"human","side":"second"})")
          .body);
  EXPECT_EQ(game.game, "tictactoe");
  EXPECT_EQ(game.opponent, "human");
  EXPECT_EQ(game.side, "second");
  auto defaults = std::get<NewGame>(parse_ok(R"({"type":"new_game","game":"tictactoe"})").body);
  EXPECT_EQ(defaults.opponent, "ai");
  EXPECT_EQ(defaults.side, "first");
  EXPECT_EQ(defaults.position, "");
  EXPECT_EQ(
      std::get<NewGame>(
          parse_ok(R"({"type":"new_game","game":"checkers","position":"B:WK14:BK1,K5"})").body)
          .position,
      "B:WK14:BK1,K5");
  auto move = std::get<MoveRequest>(
      parse_ok(R"({"type":"move","game_id":"g1","move":"4","id":"m-1"})").body);
  EXPECT_EQ(move.game_id, "g1");
  EXPECT_EQ(move.move, "4");
  EXPECT_EQ(parse_ok(R"({"type":"move","game_id":"g1","move":"4","id":"m-1"})").id, "\"m-1\"");
  EXPECT_EQ(std::get<Resign>(parse_ok(R"({"type":"resign","game_id":"g2"})").body).game_id, "g2");
  EXPECT_EQ(std::get<Watch>(parse_ok(R"({"type":"watch","game_id":"g3"})").body).game_id, "g3");
  EXPECT_EQ(std::get<Join>(parse_ok(R"({"type":"join","game_id":"g4"})").body).game_id, "g4");
  EXPECT_TRUE(std::holds_alternative<ListGames>(parse_ok(R"({"type":"list_games"})").body));
  auto analyze = std::get<Analyze>(
      parse_ok(R"({"type":"analyze","game":"tictactoe","position":"X../.../...","model":"m"})")
          .body);
  EXPECT_EQ(analyze.position, "X../.../...");
  EXPECT_EQ(analyze.model, "m");
}

TEST(Protocol, BadFramesGetTheirErrorCodes) {
  EXPECT_EQ(parse_error("{not json").code, ErrorCode::kBadJson);
  EXPECT_EQ(parse_error("").code, ErrorCode::kBadJson);
  EXPECT_EQ(parse_error("[1,2]").code, ErrorCode::kBadMessage);
  EXPECT_EQ(parse_error(R"({"id":1})").code, ErrorCode::kBadMessage);
  EXPECT_EQ(parse_error(R"({"type":5})").code, ErrorCode::kBadMessage);
  EXPECT_EQ(parse_error(R"({"type":"fly"})").code, ErrorCode::kUnknownType);
  EXPECT_EQ(parse_error(R"({"type":"move","game_id":"g1"})").code, ErrorCode::kBadMessage);
  EXPECT_EQ(parse_error(R"({"type":"move","game_id":"g1","move":4})").code, ErrorCode::kBadMessage);
  EXPECT_EQ(parse_error(R"({"type":"hello","protocol":2})").code, ErrorCode::kBadMessage);
  EXPECT_EQ(parse_error(R"({"type":"hello"})").code, ErrorCode::kBadMessage);
  EXPECT_EQ(parse_error(R"({"type":"new_game","game":"tictactoe","side":"middle"})").code,
            ErrorCode::kBadMessage);
  EXPECT_EQ(parse_error(R"({"type":"list_games","id":[1]})").code, ErrorCode::kBadMessage);
  // The id of a bad request is still echoed, so a client can match the error.
  const auto error = parse_error(R"({"type":"move","id":12})");
  EXPECT_EQ(error.id, "12");
  EXPECT_NE(error.message.find("game_id"), std::string::npos) << error.message;
  const auto reply = json::parse(protocol::error(error));
  EXPECT_EQ(reply["type"], "error");
  EXPECT_EQ(reply["code"], "bad_message");
  EXPECT_EQ(reply["id"], 12);
}

// What a parse gave, as text, to compare the fast path with the DOM path.
std::string describe(const std::variant<Request, ErrorReply>& parsed) {
  if (const auto* error = std::get_if<ErrorReply>(&parsed)) {
    return "error " + std::string(code_name(error->code)) + " [" + error->message +
           "] id=" + error->id;
  }
  const auto& request = std::get<Request>(parsed);
  std::string text = "request " + std::to_string(request.body.index()) + " id=" + request.id;
  if (const auto* move = std::get_if<MoveRequest>(&request.body)) {
    text += " game=" + move->game_id + " move=" + move->move +
            " ms=" + (move->ms ? std::to_string(*move->ms) : "none");
  }
  return text;
}

TEST(Protocol, TheMoveFastPathAgreesWithTheDomOnEveryFrame) {
  std::vector<std::string> frames = {
      R"({"type":"move","game_id":"g0001951d2e3f4a5b","move":"4","id":17})",
      R"({"type":"move","game_id":"g1","move":"11-15","id":"abc"})",
      R"({"id":-3,"move":"4","game_id":"g1","type":"move"})",
      R"({"type":"move","game_id":"g1","move":"4","ms":12})",
      R"({"type":"move","game_id":"g1","move":"4","ms":null,"id":null})",
      R"({"type":"move","game_id":"g1","move":"4","ms":-1})",
      R"({"type":"move","game_id":"g1","move":"4","ms":86400001})",
      R"({"type":"move","game_id":"g1","move":"4","ms":1.5})",
      R"({"type":"move","game_id":"g1","move":"4","ms":"5"})",
      R"({"type":"move","game_id":"g1","move":"4","id":1.5})",
      R"({"type":"move","game_id":"g1","move":"4","id":true})",
      R"({"type":"move","game_id":"g1","move":"4","id":18446744073709551615})",
      R"({"type":"move","game_id":"g1","move":"4","id":"a"b"})",
      R"({"type":"move","game_id":"g1","move":"4","id":"é"})",
      R"({"type":"move","game_id":"g1","move":"4","id":"0123456789012345678901234567890123456789012345678901234567890123"})",
      R"({"type":"move","game_id":"g1","move":4})",
      R"({"type":"move","game_id":null,"move":"4"})",
      R"({"type":"move","move":"4"})",
      R"({"type":"move","game_id":"g1"})",
      R"({"type":"move","game_id":"g1","move":"4","extra":{"nested":[1,2]}})",
      R"({"type":"move","game_id":"g1","move":"4","extra":[1],"flag":true,"x":null})",
      R"({"type":"move","type":"hello","game_id":"g1","move":"4"})",
      R"({"type":"hello","type":"move","game_id":"g1","move":"4"})",
      R"({"type":"move","game_id":"g1","game_id":"g2","move":"4"})",
      R"({"type":"move","game_id":"g1","move":"4"} )",
      R"({"type":"move","game_id":"g1","move":"4"} x)",
      R"({"type":"move","game_id":"g1","move":"4")",
      R"([{"type":"move","game_id":"g1","move":"4"}])",
      R"("move")",
      R"({"type":"mover","game_id":"g1","move":"4"})",
      R"({"type":"resign","game_id":"g1","move":"4"})",
      R"({"type":"move","game_id":"g1","move":"4"})",
  };
  // Frames put together from random fields, values and spacing.
  std::mt19937 rng(24);
  const std::vector<std::string> keys = {"type", "game_id", "move", "id", "ms", "x", "", "typ"};
  const std::vector<std::string> values = {"\"move\"",
                                           "\"g1\"",
                                           "\"4\"",
                                           "\"\"",
                                           "0",
                                           "-0",
                                           "7",
                                           "-12",
                                           "86400000",
                                           "86400001",
                                           "9223372036854775807",
                                           "9223372036854775808",
                                           "18446744073709551616",
                                           "1e2",
                                           "1.0",
                                           "true",
                                           "false",
                                           "null",
                                           "[]",
                                           "{}",
                                           "{\"a\":1}",
                                           "\"a\\nb\"",
                                           "\"\\u0034\"",
                                           "01",
                                           "-",
                                           "\"\x7f\"",
                                           "\"\xc3\xa9\"",
                                           "\"\x01\""};
  const std::vector<std::string> spaces = {"", " ", "\n", "\t", "\r\n  "};
  for (int i = 0; i < 20000; ++i) {
    std::string frame = spaces[rng() % spaces.size()] + "{";
    const int fields = static_cast<int>(rng() % 6);
    std::vector<int> order = {0, 1, 2};  // most frames are moves
    for (int f = 0; f < fields; ++f) order.push_back(static_cast<int>(rng() % keys.size()));
    std::shuffle(order.begin(), order.end(), rng);
    for (std::size_t f = 0; f < order.size(); ++f) {
      if (f > 0) frame += spaces[rng() % spaces.size()] + ",";
      const std::string& key = keys[order[f]];
      std::string value = values[rng() % values.size()];
      if (rng() % 2 == 0)
        value = key == "type" ? "\"move\"" : key == "ms" || key == "id" ? "5" : "\"v\"";
      frame += spaces[rng() % spaces.size()] + "\"" + key + "\"" + spaces[rng() % spaces.size()] +
               ":" + spaces[rng() % spaces.size()] + value;
    }
    frame += spaces[rng() % spaces.size()] + "}" + spaces[rng() % spaces.size()];
    frames.push_back(frame);
  }
  // And seeded mutations of them all: bytes dropped, doubled or changed.
  const std::string alphabet = "{}[]\":,0123456789-.e\\ntuflsa \x01\xc3\xa9";
  const std::size_t base = frames.size();
  for (int i = 0; i < 40000; ++i) {
    std::string frame = frames[rng() % base];
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits && !frame.empty(); ++e) {
      const std::size_t at = rng() % frame.size();
      switch (rng() % 3) {
        case 0:
          frame.erase(at, 1);
          break;
        case 1:
          frame.insert(at, 1, frame[at]);
          break;
        default:
          frame[at] = alphabet[rng() % alphabet.size()];
      }
    }
    frames.push_back(frame);
  }
  int moves = 0;
  for (const std::string& frame : frames) {
    const auto parsed = parse_request(frame);
    ASSERT_EQ(describe(parsed), describe(parse_request_through_dom(frame))) << frame;
    if (const auto* request = std::get_if<Request>(&parsed)) {
      moves += std::holds_alternative<MoveRequest>(request->body);
    }
  }
  EXPECT_GT(moves, 3000);  // plenty of the frames are moves, the fast path's case
}

TEST(Protocol, StateCarriesEveryDocumentedField) {
  StateView view;
  view.game_id = "g1";
  view.game = "tictactoe";
  view.position = "X../.O./...";
  view.to_move = 0;
  view.legal_moves = {"1", "2"};
  view.moves = {"0", "4"};
  view.players = {std::string("alice"), std::nullopt};
  view.ai = AiInfo{"q_table", "tictactoe"};
  const auto message = json::parse(state(view, "\"x\""));
  EXPECT_EQ(message["type"], "state");
  EXPECT_EQ(message["id"], "x");
  EXPECT_EQ(message["position"], "X../.O./...");
  EXPECT_EQ(message["to_move"], 0);
  EXPECT_EQ(message["legal_moves"], json({"1", "2"}));
  EXPECT_EQ(message["moves"], json({"0", "4"}));
  EXPECT_EQ(message["status"], "ongoing");
  EXPECT_TRUE(message["winner"].is_null());
  EXPECT_TRUE(message["reason"].is_null());
  EXPECT_TRUE(message["players"][1].is_null());
  EXPECT_EQ(message["ai"]["source"], "q_table");
  EXPECT_FALSE(json::parse(state(view, "")).contains("id"));
}

TEST(Protocol, RepliesAreValidJsonWhateverTheStringsHold) {
  // Quotes, backslashes, control characters, non-ASCII text and a UTF-8
  // sequence cut short (a name truncated at its length limit) all survive as
  // JSON strings: an independent parser reads back what was meant.
  const std::string awkward = "a\"b\\c\nd\te\x01 \xc3\xa9t\xc3\xa9";
  const auto welcome_message = json::parse(welcome({"p1", awkward, "tok", {"tictactoe"}}, "3"));
  EXPECT_EQ(welcome_message["name"], awkward);
  EXPECT_EQ(welcome_message["id"], 3);
  EXPECT_EQ(welcome_message["games"], json({"tictactoe"}));
  const auto cut = json::parse(error(ErrorCode::kBadMessage, "name \xc3", "\"q\""));
  EXPECT_EQ(cut["message"], "name \xef\xbf\xbd");  // U+FFFD replaces the broken sequence
  EXPECT_EQ(cut["id"], "q");
  StateView view;
  view.game_id = "g\"1";
  view.players = {awkward, std::nullopt};
  const auto started = json::parse(game_started(view, 1, true, "{\"k\":[1,2]}"));
  EXPECT_EQ(started["type"], "game_started");
  EXPECT_EQ(started["you"], 1);
  EXPECT_EQ(started["resumed"], true);
  EXPECT_EQ(started["id"], json({{"k", {1, 2}}}));
  EXPECT_EQ(started["state"]["type"], "state");
  EXPECT_EQ(started["state"]["game_id"], "g\"1");
  EXPECT_EQ(started["state"]["players"][0], awkward);
  EXPECT_TRUE(started["state"]["to_move"].is_null());
  EXPECT_EQ(started["state"]["legal_moves"], json::array());
}

TEST(Protocol, RepliesMatchNlohmannOnRandomStrings) {
  // Random bytes (valid UTF-8 or not, control characters, quotes) in every
  // string field: the reply must parse, and each field must read back as what
  // nlohmann itself makes of the string (its dump with the same replacement).
  std::mt19937 rng(2026);
  const std::string alphabet =
      std::string("ab\"\\/\n\t\x01\x1f\x7f ") + '\0' + "\xc3\xa9\xe2\x82\xac\xff\x80";
  auto random_text = [&] {
    std::string text;
    const int length = std::uniform_int_distribution<int>(0, 12)(rng);
    for (int i = 0; i < length; ++i) {
      text += alphabet[std::uniform_int_distribution<std::size_t>(0, alphabet.size() - 1)(rng)];
    }
    return text;
  };
  auto expected = [](const std::string& text) {
    return json::parse(json(text).dump(-1, ' ', false, json::error_handler_t::replace));
  };
  for (int round = 0; round < 2000; ++round) {
    const std::string name = random_text(), token = random_text(), game = random_text();
    const auto welcome_message = json::parse(welcome({"p1", name, token, {game}}, ""));
    ASSERT_EQ(welcome_message["name"], expected(name));
    ASSERT_EQ(welcome_message["token"], expected(token));
    ASSERT_EQ(welcome_message["games"][0], expected(game));
    StateView view;
    view.game_id = random_text();
    view.position = random_text();
    view.reason = random_text();
    view.legal_moves = {random_text(), random_text()};
    view.players = {random_text(), std::nullopt};
    const auto message = json::parse(state(view, ""));
    ASSERT_EQ(message["game_id"], expected(view.game_id));
    ASSERT_EQ(message["position"], expected(view.position));
    ASSERT_EQ(message["reason"], view.reason.empty() ? json(nullptr) : expected(view.reason));
    ASSERT_EQ(message["legal_moves"][1], expected(view.legal_moves[1]));
    ASSERT_EQ(message["players"][0], expected(*view.players[0]));
  }
}

TEST(Protocol, AnalysisListsEveryMoveWithItsValueAndVisits) {
  Analysis result{"tictactoe", "X../.../...", {{"4", 0.5, 12}, {"0", -0.125, 3}},
                  "4",         "q_table",     "m"};
  const auto message = json::parse(analysis(result, "9"));
  EXPECT_EQ(message["type"], "analysis");
  EXPECT_EQ(message["q"], json({{"4", 0.5}, {"0", -0.125}}));
  EXPECT_EQ(message["visits"], json({{"4", 12}, {"0", 3}}));
  EXPECT_EQ(message["best"], "4");
  EXPECT_EQ(message["id"], 9);
  const auto list =
      json::parse(game_list({{"g1", "tictactoe", "open", {std::nullopt, "bob"}, 2}}, ""));
  EXPECT_EQ(list["games"][0]["players"], json({nullptr, "bob"}));
  EXPECT_EQ(list["games"][0]["moves"], 2);
  EXPECT_FALSE(list.contains("id"));
  Health alone;
  alone.connections = 3;
  alone.ongoing_games = 1;
  alone.http_cache_entries = 2;
  alone.http_cache_bytes = 4096;
  alone.http_cache_hits = 7;
  alone.http_cache_misses = 5;
  alone.instance = "host:8080";
  alone.owned_games = 1;
  EXPECT_EQ(json::parse(health(alone)), json({{"status", "ok"},
                                              {"version", kTabulaVersion},
                                              {"connections", 3},
                                              {"ongoing_games", 1},
                                              {"sqlite_memory_bytes", 0},
                                              {"database", nullptr},
                                              {"http_cache_entries", 2},
                                              {"http_cache_bytes", 4096},
                                              {"http_cache_hits", 7},
                                              {"http_cache_misses", 5},
                                              {"instance", "host:8080"},
                                              {"owned_games", 1},
                                              {"director", true},
                                              {"cluster", nullptr}}));
  store::StoreHealth sqlite;
  sqlite.memory_bytes = 65536;
  sqlite.queued_writes = 2;
  Health with_sqlite;
  with_sqlite.connections = 3;
  with_sqlite.ongoing_games = 1;
  with_sqlite.database = sqlite;
  const json sqlite_health = json::parse(health(with_sqlite));
  EXPECT_EQ(sqlite_health["sqlite_memory_bytes"], 65536);
  EXPECT_EQ(sqlite_health["database"], json({{"backend", "sqlite"},
                                             {"connected", true},
                                             {"accepting_new_games", true},
                                             {"queued_writes", 2},
                                             {"reconnects", 0},
                                             {"write_failures", 0}}));
  // One of several instances: which answered, what it runs, what it hears.
  Health several;
  several.instance = "b";
  several.owned_games = 4;
  several.director = false;
  several.cluster = Health::Cluster{3, true, 120, 7, 2};
  const json instance = json::parse(health(several));
  EXPECT_EQ(instance["instance"], "b");
  EXPECT_EQ(instance["owned_games"], 4);
  EXPECT_EQ(instance["director"], false);
  EXPECT_EQ(instance["cluster"], json({{"instances_alive", 3},
                                       {"connected", true},
                                       {"events_heard", 120},
                                       {"forwarded", 7},
                                       {"adopted", 2}}));
  store::StoreHealth away;
  away.backend = store::Backend::kPostgres;
  away.connected = false;
  away.accepting_new_games = false;
  Health degraded_health;
  degraded_health.database = away;
  const json degraded = json::parse(health(degraded_health));
  EXPECT_EQ(degraded["status"], "degraded");
  EXPECT_EQ(degraded["database"]["backend"], "postgresql");
  EXPECT_EQ(degraded["database"]["accepting_new_games"], false);
}

TEST(Protocol, ErrorCodeNamesAreTheContract) {
  EXPECT_EQ(code_name(ErrorCode::kBadJson), "bad_json");
  EXPECT_EQ(code_name(ErrorCode::kBadMessage), "bad_message");
  EXPECT_EQ(code_name(ErrorCode::kUnknownType), "unknown_type");
  EXPECT_EQ(code_name(ErrorCode::kUnknownGame), "unknown_game");
  EXPECT_EQ(code_name(ErrorCode::kNotFound), "not_found");
  EXPECT_EQ(code_name(ErrorCode::kIllegalMove), "illegal_move");
  EXPECT_EQ(code_name(ErrorCode::kNotYourTurn), "not_your_turn");
  EXPECT_EQ(code_name(ErrorCode::kGameOver), "game_over");
  EXPECT_EQ(code_name(ErrorCode::kUnauthorized), "unauthorized");
  EXPECT_EQ(code_name(ErrorCode::kTooLarge), "too_large");
  EXPECT_EQ(code_name(ErrorCode::kRateLimited), "rate_limited");
  EXPECT_EQ(code_name(ErrorCode::kAlreadyExists), "already_exists");
  EXPECT_EQ(code_name(ErrorCode::kWrongStatus), "wrong_status");
  EXPECT_EQ(code_name(ErrorCode::kUnavailable), "unavailable");
  EXPECT_EQ(code_name(ErrorCode::kBusy), "busy");
}

TEST(Protocol, TournamentRequestsParseWithTheDocumentedDefaults) {
  const auto create = std::get<CreateTournament>(
      parse_ok(R"({"type":"create_tournament","name":"spring-1","game":"checkers",
                  "entrants":["a","b","c"]})")
          .body);
  EXPECT_EQ(create.format, store::TournamentFormat::kRoundRobin);
  EXPECT_EQ(create.rounds, 1);
  EXPECT_EQ(create.games_per_pair, 2);
  EXPECT_EQ(create.clock.move_ms, 1000);  // no clock: one second a move
  EXPECT_EQ(create.clock.base_ms, 0);
  EXPECT_EQ(create.concurrency, 4);
  EXPECT_FALSE(create.openings.has_value());  // the game's default
  EXPECT_EQ(create.seed, 1u);
  const auto timed = std::get<CreateTournament>(
      parse_ok(R"({"type":"create_tournament","name":"t","game":"tictactoe","format":"swiss",
                  "entrants":["a","b"],"rounds":5,"clock":{"base_ms":60000,"increment_ms":500},
                  "openings":["X../.../...","..../"],"seed":9223372036854775807})")
          .body);
  EXPECT_EQ(timed.format, store::TournamentFormat::kSwiss);
  EXPECT_EQ(timed.clock.move_ms, 0);  // with a clock, no per-move limit unless asked
  EXPECT_EQ(timed.clock.base_ms, 60000);
  EXPECT_EQ(timed.clock.increment_ms, 500);
  EXPECT_EQ(timed.positions.size(), 2u);
  EXPECT_EQ(*timed.openings, "");
  EXPECT_EQ(timed.rounds, 5);
  EXPECT_EQ(timed.seed, 9223372036854775807u);  // seeds are JSON integers up to 2^63 - 1
  const auto move =
      std::get<MoveRequest>(parse_ok(R"({"type":"move","game_id":"g1","move":"4","ms":37})").body);
  EXPECT_EQ(move.ms, 37);
  const auto lobby = std::get<Subscribe>(parse_ok(R"({"type":"subscribe","lobby":true})").body);
  EXPECT_TRUE(lobby.lobby);
  EXPECT_FALSE(lobby.tournaments);
  const auto list =
      std::get<Subscribe>(parse_ok(R"({"type":"unsubscribe","tournaments":true})").body);
  EXPECT_TRUE(list.tournaments);
  EXPECT_FALSE(list.lobby);
  EXPECT_FALSE(list.on);
  EXPECT_EQ(list.tournament, "");
  const auto training =
      std::get<Subscribe>(parse_ok(R"({"type":"subscribe","training":true})").body);
  EXPECT_TRUE(training.training);
  EXPECT_TRUE(training.on);
  EXPECT_FALSE(training.lobby || training.tournaments);
  EXPECT_EQ(training.tournament, "");
  const auto off = std::get<Subscribe>(parse_ok(R"({"type":"unsubscribe","tournament":"t"})").body);
  EXPECT_FALSE(off.on);
  EXPECT_EQ(off.tournament, "t");
  EXPECT_EQ(
      std::get<TournamentRequest>(parse_ok(R"({"type":"start_tournament","name":"t"})").body).kind,
      TournamentRequest::Kind::kStart);
  EXPECT_TRUE(
      std::holds_alternative<ListTournaments>(parse_ok(R"({"type":"list_tournaments"})").body));
}

TEST(Protocol, BadTournamentRequestsSayWhatIsWrong) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"type":"create_tournament","name":"a b","game":"x","entrants":["a","b"]})", "name"},
      {R"({"type":"create_tournament","name":"t","game":"x","entrants":["a"]})", "2 to 256"},
      {R"({"type":"create_tournament","name":"t","game":"x","entrants":["a","a"]})", "twice"},
      {R"({"type":"create_tournament","name":"t","game":"x","entrants":["a",7]})", "bot names"},
      {R"({"type":"create_tournament","name":"t","game":"x","entrants":["a","b"],"format":"ko"})",
       "one of"},
      {R"({"type":"create_tournament","name":"t","game":"x","entrants":["a","b"],"rounds":0})",
       "rounds"},
      {R"({"type":"create_tournament","name":"t","game":"x","entrants":["a","b"],
           "games_per_pair":1e3})",
       "integer"},
      {R"({"type":"create_tournament","name":"t","game":"x","entrants":["a","b"],
           "move_time_ms":0})",
       "needs a clock"},
      {R"({"type":"create_tournament","name":"t","game":"x","entrants":["a","b"],
           "clock":{"increment_ms":5}})",
       "base_ms"},
      {R"({"type":"create_tournament","name":"t","game":"x","entrants":["a","b"],
           "openings":"all"})",
       "one of"},
      {R"({"type":"create_tournament","name":"t","game":"x","entrants":["a","b"],
           "seed":-1})",
       "seed"},
      {R"({"type":"create_tournament","name":"t","game":"x","entrants":["a","b"],
           "concurrency":99999999999999999999})",
       "concurrency"},
      {R"({"type":"move","game_id":"g","move":"1","ms":-5})", "ms"},
      {R"({"type":"subscribe"})", "lobby"},
      {R"({"type":"subscribe","tournaments":false})", "tournaments"},
      {R"({"type":"tournament","name":"t","anchor":{"name":"a"}})", "anchor"},
      {R"({"type":"tournament","name":"t","anchor":{"name":"a","rating":"1500"}})", "anchor"},
      {R"({"type":"tournament","name":"t","anchor":{"name":"a","rating":1e300}})", "anchor"},
      {R"({"type":"tournament","name":"t","anchor":"a=1500"})", "anchor"},
  };
  for (const auto& [frame, words] : cases) {
    const ErrorReply error = parse_error(frame);
    EXPECT_EQ(error.code, ErrorCode::kBadMessage) << frame;
    EXPECT_NE(error.message.find(words), std::string::npos) << frame << ": " << error.message;
  }
}

TEST(Protocol, TheTournamentRequestTakesAnAnchor) {
  const auto plain =
      std::get<TournamentRequest>(parse_ok(R"({"type":"tournament","name":"t"})").body);
  EXPECT_FALSE(plain.anchor.has_value());
  const auto anchored = std::get<TournamentRequest>(
      parse_ok(R"({"type":"tournament","name":"t","anchor":{"name":"ab","rating":-250.5}})").body);
  ASSERT_TRUE(anchored.anchor.has_value());
  EXPECT_EQ(anchored.anchor->name, "ab");
  EXPECT_EQ(anchored.anchor->rating, -250.5);
}

TEST(Protocol, TheTournamentObjectHasEveryDocumentedField) {
  TournamentView view;
  view.name = "spring";
  view.game = "checkers";
  view.format = store::TournamentFormat::kSwiss;
  view.status = store::TournamentStatus::kRunning;
  view.entrants = {"a", "b", "c"};
  view.clock = {100, 0, 0};
  view.standings.push_back({1, "a", 1, 1, 0, 0, 1.0, 95.0, 80.0});
  view.pairs.push_back({"a", "b", 1, 0, 0, std::nullopt, std::nullopt, 1.0});
  view.reasons = {{"null", 1}};
  view.schedule.push_back(
      {1,
       {{"a", "b", {{"g1", {"a", "b"}, "9-13 21-17 5-9", store::SlotStatus::kWin, 0, "", 40}}},
        {"c", "", {}}}});
  const json t = json::parse(tournament(view, "5"));
  for (const char* field :
       {"name",     "game",           "format",       "status",      "entrants",
        "rounds",   "games_per_pair", "move_time_ms", "clock",       "concurrency",
        "openings", "seed",           "created_at",   "started_at",  "finished_at",
        "round",    "rounds_total",   "games_played", "games_total", "standings",
        "pairs",    "reasons",        "schedule",     "running"}) {
    EXPECT_TRUE(t.contains(field)) << field;
  }
  EXPECT_EQ(t["id"], 5);
  EXPECT_TRUE(t["clock"].is_null());
  EXPECT_EQ(t["move_time_ms"], 100);
  EXPECT_TRUE(t["pairs"][0]["elo"].is_null());  // all wins: no finite Elo
  EXPECT_EQ(t["standings"][0]["rating_error"], 80.0);
  EXPECT_EQ(t["schedule"][0]["pairings"][1]["bye"], true);
  EXPECT_TRUE(t["schedule"][0]["pairings"][1]["b"].is_null());
  EXPECT_TRUE(t["schedule"][0]["pairings"][0]["games"][0]["reason"].is_null());
  EXPECT_EQ(t["reasons"]["null"], 1);
  EXPECT_EQ(t["format"], "swiss");
  EXPECT_EQ(t["status"], "running");
  EXPECT_EQ(t["schedule"][0]["pairings"][0]["games"][0]["status"], "win");
  EXPECT_EQ(result_text(store::SlotStatus::kWin, 1), "0-1");
  EXPECT_EQ(result_text(store::SlotStatus::kDraw, -1), "1/2-1/2");
  EXPECT_EQ(result_text(store::SlotStatus::kAborted, -1), "*");
}

}  // namespace
}  // namespace tabula::server::protocol
