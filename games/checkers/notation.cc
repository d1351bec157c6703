#include "games/checkers/notation.h"

#include <algorithm>
#include <cctype>

#include "games/checkers/move_code.h"

namespace tabula::checkers {
namespace {

std::string_view trim(std::string_view text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front())))
    text.remove_prefix(1);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back())))
    text.remove_suffix(1);
  return text;
}

// A square number 1-32 at the start of `text`, or 0 if there is none; `used`
// gets the number of characters read.
int read_number(std::string_view text, std::size_t& used) {
  used = 0;
  int value = 0;
  while (used < text.size() && std::isdigit(static_cast<unsigned char>(text[used]))) {
    if (value < 1000) value = value * 10 + (text[used] - '0');
    ++used;
  }
  return value;
}

std::string join_moves(const MoveBuffer& moves, const std::vector<int>& which) {
  std::string text;
  for (int i : which) text += (text.empty() ? "" : ", ") + move_text(moves.moves[i], true);
  return text;
}

}  // namespace

std::vector<int> move_squares(const NativeMove& move) {
  std::vector<int> squares{move.from + 1};
  if (move.jumps == 0) {
    squares.push_back(move.to + 1);
    return squares;
  }
  int square = move.from;
  for (int j = 0; j < move.jumps; ++j) {
    square = kGeometry.jump_land[square][direction_at(move.directions, j)];
    squares.push_back(square + 1);
  }
  return squares;
}

std::string move_text(const NativeMove& move, bool full_path) {
  std::string text = std::to_string(move.from + 1);
  if (move.jumps == 0 || !full_path) {
    text += move.jumps == 0 ? '-' : 'x';
    text += std::to_string(move.to + 1);
    return text;
  }
  const std::vector<int> squares = move_squares(move);
  for (std::size_t i = 1; i < squares.size(); ++i) {
    text += 'x';
    text += std::to_string(squares[i]);
  }
  return text;
}

std::string move_text_in(const Board& board, const NativeMove& move) {
  MoveBuffer moves;
  generate_moves(board, moves);
  int same_ends = 0;
  for (int i = 0; i < moves.size; ++i) {
    same_ends += moves.moves[i].from == move.from && moves.moves[i].to == move.to;
  }
  return move_text(move, same_ends > 1);
}

Result<NativeMove> parse_move_text(const Board& board, std::string_view raw) {
  const std::string_view text = trim(raw);
  const auto fail = [&](const std::string& why) {
    return make_error("bad move '" + std::string(raw) + "' in " + board_to_fen(board) + ": " + why);
  };
  // Squares separated by 'x' or '-'.
  std::vector<int> squares;
  std::string separators;
  std::size_t at = 0;
  while (true) {
    std::size_t used = 0;
    const int square = read_number(text.substr(at), used);
    if (used == 0)
      return fail("expected a square number 1-32 at '" + std::string(text.substr(at)) + "'");
    if (square < 1 || square > kNumSquares)
      return fail("square " + std::string(text.substr(at, used)) + " is not 1-32");
    squares.push_back(square);
    at += used;
    if (at == text.size()) break;
    const char separator = text[at];
    if (separator != 'x' && separator != 'X' && separator != '-') {
      return fail(std::string("unexpected '") + separator + "' (write 11-15, 22x15 or 26x17x10)");
    }
    separators += separator == '-' ? '-' : 'x';
    ++at;
  }
  if (squares.size() < 2) return fail("a move names at least two squares, like 11-15");
  if (separators.find('-') != std::string::npos && squares.size() > 2) {
    return fail("a simple move goes one square, like 11-15; a capture is written 26x17x10");
  }
  const bool capture = separators[0] == 'x';

  MoveBuffer moves;
  generate_moves(board, moves);
  if (moves.size == 0) return fail("the side to move has no legal move");
  std::vector<int> exact, partial;
  for (int i = 0; i < moves.size; ++i) {
    const std::vector<int> path = move_squares(moves.moves[i]);
    if (path == squares) exact.push_back(i);
    if (path.front() != squares.front() || path.back() != squares.back()) continue;
    // The given inner squares must appear in order among the path's inner squares.
    std::size_t k = 1;
    for (std::size_t p = 1; p + 1 < path.size() && k + 1 < squares.size(); ++p)
      k += path[p] == squares[k];
    if (k + 1 == squares.size()) partial.push_back(i);
  }
  const int found = exact.size() == 1 ? exact[0] : partial.size() == 1 ? partial[0] : -1;
  if (found >= 0) {
    const NativeMove& move = moves.moves[found];
    if (capture != (move.jumps > 0)) {
      return fail(move_text(move, false) + (capture ? " is not a capture" : " is a capture") +
                  ": write " + move_text_in(board, move));
    }
    return move;
  }
  if (partial.size() > 1) {
    return fail("ambiguous: it could be " + join_moves(moves, partial) + "; give the full path");
  }
  std::vector<int> all(moves.size);
  for (int i = 0; i < moves.size; ++i) all[i] = i;
  const bool captures = moves.moves[0].jumps > 0;
  return fail(std::string(captures ? "illegal (a capture is mandatory); " : "illegal; ") +
              "legal moves: " + join_moves(moves, all));
}

