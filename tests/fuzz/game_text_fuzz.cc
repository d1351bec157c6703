// Position text and move text of every registered game, as a user or a client
// types them: the first byte picks the game, the first line is a position, the
// other lines are moves played from it. Invariants: a position that parses
// prints to text that parses to the same position; every move that parses is
// legal, and every legal move's text parses back to that move.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "engine/registry.h"
#include "engine/rng.h"
#include "tests/fuzz/fuzz_check.h"

using tabula::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto& games = tabula::registered_games();
  auto made = tabula::make_game(games[data[0] % games.size()].name);
  check(made.ok(), "a registered game cannot be made");
  const tabula::DynGame& game = **made;
  std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  const auto line_end = text.find('\n');
  auto parsed = game.parse_state(text.substr(0, line_end));
  if (!parsed.ok()) return 0;
  auto state = std::move(*parsed);
  const std::string printed = game.to_text(*state);
  auto again = game.parse_state(printed);
  check(again.ok(), "a printed position does not parse");
  check(game.to_text(**again) == printed, "a position does not survive its own text");
  check(game.key(**again) == game.key(*state), "a reparsed position has another key");

  tabula::Rng rng(1);
  std::string_view moves = line_end == std::string_view::npos ? "" : text.substr(line_end + 1);
  for (int plies = 0; plies < 64 && !game.is_terminal(*state); ++plies) {
    const auto legal = game.legal_moves(*state);
    for (const tabula::Move move : legal) {
      auto back = game.parse_move(*state, game.move_to_text(*state, move));
      check(back.ok() && *back == move, "a legal move's text does not parse back to it");
    }
    const auto next = moves.find('\n');
    const std::string_view move_text = moves.substr(0, next);
    auto move = game.parse_move(*state, move_text);
    if (move.ok()) {
      bool is_legal = false;
      for (const tabula::Move m : legal) is_legal = is_legal || m == *move;
      check(is_legal, "parse_move accepted a move that is not legal");
      game.apply(*state, *move, rng);
    } else if (!legal.empty()) {
      game.apply(*state, legal[move_text.size() % legal.size()], rng);
    }
    if (next == std::string_view::npos) break;
    moves.remove_prefix(next + 1);
  }
  return 0;
}
