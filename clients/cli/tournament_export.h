// `tabula tournament export`: the server's export_tournament reply
// (docs/protocol.md) as PDN, CSV or JSON.
//  - pdn (checkers only): one PDN game per tournament game with the standard
//    tags (Event = tournament, Site, Date, Round, Black = seat 0, White,
//    Result), SetUp/FEN for the opening's position, Opening (the ballot), and
//    the reason the game ended in Termination ("normal" when the board decided).
//  - csv: one row per game, a header first, the moves in one field.
//  - json: the reply itself.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace tabula::cli {

// The text for `format` (pdn, csv, json); a UsageError for pdn of another game,
// a RunError for a game whose moves do not replay. `started_at` (the
// tournament's, ISO 8601) dates the PDN games whose own start is not recorded.
std::string export_tournament_text(const nlohmann::json& exported, const std::string& format,
                                   const std::string& started_at = "");

}  // namespace tabula::cli
