// PDN game files (Portable Draughts Notation 3.0) for English draughts: tag
// pairs, movetext with move numbers, comments `{...}`, variations `(...)`, NAGs
// and results `1-0` (Black, the first mover, wins), `0-1`, `1/2-1/2`, `*`.
//
// The reader keeps the main line: comments, variations, NAGs, `!`/`?` marks and
// `%` escape lines are skipped. Every move is checked against the rules from the
// game's start position (the FEN tag with SetUp, else the standard start), so a
// read game is a legal game.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/result.h"
#include "games/checkers/checkers.h"

namespace tabula::checkers {

struct PdnGame {
  std::vector<std::pair<std::string, std::string>> tags;  // in file order
  std::string start_fen;                                  // empty: the standard start position
  std::vector<Move> moves;                                // the main line, as the game's move codes
  std::string result = "*";                               // 1-0, 0-1, 1/2-1/2 or *

  // The value of tag `name`, or nullptr.
  const std::string* tag(std::string_view name) const;
};

// Every game in `text`. An error names the game (its number and Event), the
// move or tag, and what is wrong.
Result<std::vector<PdnGame>> read_pdn(const Checkers& game, std::string_view text);

// One game in PDN: the seven standard tags first (Event, Site, Date, Round,
// White, Black, Result; "?" when missing), then SetUp/FEN for a non-standard
// start, then the others; movetext with move numbers, wrapped at 80 columns.
std::string write_pdn(const Checkers& game, const PdnGame& pdn);

}  // namespace tabula::checkers
