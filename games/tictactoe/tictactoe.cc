#include "games/tictactoe/tictactoe.h"

#include <cctype>

namespace tabula::tictactoe {

Result<TicTacToe> TicTacToe::create(const GameParams& params) {
  if (!params.empty()) {
    return make_error("tictactoe takes no parameters (got '" + params.begin()->first + "')");
  }
  return TicTacToe{};
}

Result<Move> TicTacToe::parse_move(const State& s, std::string_view text) const {
  const std::string position = to_text(s);
  if (text.size() != 1 || text[0] < '0' || text[0] > '8') {
    return make_error("bad move '" + std::string(text) + "' in " + position +
                      ": a tic-tac-toe move is a cell number 0-8");
  }
  const Move move = text[0] - '0';
  if (is_terminal(s)) {
    return make_error("move '" + std::string(text) + "' in " + position + ": the game is over");
  }
  if (((s.x | s.o) >> move) & 1) {
    return make_error("illegal move '" + std::string(text) + "' in " + position + ": cell " +
                      std::string(text) + " is taken");
  }
  return move;
}

std::string TicTacToe::to_text(const State& s) const {
  std::string text;
  for (int c = 0; c < kNumCells; ++c) {
    if (c > 0 && c % 3 == 0) text += '/';
    text += (s.x >> c) & 1 ? 'X' : (s.o >> c) & 1 ? 'O' : '.';
  }
  return text;
}

Result<State> TicTacToe::parse_state(std::string_view text) const {
  const auto fail = [&](const std::string& why) {
    return make_error("bad tic-tac-toe position '" + std::string(text) + "': " + why);
  };
  State s;
  int cell = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = static_cast<char>(std::toupper(static_cast<unsigned char>(text[i])));
    if (ch == '/') {
      if (cell == 0 || cell % 3 != 0 || (i + 1 < text.size() && text[i + 1] == '/'))
        return fail("'/' must separate rows of three cells");
      continue;
    }
    if (cell == kNumCells) return fail("more than 9 cells");
    if (ch == 'X') {
      s.x |= static_cast<std::uint16_t>(1u << cell);
    } else if (ch == 'O') {
      s.o |= static_cast<std::uint16_t>(1u << cell);
    } else if (ch != '.') {
      return fail(std::string("unexpected character '") + text[i] + "' (use X, O or .)");
    }
    ++cell;
  }
  if (cell != kNumCells) return fail("needs 9 cells, got " + std::to_string(cell));
  const int xs = std::popcount(s.x), os = std::popcount(s.o);
  if (xs != os && xs != os + 1)
    return fail("X moves first, so X has as many pieces as O or one more");
  const bool x_won = detail::has_line(s.x), o_won = detail::has_line(s.o);
  if (x_won && o_won) return fail("both players have three in a row");
  if (x_won && xs != os + 1) return fail("X has won, so O cannot have moved after");
  if (o_won && xs != os) return fail("O has won, so X cannot have moved after");
  return s;
}

std::string TicTacToe::render(const State& s) const {
  std::string out;
  for (int row = 0; row < 3; ++row) {
    out += ' ';
    for (int col = 0; col < 3; ++col) {
      const int c = row * 3 + col;
      out += (s.x >> c) & 1 ? 'X' : (s.o >> c) & 1 ? 'O' : '.';
      out += col < 2 ? " | " : "";
    }
    out += "     ";
    for (int col = 0; col < 3; ++col) out += std::to_string(row * 3 + col) + (col < 2 ? " " : "");
    out += '\n';
    if (row < 2) out += "---+---+---\n";
  }
  return out;
}

}  // namespace tabula::tictactoe