std::string board_to_fen(const Board& board) {
  std::string text = board.side == kBlack ? "B" : "W";
  for (int colour : {kWhite, kBlack}) {
    text += colour == kWhite ? ":W" : ":B";
    const Mask pieces = colour == kWhite ? board.white : board.black;
    bool first = true;
    for (Mask m = pieces; m; m &= m - 1) {
      const int i = std::countr_zero(m);
      if (!first) text += ',';
      first = false;
      if (board.kings & bit(i)) text += 'K';
      text += std::to_string(i + 1);
    }
  }
  return text;
}

Result<Board> parse_fen(std::string_view raw) {
  std::string_view text = trim(raw);
  if (!text.empty() && text.back() == '.') text.remove_suffix(1);  // some writers end with '.'
  const auto fail = [&](const std::string& why) {
    return make_error("bad FEN '" + std::string(raw) + "': " + why);
  };
  if (text.empty()) return fail("empty (expected e.g. B:W21-32:B1-12)");
  std::vector<std::string_view> fields;
  for (std::size_t start = 0;;) {
    const std::size_t colon = text.find(':', start);
    fields.push_back(
        trim(text.substr(start, colon == std::string_view::npos ? colon : colon - start)));
    if (colon == std::string_view::npos) break;
    start = colon + 1;
  }
  Board board;
  const char side = static_cast<char>(
      std::toupper(static_cast<unsigned char>(fields[0].empty() ? '?' : fields[0][0])));
  if (fields[0].size() != 1 || (side != 'B' && side != 'W')) {
    return fail("the side to move must be B or W, got '" + std::string(fields[0]) + "'");
  }
  board.side = side == 'B' ? kBlack : kWhite;
  if (fields.size() < 2 || fields.size() > 3) {
    return fail("expected the side to move and up to two colour groups separated by ':'");
  }
  bool seen[2] = {false, false};
  for (std::size_t f = 1; f < fields.size(); ++f) {
    std::string_view group = fields[f];
    const char letter =
        group.empty() ? '?' : static_cast<char>(std::toupper(static_cast<unsigned char>(group[0])));
    if (letter != 'W' && letter != 'B') {
      return fail("colour group '" + std::string(group) + "' must start with W or B");
    }
    const int colour = letter == 'B' ? kBlack : kWhite;
    const std::string name = colour == kBlack ? "Black" : "White";
    if (seen[colour]) return fail(name + "'s squares are given twice");
    seen[colour] = true;
    group.remove_prefix(1);
    Mask& pieces = colour == kBlack ? board.black : board.white;
    for (std::size_t start = 0; !trim(group).empty();) {
      const std::size_t comma = group.find(',', start);
      std::string_view item =
          trim(group.substr(start, comma == std::string_view::npos ? comma : comma - start));
      const std::string item_text(item);
      bool king = false;
      if (!item.empty() && (item[0] == 'K' || item[0] == 'k')) {
        king = true;
        item.remove_prefix(1);
      }
      std::size_t used = 0;
      const int first = read_number(item, used);
      int last = first;
      if (used == 0) return fail("'" + item_text + "' is not a square number (1-32)");
      if (used < item.size()) {
        std::size_t used_last = 0;
        if (item[used] != '-') return fail("'" + item_text + "' is not a square number (1-32)");
        last = read_number(item.substr(used + 1), used_last);
        if (used_last == 0 || used + 1 + used_last != item.size()) {
          return fail("'" + item_text + "' is not a square or a range like 21-32");
        }
        if (last < first) return fail("range '" + item_text + "' runs backwards");
      }
      for (int square = first; square <= last; ++square) {
        if (square < 1 || square > kNumSquares)
          return fail("square " + std::to_string(square) + " is not 1-32");
        const Mask b = bit(square - 1);
        if ((board.black | board.white) & b)
          return fail("square " + std::to_string(square) + " is given twice");
        if (!king && (b & crown_row(colour))) {
          return fail(name + " man on " + std::to_string(square) +
                      " is on the row where it would have been crowned (write K" +
                      std::to_string(square) + ")");
        }
        pieces |= b;
        if (king) board.kings |= b;
      }
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (std::popcount(pieces) > 12) {
      return fail(name + " has " + std::to_string(std::popcount(pieces)) + " pieces (at most 12)");
    }
  }
  return board;
}

}  // namespace tabula::checkers
