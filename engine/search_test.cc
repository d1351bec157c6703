// The generic alpha-beta on a game whose solution is known in closed form: the
// subtraction game (take 1, 2 or 3 counters; whoever takes the last one wins).
// A pile of n is lost for the player to move iff n % 4 == 0 (Bouton-style
// analysis, e.g. Berlekamp, Conway & Guy, "Winning Ways", ch. 2), the winner
// takes n % 4, and with a zero evaluation the search must find exactly that.
#include "engine/search.h"

#include <gtest/gtest.h>

#include <string>

namespace tabula {
namespace {

struct Pile {
  int counters = 0;
  int player = 0;
};

class Subtraction {
 public:
  using State = Pile;
  using Moves = MoveList<3>;
  static constexpr std::string_view kName = "subtraction";
  static constexpr int kNumPlayers = 2;
  explicit Subtraction(int start) : start_(start) {}
  int num_distinct_moves() const { return 3; }
  State initial_state() const { return {start_, 0}; }
  int current_player(const State& s) const { return s.player; }
  bool is_terminal(const State& s) const { return s.counters == 0; }
  void legal_moves(const State& s, Moves& out) const {
    out.clear();
    for (int take = 1; take <= 3 && take <= s.counters; ++take) out.push_back(take - 1);
  }
  double apply(State& s, Move move, Rng&) const {
    s.counters -= move + 1;
    s.player ^= 1;
    return s.counters == 0 ? 1.0 : 0.0;
  }
  double result(const State& s, int player) const { return player == s.player ? -1.0 : 1.0; }
  std::string move_to_text(const State&, Move move) const { return std::to_string(move + 1); }
  Result<Move> parse_move(const State&, std::string_view) const { return make_error("unused"); }
  std::string to_text(const State& s) const { return std::to_string(s.counters); }
  Result<State> parse_state(std::string_view) const { return make_error("unused"); }
  std::string render(const State& s) const { return to_text(s); }
  std::uint64_t hash(const State& s) const {
    std::uint64_t seed = static_cast<std::uint64_t>(s.counters * 2 + s.player);
    return splitmix64(seed);
  }
  std::string key(const State& s) const { return to_text(s) + "/" + std::to_string(s.player); }
  Canonical canonical(const State& s) const { return {key(s), hash(s), 0}; }
  Move to_canonical(Move move, int) const { return move; }
  Move from_canonical(Move move, int) const { return move; }
  double evaluate(const State&) const { return 0.0; }

 private:
  int start_;
};
static_assert(HasEvaluation<Subtraction>);

TEST(AlphaBeta, SolvesTheSubtractionGame) {
  using Search = AlphaBeta<Subtraction>;
  for (int n = 1; n <= 30; ++n) {
    const Subtraction game(n);
    Search search(game, 10);
    const SearchResult result = search.search(game.initial_state(), {n, 0.0});
    const int rounds = n / 4;  // full rounds of 4 before the last move
    if (n % 4 != 0) {
      // The mover wins with its move at ply 2 * rounds.
      EXPECT_EQ(result.best, n % 4 - 1) << n;
      EXPECT_DOUBLE_EQ(result.score, Search::kWinScore - 2 * rounds) << n;
    } else {
      // Lost: the opponent's winning move comes at ply 2 * rounds - 1 at the latest.
      EXPECT_DOUBLE_EQ(result.score, -(Search::kWinScore - (2 * rounds - 1))) << n;
    }
  }
}

TEST(AlphaBeta, ShallowSearchSeesOnlyTheEvaluation) {
  const Subtraction game(20);
  AlphaBeta<Subtraction> search(game, 10);
  const SearchResult result = search.search(game.initial_state(), {3, 0.0});
  EXPECT_EQ(result.depth, 3);
  EXPECT_DOUBLE_EQ(result.score, 0.0);  // no end within 3 plies of 20
  EXPECT_EQ(result.best, 0);            // ties go to the first move
}

}  // namespace
}  // namespace tabula
