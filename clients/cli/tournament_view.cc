#include "clients/cli/tournament_view.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <vector>

#include "clients/cli/common.h"
#include "server/tournament_plan.h"

namespace tabula::cli {
namespace {

using nlohmann::json;

json optional_number(const std::optional<double>& value) {
  return value ? json(*value) : json(nullptr);
}

// The table recomputed from the finished games of the schedule, with the
// anchor entrant's rating fixed.
json anchored(const json& tournament, const AnchorSpec& anchor) {
  const auto names = tournament.at("entrants").get<std::vector<std::string>>();
  const auto found = std::find(names.begin(), names.end(), anchor.name);
  if (found == names.end()) {
    throw UsageError("--anchor: '" + anchor.name + "' is no entrant of " +
                     tournament.value("name", "the tournament"));
  }
  std::map<std::string, int> index;
  for (std::size_t i = 0; i < names.size(); ++i) index[names[i]] = static_cast<int>(i);
  std::vector<server::PlayedGame> played;
  for (const json& round : tournament.at("schedule")) {
    for (const json& pairing : round.at("pairings")) {
      if (pairing.at("b").is_null()) {
        played.push_back({index.at(pairing.at("a")), -1, 1.0, ""});
        continue;
      }
      for (const json& game : pairing.at("games")) {
        const std::string status = game.at("status");
        if (status != "win" && status != "draw") continue;
        const double score = status == "draw" ? 0.5 : game.at("winner") == 0 ? 1.0 : 0.0;
        const json& reason = game.at("reason");
        played.push_back({index.at(game.at("players")[0]), index.at(game.at("players")[1]), score,
                          reason.is_string() ? reason.get<std::string>() : ""});
      }
    }
  }
  BradleyTerryOptions ratings;
  ratings.anchor = RatingAnchor{static_cast<int>(found - names.begin()), anchor.rating};
  const server::Table table = server::standings_table(names, played, ratings);
  json out = {{"standings", json::array()}, {"pairs", json::array()}, {"reasons", json::object()}};
  for (const auto& row : table.standings) {
    out["standings"].push_back({{"rank", row.rank},
                                {"name", row.name},
                                {"games", row.games},
                                {"wins", row.wins},
                                {"draws", row.draws},
                                {"losses", row.losses},
                                {"points", row.points},
                                {"rating", row.rating},
                                {"rating_error", row.rating_error}});
  }
  for (const auto& pair : table.pairs) {
    out["pairs"].push_back({{"a", pair.a},
                            {"b", pair.b},
                            {"wins", pair.wins},
                            {"draws", pair.draws},
                            {"losses", pair.losses},
                            {"elo", optional_number(pair.elo)},
                            {"elo_error", optional_number(pair.elo_error)},
                            {"los", pair.los}});
  }
  for (const auto& [reason, count] : table.reasons) out["reasons"][reason] = count;
  return out;
}

std::string signed_number(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%+.*f", decimals, value);
  return text;
}

}  // namespace

AnchorSpec parse_anchor(const std::string& text) {
  const auto equals = text.find('=');
  if (equals == std::string::npos || equals == 0) {
    throw UsageError("--anchor: '" + text + "' is not NAME=RATING");
  }
  AnchorSpec anchor{text.substr(0, equals), 0};
  try {
    std::size_t used = 0;
    const std::string number = text.substr(equals + 1);
    anchor.rating = std::stod(number, &used);
    if (used != number.size()) throw std::invalid_argument(number);
  } catch (const std::exception&) {
    throw UsageError("--anchor: bad rating in '" + text + "'");
  }
  return anchor;
}

json standings_json(const json& tournament, const std::optional<AnchorSpec>& anchor) {
  json out = {{"tournament", tournament.at("name")},
              {"game", tournament.at("game")},
              {"format", tournament.at("format")},
              {"status", tournament.at("status")},
              {"games_played", tournament.at("games_played")}};
  if (anchor) {
    json table = anchored(tournament, *anchor);
    out["standings"] = std::move(table["standings"]);
    out["pairs"] = std::move(table["pairs"]);
    out["reasons"] = std::move(table["reasons"]);
  } else {
    out["standings"] = tournament.at("standings");
    out["pairs"] = tournament.at("pairs");
    out["reasons"] = tournament.at("reasons");
  }
  return out;
}

void print_standings(std::ostream& out, const json& standings) {
  char line[256];
  std::snprintf(line, sizeof line, "%4s  %-24s %6s %6s %6s %6s %7s  %s\n", "rank", "name", "games",
                "wins", "draws", "losses", "points", "rating (95%)");
  out << line;
  for (const json& row : standings.at("standings")) {
    std::snprintf(line, sizeof line, "%4d  %-24s %6d %6d %6d %6d %7.1f  %s ± %.0f\n",
                  row.at("rank").get<int>(), row.at("name").get<std::string>().c_str(),
                  row.at("games").get<int>(), row.at("wins").get<int>(), row.at("draws").get<int>(),
                  row.at("losses").get<int>(), row.at("points").get<double>(),
                  signed_number(row.at("rating").get<double>(), 0).c_str(),
                  row.at("rating_error").get<double>());
    out << line;
  }
  std::string reasons;
  for (const auto& [reason, count] : standings.at("reasons").items()) {
    reasons += (reasons.empty() ? "" : ", ") + (reason == "null" ? "on the board" : reason) + " " +
               std::to_string(count.get<int>());
  }
  out << "games " << standings.at("games_played").get<int>() << " ("
      << (reasons.empty() ? "none yet" : reasons) << ")\n";
}

std::string tournament_summary(const json& t) {
  return t.value("name", "?") + ": " + t.value("game", "?") + " " + t.value("format", "?") + ", " +
         t.value("status", "?") + ", " + std::to_string(t.value("games_played", 0)) + "/" +
         std::to_string(t.value("games_total", 0)) + " games";
}

}  // namespace tabula::cli
