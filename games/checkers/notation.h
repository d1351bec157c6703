// PDN notation of English draughts (PDN 3.0, GameType 21): squares 1-32, moves
// `11-15`, captures `22x15`, multi-jumps `26x17x10` or their short form `26x10`,
// and positions in PDN FEN `B:W21,22,...,32:B1,2,...,12` (side to move, then each
// colour's squares, `K` before a king; ranges like `W21-32` on input).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/result.h"
#include "games/checkers/board.h"
#include "games/checkers/movegen.h"

namespace tabula::checkers {

// The squares (1-32) a move visits: its start, then every landing square.
std::vector<int> move_squares(const NativeMove& move);

// The move in PDN: the full path if `full_path`, else start and end only.
std::string move_text(const NativeMove& move, bool full_path);

// The move as printed in `board`: the short form unless another legal move has
// the same start and end squares, then the full path.
std::string move_text_in(const Board& board, const NativeMove& move);

// The legal move `text` names in `board`: an exact path, the short form, or a
// path with some landing squares left out, as long as it names one legal move.
// `x` and `-` are both accepted as separators. Errors name the move, the
// position and what is wrong.
Result<NativeMove> parse_move_text(const Board& board, std::string_view text);

// PDN FEN of the board, White's squares first, no ranges.
std::string board_to_fen(const Board& board);

// The board of a PDN FEN. Errors name the FEN and what is wrong: a bad square
// number, a square given twice, a man on the row where it would have been
// crowned, more than 12 pieces of one colour.
Result<Board> parse_fen(std::string_view text);

}  // namespace tabula::checkers
