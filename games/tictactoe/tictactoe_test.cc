// Tic-tac-toe checked against exhaustive enumeration (OEIS A008907, A061526;
// OpenSpiel's kNumberStates) and the known solution of the game.
#include "games/tictactoe/tictactoe.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <unordered_set>

#include "engine/solver.h"

namespace tabula::tictactoe {
namespace {

struct Census {
  std::unordered_set<std::string> keys;
  std::unordered_set<std::uint64_t> hashes;
  std::unordered_set<std::string> canonical_keys;
  int terminal = 0;
  std::int64_t games = 0, x_wins = 0, o_wins = 0, draws = 0;
};

void enumerate(const TicTacToe& game, const State& s, Census& census) {
  if (census.keys.insert(game.key(s)).second) {
    census.hashes.insert(game.hash(s));
    census.canonical_keys.insert(game.canonical(s).bytes);
    if (game.is_terminal(s)) ++census.terminal;
  }
  if (game.is_terminal(s)) {
    ++census.games;
    const double x = game.result(s, 0);
    (x > 0 ? census.x_wins : x < 0 ? census.o_wins : census.draws)++;
    return;
  }
  TicTacToe::Moves moves;
  game.legal_moves(s, moves);
  Rng rng;
  for (Move m : moves) {
    State next = s;
    game.apply(next, m, rng);
    enumerate(game, next, census);
  }
}

TEST(TicTacToe, ExhaustiveEnumerationMatchesPublishedCounts) {
  TicTacToe game;
  Census census;
  enumerate(game, game.initial_state(), census);
  EXPECT_EQ(census.keys.size(), 5478u);
  EXPECT_EQ(census.hashes.size(), 5478u);
  EXPECT_EQ(census.canonical_keys.size(), 765u);
  EXPECT_EQ(census.terminal, 958);
  EXPECT_EQ(static_cast<int>(census.keys.size()) - census.terminal, 4520);
  EXPECT_EQ(census.games, 255168);
  EXPECT_EQ(census.x_wins, 131184);
  EXPECT_EQ(census.o_wins, 77904);
  EXPECT_EQ(census.draws, 46080);
}

//  X | O | .
//  . | X | .      every image under the 8 symmetries folds to one key, and the
//  . | . | O      transform maps each move onto the same canonical move
TEST(TicTacToe, SymmetricImagesShareCanonicalKeyAndMoves) {
  TicTacToe game;
  auto s = game.parse_state("XO./.X./..O");
  ASSERT_TRUE(s.ok()) << s.error();
  const Canonical base = game.canonical(*s);
  std::set<std::string> images;
  for (int t = 0; t < kNumSymmetries; ++t) {
    const State image = TicTacToe::image(*s, t);
    images.insert(game.key(image));
    const Canonical c = game.canonical(image);
    EXPECT_EQ(c.bytes, base.bytes);
    EXPECT_EQ(c.hash, base.hash);
    for (Move m = 0; m < kNumCells; ++m) {
      // Cell m of s is cell kSymmetry[t][m] of the image; both land on one canonical cell.
      EXPECT_EQ(game.to_canonical(detail::kSymmetry[t][m], c.transform),
                game.to_canonical(m, base.transform));
      EXPECT_EQ(game.from_canonical(game.to_canonical(m, c.transform), c.transform), m);
    }
  }
  EXPECT_EQ(images.size(), 8u);  // this position has no symmetry of its own
}

TEST(TicTacToe, TextRoundTripsAndNotation) {
  TicTacToe game;
  State s;
  Rng rng;
  for (Move m : {4, 0, 8}) game.apply(s, m, rng);
  EXPECT_EQ(game.to_text(s), "O../.X./..X");
  auto back = game.parse_state("o../.x./..x");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, s);
  EXPECT_EQ(*game.parse_state("O...X...X"), s);
  EXPECT_EQ(game.current_player(s), 1);
  for (Move m = 0; m < kNumCells; ++m) {
    auto parsed = game.parse_move(s, game.move_to_text(s, m));
    if (m == 0 || m == 4 || m == 8) {
      EXPECT_FALSE(parsed.ok());
    } else {
      ASSERT_TRUE(parsed.ok()) << parsed.error();
      EXPECT_EQ(*parsed, m);
    }
  }
}

TEST(TicTacToe, BadInputGetsClearErrors) {
  TicTacToe game;
  State s;
  EXPECT_NE(game.parse_move(s, "9").error().find("cell number 0-8"), std::string::npos);
  EXPECT_NE(game.parse_move(s, "").error().find("bad move"), std::string::npos);
  EXPECT_NE(game.parse_move(s, "44").error().find("bad move"), std::string::npos);
  EXPECT_NE(game.parse_state("XXX/O../...").error().find("bad tic-tac-toe position"),
            std::string::npos);
  EXPECT_FALSE(game.parse_state("XX./.../...").ok());    // X moved twice
  EXPECT_FALSE(game.parse_state("XXX/OOO/...").ok());    // both won
  EXPECT_FALSE(game.parse_state("XXX/OO./O..").ok());    // O moved after X won
  EXPECT_FALSE(game.parse_state("X../...").ok());        // too short
  EXPECT_FALSE(game.parse_state("X../.../..../").ok());  // too long
  EXPECT_FALSE(game.parse_state("Z../.../...").ok());
  EXPECT_FALSE(TicTacToe::create({{"size", "4"}}).ok());
}

TEST(Solver, TicTacToeIsADrawAndSolvesEveryPosition) {
  TicTacToe game;
  Solver<TicTacToe> solver(game);
  auto value = solver.value(game.initial_state());
  ASSERT_TRUE(value.ok()) << value.error();
  EXPECT_EQ(*value, 0.0);
  EXPECT_EQ(solver.positions(), 5478);
  // Every opening move draws with perfect play.
  EXPECT_EQ(solver.optimal_moves(game.initial_state())->size(), 9u);
}

//  . | . | .
//  . | X | .      after X takes the centre, only a corner holds the draw for O;
//  . | . | .      an edge loses (the classic trap)
TEST(Solver, CentreOpeningOnlyCornersDraw) {
  TicTacToe game;
  Solver<TicTacToe> solver(game);
  auto s = *game.parse_state(".../.X./...");
  EXPECT_EQ(*solver.optimal_moves(s), (std::vector<Move>{0, 2, 6, 8}));
  EXPECT_EQ(*solver.move_value(s, 1), -1.0);
  EXPECT_EQ(*solver.move_value(s, 0), 0.0);
}

//  X | X | .
//  O | O | .      X to move wins at once on 2; O threatens 5, so anything else loses
//  . | . | .
TEST(Solver, FindsTheWinningMoveAndTheLosses) {
  TicTacToe game;
  Solver<TicTacToe> solver(game);
  auto s = *game.parse_state("XX./OO./...");
  EXPECT_EQ(*solver.value(s), 1.0);
  EXPECT_EQ(*solver.optimal_moves(s), std::vector<Move>{2});
  EXPECT_EQ(*solver.move_value(s, 6), -1.0);
}

}  // namespace
}  // namespace tabula::tictactoe
