#include "clients/cli/tournament_export.h"

#include <sstream>

#include "clients/cli/common.h"
#include "engine/rng.h"
#include "games/checkers/checkers.h"
#include "games/checkers/pdn.h"

namespace tabula::cli {
namespace {

using nlohmann::json;

std::string text_or(const json& value, const std::string& fallback) {
  return value.is_string() ? value.get<std::string>() : fallback;
}

// "2026-12-16T18:00:00Z" -> "2026.12.16" (PDN's date), "????.??.??" if unknown.
std::string pdn_date(const json& time, const std::string& fallback) {
  const std::string text = text_or(time, fallback);
  if (text.size() < 10) return "????.??.??";
  return text.substr(0, 4) + "." + text.substr(5, 2) + "." + text.substr(8, 2);
}

std::string pdn_game(const checkers::Checkers& rules, const std::string& event, const json& game,
                     const std::string& started_at) {
  checkers::PdnGame pdn;
  pdn.start_fen = text_or(game.at("start"), "");
  auto state = pdn.start_fen.empty() ? rules.initial_state() : [&] {
    auto parsed = rules.parse_state(pdn.start_fen);
    if (!parsed)
      throw RunError("export: game " + game.value("game_id", "?") + ": " + parsed.error());
    return *parsed;
  }();
  Rng rng(0);
  for (const json& text : game.at("moves")) {
    auto move = rules.parse_move(state, text.get<std::string>());
    if (!move) throw RunError("export: game " + game.value("game_id", "?") + ": " + move.error());
    pdn.moves.push_back(*move);
    rules.apply(state, *move, rng);
  }
  pdn.result = game.value("result", "*");
  const json& players = game.at("players");
  pdn.tags = {
      {"Event", event},
      {"Site", "Tabula"},
      {"Date", pdn_date(game.at("started_at"), started_at)},
      {"Round", std::to_string(game.value("round", 0))},
      {"Black", text_or(players[0], "?")},
      {"White", text_or(players[1], "?")},
      {"Result", pdn.result},
      {"GameType", "21"},
      {"Termination",
       game.at("status") == "aborted" ? "cancelled" : text_or(game.at("reason"), "normal")}};
  if (const std::string opening = text_or(game.at("opening"), ""); !opening.empty()) {
    pdn.tags.emplace_back("Opening", opening);
  }
  pdn.tags.emplace_back("GameId", game.value("game_id", ""));
  return checkers::write_pdn(rules, pdn);
}

// A CSV field, quoted when it holds a comma, a quote or a line end (RFC 4180).
std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string csv(const json& exported) {
  std::ostringstream out;
  out << "tournament,round,pairing,index,game_id,first,second,result,status,reason,opening,start,"
         "plies,server_ms,bot_ms,started_at,finished_at,moves\n";
  for (const json& game : exported.at("games")) {
    std::int64_t server_ms = 0, bot_ms = 0;
    for (const json& ms : game.at("move_ms")) server_ms += ms.get<std::int64_t>();
    for (const json& ms : game.at("bot_ms")) bot_ms += ms.is_number() ? ms.get<std::int64_t>() : 0;
    std::string moves;
    for (const json& move : game.at("moves")) {
      if (!moves.empty()) moves += ' ';
      moves += move.get<std::string>();
    }
    const json& players = game.at("players");
    out << csv_field(exported.value("name", "")) << "," << game.value("round", 0) << ","
        << game.value("pairing", 0) << "," << game.value("index", 0) << ","
        << game.value("game_id", "") << "," << csv_field(text_or(players[0], "")) << ","
        << csv_field(text_or(players[1], "")) << "," << game.value("result", "*") << ","
        << game.value("status", "") << "," << text_or(game.at("reason"), "") << ","
        << csv_field(text_or(game.at("opening"), "")) << ","
        << csv_field(text_or(game.at("start"), "")) << "," << game.at("moves").size() << ","
        << server_ms << "," << bot_ms << "," << text_or(game.at("started_at"), "") << ","
        << text_or(game.at("finished_at"), "") << "," << csv_field(moves) << "\n";
  }
  return out.str();
}

}  // namespace

std::string export_tournament_text(const json& exported, const std::string& format,
                                   const std::string& started_at) {
  if (format == "json") {
    json copy = exported;
    copy.erase("id");
    return copy.dump() + "\n";
  }
  if (format == "csv") return csv(exported);
  if (format != "pdn") throw UsageError("export: --format must be pdn, csv or json");
  if (exported.value("game", "") != checkers::Checkers::kName) {
    throw UsageError("export: PDN is for checkers; " + exported.value("game", "?") +
                     " exports as csv or json");
  }
  const checkers::Checkers rules;
  std::string out;
  for (const json& game : exported.at("games")) {
    if (!out.empty()) out += "\n";
    out += pdn_game(rules, exported.value("name", "?"), game, started_at);
  }
  return out;
}

}  // namespace tabula::cli
