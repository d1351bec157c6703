// What the `tabula tournament` commands print from the server's tournament
// object (docs/protocol.md, "The tournament object"): the standings in the
// shape issue 12 fixes for `standings --json`, and the same as a table.
#pragma once

#include <optional>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

namespace tabula::cli {

// NAME=RATING for `--anchor`: the entrant whose Bradley-Terry rating is fixed.
struct AnchorSpec {
  std::string name;
  double rating = 0;
};
// A UsageError when `text` is not NAME=RATING.
AnchorSpec parse_anchor(const std::string& text);

// {"tournament","game","format","status","games_played","standings":[...],
//  "pairs":[...],"reasons":{...}} from a tournament object. The server's
// ratings have mean 0; with an anchor the table is recomputed here from the
// schedule's results (engine/standings.h, the function the server uses) with
// the anchor entrant fixed at its rating. A UsageError if it is no entrant.
nlohmann::json standings_json(const nlohmann::json& tournament,
                              const std::optional<AnchorSpec>& anchor = {});

// The standings as a table: one line per entrant, then the reasons.
void print_standings(std::ostream& out, const nlohmann::json& standings);

// One line: name, game, format, status, games played of the total.
std::string tournament_summary(const nlohmann::json& tournament);

}  // namespace tabula::cli
