// Rules of English draughts on hand-drawn positions (diagrams seen from White's
// side, square numbers on the right; b/w men, B/W kings), the draw rules, the
// symmetry fold, and the Game interface against the native generator.
#include "games/checkers/checkers.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>

#include "engine/solver.h"

namespace tabula::checkers {
namespace {

using testing::HasSubstr;

State position(const Checkers& game, const std::string& text) {
  auto s = game.parse_state(text);
  EXPECT_TRUE(s.ok()) << s.error();
  return s.ok() ? *s : State{};
}

std::set<std::string> move_texts(const Checkers& game, const State& s) {
  Checkers::Moves moves;
  game.legal_moves(s, moves);
  std::set<std::string> texts;
  for (Move m : moves) texts.insert(game.move_to_text(s, m));
  EXPECT_EQ(static_cast<int>(texts.size()), moves.size()) << "two moves print alike";
  return texts;
}

// Plays `text`, which must be legal; returns the mover's reward.
double play(const Checkers& game, State& s, const std::string& text) {
  auto move = game.parse_move(s, text);
  EXPECT_TRUE(move.ok()) << move.error();
  if (!move.ok()) return -99;
  Rng rng;
  return game.apply(s, *move, rng);
}

//   8   b   .   .   .        1     2     3     4
//   7 .   .   .   .       5     6     7     8
//   6   .   .   .   .        9    10    11    12
//   5 .   b   .   .      13    14    15    16
//   4   .   w   .   .       17    18    19    20
//   3 .   .   .   .      21    22    23    24
//   2   .   .   .   .       25    26    27    28
//   1 .   .   .   w      29    30    31    32
//     a b c d e f g h
TEST(CheckersRules, CaptureIsMandatory) {
  Checkers game;
  State s = position(game, "B:W18,32:B1,14");
  EXPECT_EQ(move_texts(game, s), (std::set<std::string>{"14x23"}));
  auto quiet = game.parse_move(s, "1-5");
  ASSERT_FALSE(quiet.ok());
  EXPECT_THAT(quiet.error(), HasSubstr("'1-5'"));
  EXPECT_THAT(quiet.error(), HasSubstr("B:W18,32:B1,14"));
  EXPECT_THAT(quiet.error(), HasSubstr("capture is mandatory"));
  play(game, s, "14x23");
  EXPECT_EQ(game.to_text(s), "W:W32:B1,23");
}

//   8   .   .   .   .        1     2     3     4
//   7 .   b   .   .       5     6     7     8
//   6   .   w   .   .        9    10    11    12
//   5 .   .   .   .      13    14    15    16
//   4   .   w   w   .       17    18    19    20
//   3 .   .   .   .      21    22    23    24
//   2   .   .   .   .       25    26    27    28
//   1 .   .   .   w      29    30    31    32
//     a b c d e f g h
TEST(CheckersRules, MultiJumpWithTwoBranchesMustBeFinished) {
  Checkers game;
  State s = position(game, "B:W10,18,19,32:B6");
  // 6x15 then on over 18 or over 19: the short forms are unambiguous.
  EXPECT_EQ(move_texts(game, s), (std::set<std::string>{"6x22", "6x24"}));
  auto full = game.parse_move(s, "6x15x22");
  auto short_form = game.parse_move(s, "6x22");
  ASSERT_TRUE(full.ok() && short_form.ok());
  EXPECT_EQ(*full, *short_form);
  EXPECT_FALSE(game.parse_move(s, "6x15").ok()) << "the jump must be continued";
  play(game, s, "6x15x24");
  EXPECT_EQ(game.to_text(s), "W:W18,32:B24");
}

//   8   .   .   .   .        1     2     3     4
//   7 .   .   .   .       5     6     7     8
//   6   .   .   .   .        9    10    11    12
//   5 .   .   .   .      13    14    15    16
//   4   .   .   .   .       17    18    19    20
//   3 .   b   .   .      21    22    23    24
//   2   .   w   w   .       25    26    27    28
//   1 .   .   .   .      29    30    31    32
//     a b c d e f g h
TEST(CheckersRules, CrowningEndsTheJump) {
  Checkers game;
  State man = position(game, "B:W26,27:B22");
  EXPECT_EQ(move_texts(game, man), (std::set<std::string>{"22x31"}));
  play(game, man, "22x31");
  EXPECT_EQ(game.to_text(man), "W:W27:BK31");
  // A king on the same square goes on over 27.
  State king = position(game, "B:W26,27:BK22");
  EXPECT_EQ(move_texts(game, king), (std::set<std::string>{"22x24"}));
  play(game, king, "22x31x24");
  EXPECT_EQ(game.to_text(king), "W:W:BK24");
  EXPECT_TRUE(game.is_terminal(king));
}

//   8   .   .   .   .        1     2     3     4
//   7 .   .   .   .       5     6     7     8
//   6   .   w   .   .        9    10    11    12
//   5 .   .   B   .      13    14    15    16
//   4   .   w   w   .       17    18    19    20
//   3 .   .   .   .      21    22    23    24
//   2   .   w   w   .       25    26    27    28
//   1 .   .   .   .      29    30    31    32
//     a b c d e f g h
TEST(CheckersRules, KingLoopsBackOverItsStartSquare) {
  Checkers game;
  State s = position(game, "B:W10,18,19,26,27:BK15");
  // Round 18-26-27-19 either way, back through 15 (empty once the king left),
  // then over 10; or over 10 alone. The loops share captures and end square, so
  // they print in full; "15x6" is the single jump.
  EXPECT_EQ(move_texts(game, s),
            (std::set<std::string>{"15x6", "15x22x31x24x15x6", "15x24x31x22x15x6"}));
  auto ambiguous = game.parse_move(s, "15x31x6");
  ASSERT_FALSE(ambiguous.ok());
  EXPECT_THAT(ambiguous.error(), HasSubstr("ambiguous"));
  EXPECT_THAT(ambiguous.error(), HasSubstr("15x22x31x24x15x6"));
  EXPECT_EQ(game.move_to_text(s, *game.parse_move(s, "15x22x31x6")), "15x22x31x24x15x6");
  EXPECT_DOUBLE_EQ(play(game, s, "15x24x31x22x15x6"), 1.0) << "White is left without a move";
  EXPECT_EQ(game.to_text(s), "W:W:BK6");
  EXPECT_DOUBLE_EQ(game.result(s, 0), 1.0);
}

//   8   .   .   .   .        1     2     3     4
//   7 .   B   .   .       5     6     7     8
//   6   .   w   .   .        9    10    11    12
//   5 .   .   .   .      13    14    15    16
//   4   .   w   w   .       17    18    19    20
//   3 .   .   .   .      21    22    23    24
//   2   .   w   w   .       25    26    27    28
//   1 .   .   .   .      29    30    31    32
//     a b c d e f g h
TEST(CheckersRules, TwoPathsWithTheSameCapturesAreTwoMoves) {
  Checkers game;
  const State s = position(game, "B:W10,18,19,26,27:BK6");
  EXPECT_EQ(move_texts(game, s), (std::set<std::string>{"6x15x22x31x24x15", "6x15x24x31x22x15"}));
  auto ambiguous = game.parse_move(s, "6x15");
  ASSERT_FALSE(ambiguous.ok());
  EXPECT_THAT(ambiguous.error(), HasSubstr("ambiguous"));
  State a = s, b = s;
  play(game, a, "6x15x22x31x24x15");
  play(game, b, "6x15x24x31x22x15");
  EXPECT_EQ(game.key(a), game.key(b));
  EXPECT_EQ(game.to_text(a), "W:W:BK15");
}

//   8   B   .   .   .        1     2     3     4
//   7 .   .   .   .       5     6     7     8
//   6   .   .   .   b        9    10    11    12
//   5 .   .   .   .      13    14    15    16
//   4   .   .   .   .       17    18    19    20
//   3 .   .   .   .      21    22    23    24
//   2   .   .   .   .       25    26    27    28
//   1 .   .   .   W      29    30    31    32
//     a b c d e f g h
TEST(CheckersRules, FortyMoveRuleDrawsAfter80ReversiblePlies) {
  const Checkers game = *Checkers::create({{"repetition", "0"}});
  const char* shuffle[4] = {"1-5", "32-28", "5-1", "28-32"};
  State s = position(game, "B:WK32:BK1,12");
  for (int ply = 0; ply < 79; ++ply) {
    EXPECT_DOUBLE_EQ(play(game, s, shuffle[ply % 4]), 0.0);
    ASSERT_FALSE(game.is_terminal(s)) << "ply " << ply + 1;
  }
  EXPECT_EQ(game.to_text(s), "W:WK28:BK1,12;79");
  const State before_last = s;
  EXPECT_EQ(game.end_reason(before_last), "");
  EXPECT_DOUBLE_EQ(play(game, s, "28-32"), 0.0);
  EXPECT_TRUE(game.is_terminal(s));
  EXPECT_DOUBLE_EQ(game.result(s, 0), 0.0);
  EXPECT_DOUBLE_EQ(game.result(s, 1), 0.0);
  EXPECT_EQ(game.end_reason(s), "forty_move");
  // The text keeps the count: the state comes back with the same key.
  EXPECT_EQ(game.key(position(game, game.to_text(before_last))), game.key(before_last));

  // A man move restarts the count.
  State reset = position(game, "B:WK32:BK1,12");
  for (int ply = 0; ply < 78; ++ply) play(game, reset, shuffle[ply % 4]);
  play(game, reset, "12-16");
  EXPECT_EQ(game.to_text(reset), "W:WK28:BK5,16");
  const char* back[4] = {"28-32", "5-1", "32-28", "1-5"};
  for (int ply = 0; ply < 79; ++ply) play(game, reset, back[ply % 4]);
  EXPECT_FALSE(game.is_terminal(reset));

  // Switched off, the shuffle goes on.
  const Checkers no_draws = *Checkers::create({{"repetition", "0"}, {"forty_move", "0"}});
  State endless = position(no_draws, "B:WK32:BK1,12");
  for (int ply = 0; ply < 200; ++ply) play(no_draws, endless, shuffle[ply % 4]);
  EXPECT_FALSE(no_draws.is_terminal(endless));
}

//   8   B   .   .   .        1     2     3     4
//   7 .   .   .   .       5     6     7     8
//   6   .   .   .   .        9    10    11    12
//   5 .   .   .   .      13    14    15    16
//   4   .   .   .   .       17    18    19    20
//   3 .   .   .   .      21    22    23    24
//   2   .   .   .   .       25    26    27    28
//   1 .   .   .   W      29    30    31    32
//     a b c d e f g h
TEST(CheckersRules, ThreefoldRepetitionDraws) {
  Checkers game;
  const char* shuffle[4] = {"1-5", "32-28", "5-1", "28-32"};
  const State start = position(game, "B:WK32:BK1");
  State s = start;
  for (int ply = 0; ply < 7; ++ply) {
    play(game, s, shuffle[ply % 4]);
    ASSERT_FALSE(game.is_terminal(s)) << "ply " << ply + 1;
    if (ply == 3) {
      // The start position again (second time), but with a different future.
      EXPECT_EQ(game.to_text(s).substr(0, 10), "B:WK32:BK1");
      EXPECT_NE(game.key(s), game.key(start));
      EXPECT_NE(game.hash(s), game.hash(start));
    }
  }
  EXPECT_EQ(game.to_text(s), "W:WK28:BK1;7 1-5 32-28 5-1 28-32 1-5 32-28 5-1");
  // The text round trip keeps the history, so the reparsed game draws too.
  State reparsed = position(game, game.to_text(s));
  EXPECT_EQ(game.key(reparsed), game.key(s));
  play(game, s, "28-32");  // third time
  EXPECT_TRUE(game.is_terminal(s));
  EXPECT_DOUBLE_EQ(game.result(s, 0), 0.0);
  EXPECT_EQ(game.end_reason(s), "repetition");
  play(game, reparsed, "28-32");
  EXPECT_TRUE(game.is_terminal(reparsed));

  const Checkers no_repetition = *Checkers::create({{"repetition", "0"}});
  State again = position(no_repetition, "B:WK32:BK1");
  for (int ply = 0; ply < 12; ++ply) play(no_repetition, again, shuffle[ply % 4]);
  EXPECT_FALSE(no_repetition.is_terminal(again));
}

//   8   .   .   .   b        1     2     3     4
//   7 .   .   .   w       5     6     7     8
//   6   .   .   w   .        9    10    11    12
//   5 .   .   .   .      13    14    15    16
//   4   .   .   .   .       17    18    19    20
//   3 .   .   .   .      21    22    23    24
//   2   .   .   .   .       25    26    27    28
//   1 .   .   .   .      29    30    31    32
//     a b c d e f g h
TEST(CheckersRules, NoLegalMoveLoses) {
  Checkers game;
  const State blocked = position(game, "B:W8,11:B4");
  EXPECT_TRUE(game.is_terminal(blocked));
  EXPECT_TRUE(move_texts(game, blocked).empty());
  EXPECT_DOUBLE_EQ(game.result(blocked, 0), -1.0);
  EXPECT_DOUBLE_EQ(game.result(blocked, 1), 1.0);
}

//   8   .   .   .   b        1     2     3     4
//   7 .   .   .   w       5     6     7     8
//   6   .   .   .   .        9    10    11    12
//   5 .   .   w   .      13    14    15    16
//   4   .   .   .   .       17    18    19    20
//   3 .   .   .   .      21    22    23    24
//   2   .   .   .   .       25    26    27    28
//   1 .   .   .   .      29    30    31    32
//     a b c d e f g h
TEST(CheckersRules, TheBlockingMoveWins) {
  Checkers game;
  State s = position(game, "W:W8,15:B4");
  EXPECT_FALSE(game.is_terminal(s));
  EXPECT_DOUBLE_EQ(play(game, s, "15-11"), 1.0);
  EXPECT_TRUE(game.is_terminal(s));
  EXPECT_DOUBLE_EQ(game.result(s, 1), 1.0);
}

TEST(CheckersRules, ParametersAreChecked) {
  EXPECT_TRUE(Checkers::create({{"forty_move", "0"}}).ok());
  auto unknown = Checkers::create({{"flying_kings", "1"}});
  ASSERT_FALSE(unknown.ok());
  EXPECT_THAT(unknown.error(), HasSubstr("flying_kings"));
  auto bad = Checkers::create({{"repetition", "maybe"}});
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.error(), HasSubstr("maybe"));
}

TEST(CheckersEndgameStart, EpisodesStartUniformlyOnTheSignaturesPositions) {
  // One king against one: 992 placements with Black to move and as many with
  // White, the non-terminal ones drawn uniformly (the draw rules are off).
  const Checkers game = *Checkers::create({{"start", "endgame:1K1K"}});
  EXPECT_FALSE(game.rules().forty_move);
  EXPECT_FALSE(game.rules().repetition);
  EXPECT_EQ(game.default_max_steps(), 100);
  EXPECT_EQ(game.endgame_start(), (std::vector<Signature>{{0, 1, 0, 1}}));
  const SignatureIndex index({0, 1, 0, 1});
  std::map<std::string, int> seen;
  Rng rng(5);
  constexpr int kSamples = 400'000;
  for (int n = 0; n < kSamples; ++n) {
    const State s = game.sample_initial_state(rng);
    ASSERT_FALSE(game.is_terminal(s));
    ASSERT_EQ(signature_of(s.board), (Signature{0, 1, 0, 1}));
    ++seen[game.to_text(s)];
  }
  int possible = 0;
  for (std::uint64_t i = 0; i < index.size(); ++i)
    for (const Board& b : {index.board(i), flip(index.board(i))}) possible += has_moves(b);
  ASSERT_EQ(static_cast<int>(seen.size()), possible);
  // Each about kSamples / possible times (~203): within 5 standard deviations.
  const double mean = static_cast<double>(kSamples) / possible, spread = 5 * std::sqrt(mean);
  for (const auto& [text, count] : seen) {
    EXPECT_NEAR(count, mean, spread) << text;
  }
  // Without the parameter the start is the standard one and no random number is drawn.
  const Checkers standard;
  Rng a(1), b(1);
  EXPECT_EQ(standard.sample_initial_state(a), standard.initial_state());
  EXPECT_EQ(a.next(), b.next());
}

TEST(CheckersEndgameStart, BadStartsAreErrors) {
  const auto error = [](const GameParams& params) {
    auto game = Checkers::create(params);
    return game.ok() ? std::string("ok") : game.error();
  };
  EXPECT_THAT(error({{"start", "standard"}}), ::testing::HasSubstr("use endgame:SIGNATURES"));
  EXPECT_THAT(error({{"start", "endgame:2X1K"}}), ::testing::HasSubstr("'2X1K'"));
  EXPECT_THAT(error({{"start", "endgame:3K0"}}), ::testing::HasSubstr("pieces on both sides"));
  EXPECT_THAT(error({{"start", "endgame:2K1K"}, {"forty_move", "1"}}),
              ::testing::HasSubstr("leave forty_move and repetition off"));
  EXPECT_EQ(error({{"start", "endgame:2K1K"}, {"forty_move", "0"}}), "ok");
  EXPECT_THAT(error({{"max_steps", "0"}}), ::testing::HasSubstr("max_steps='0'"));
  EXPECT_EQ(
      Checkers::create({{"start", "endgame:pieces<=3"}, {"max_steps", "30"}})->default_max_steps(),
      30);
}

// The position after 11-15 (White to move) is, colours flipped and the board
// turned, Black to move with White's men on 33 - s for Black's old squares.
TEST(CheckersSymmetry, ColourFlipFoldsWhiteToMoveOntoBlackToMove) {
  Checkers game;
  State s = game.initial_state();
  play(game, s, "11-15");
  const State image =
      position(game, "B:W18,21,23,24,25,26,27,28,29,30,31,32:B1,2,3,4,5,6,7,8,9,10,11,12");
  const Canonical c = game.canonical(s);
  EXPECT_EQ(c.transform, 1);
  EXPECT_EQ(c.bytes, game.key(image));
  EXPECT_EQ(c.hash, game.hash(image));
  EXPECT_EQ(game.canonical(image).transform, 0);
  // White's 22-18 is Black's 11-15 in the canonical frame (33 - s).
  Checkers::Moves theirs, mine;
  game.legal_moves(s, theirs);
  game.legal_moves(image, mine);
  std::set<Move> mapped, direct(mine.begin(), mine.end());
  for (Move m : theirs) mapped.insert(game.to_canonical(m, c.transform));
  EXPECT_EQ(mapped, direct);
  EXPECT_EQ(game.to_canonical(*game.parse_move(s, "22-18"), 1), *game.parse_move(image, "11-15"));
}

// The Game interface (codes, apply, legal_moves) against the native perft,
// with the draw rules off so both count the same tree.
std::uint64_t interface_perft(const Checkers& game, const State& s, int depth) {
  if (depth == 0) return 1;
  Checkers::Moves moves;
  game.legal_moves(s, moves);
  std::uint64_t leaves = 0;
  Rng rng;
  for (Move m : moves) {
    State next = s;
    game.apply(next, m, rng);
    leaves += interface_perft(game, next, depth - 1);
  }
  return leaves;
}

TEST(CheckersInterface, MoveCodesReproduceTheNativeTree) {
  const Checkers game = *Checkers::create({{"repetition", "0"}, {"forty_move", "0"}});
  for (const char* fen :
       {"B:W21-32:B1-12", "B:W10,18,19,26,27:BK15", "W:WK10,K19,23,K27:BK14,K22,6"}) {
    const State s = position(game, fen);
    for (int depth = 1; depth <= 5; ++depth) {
      EXPECT_EQ(interface_perft(game, s, depth), game.perft(s, depth, true)) << fen << " " << depth;
    }
  }
}

// The solver would need every one of checkers' ~5 x 10^20 positions: it says so
// before starting (state_space_size), whatever the position asked about.
TEST(Checkers, TheSolverRefusesCheckersBeforeStarting) {
  const Checkers game;
  Solver<Checkers> solver(game);
  const auto value = solver.value(game.initial_state());
  ASSERT_FALSE(value.ok());
  EXPECT_EQ(value.error(),
            "about 5.0e+20 positions, too many to enumerate (the solver's limit is 20,000,000)");
  EXPECT_EQ(solver.positions(), 0);
  Checkers::Moves moves;
  game.legal_moves(game.initial_state(), moves);
  EXPECT_FALSE(solver.move_value(game.initial_state(), moves[0]).ok());
  EXPECT_EQ(solver.positions(), 0);
}

}  // namespace
}  // namespace tabula::checkers
