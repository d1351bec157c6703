// The opening book (engine/opening_book.h): its bytes give back the same book,
// damaged bytes are refused, and a book built on the subtraction game (solved
// in closed form: take n % 4) holds the winning move wherever there is one.
#include "engine/opening_book.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "engine/agent.h"
#include "engine/registry.h"

namespace tabula {
namespace {

TEST(OpeningBook, SerializesAndProbes) {
  OpeningBook book;
  book.add({42, 7, 0.25f, 12});
  book.add({7, 3, -0.5f, 9});
  book.add({42, 5, 0.5f, 14});  // replaces
  ASSERT_EQ(book.size(), 2u);
  auto back = OpeningBook::deserialize(book.serialize());
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->entries(), book.entries());
  EXPECT_EQ(back->probe(42)->move, 5);
  EXPECT_EQ(back->probe(7)->depth, 9);
  EXPECT_FALSE(back->probe(8).has_value());
}

TEST(OpeningBook, RefusesDamagedBytes) {
  OpeningBook book;
  book.add({1, 2, 0.0f, 3});
  const std::string bytes = book.serialize();
  EXPECT_FALSE(OpeningBook::deserialize("TBNT1....").ok());
  EXPECT_FALSE(OpeningBook::deserialize(bytes.substr(0, bytes.size() - 1)).ok());
}

TEST(OpeningBook, BuiltOnASolvedGameItHoldsOnlyOptimalMoves) {
  // Tic-tac-toe, each position's move from the perfect player (one per
  // worker): the book must keep every move under its own position, which the
  // walk below checks against the solver's optimal moves there.
  auto game = make_game("tictactoe");
  ASSERT_TRUE(game.ok()) << game.error();
  auto solver = (*game)->make_solver();
  ASSERT_TRUE(solver.ok()) << solver.error();
  std::vector<std::unique_ptr<Agent>> agents;
  for (int i = 0; i < 2; ++i) agents.push_back(make_agent(**game, "minimax").value());
  const BookSearch search = [&](const DynState& state, int worker) {
    Rng rng(static_cast<std::uint64_t>(worker));
    SearchResult result;
    result.best = agents[worker]->choose_move(state, rng);
    result.depth = 9;
    return result;
  };
  BookBuildOptions options;
  options.searches = 200;
  options.max_plies = 6;
  options.threads = 2;
  std::vector<std::unique_ptr<DynState>> roots;
  roots.push_back((*game)->initial_state());
  int searched = 0;
  const OpeningBook book =
      build_opening_book(**game, roots, options, search, [&](int n) { searched = n; });
  EXPECT_EQ(searched, 200);
  EXPECT_EQ(book.size(), 200u);

  // Walk the book's positions (every one reachable from the start) and check each move.
  std::vector<std::unique_ptr<DynState>> frontier;
  frontier.push_back((*game)->initial_state());
  int checked = 0;
  Rng rng(0);
  for (int ply = 0; ply <= options.max_plies && !frontier.empty(); ++ply) {
    std::vector<std::unique_ptr<DynState>> next;
    for (const auto& s : frontier) {
      if (const auto entry = book.probe((*game)->hash(*s))) {
        const auto optimal = (*solver)->optimal_moves(*s);
        EXPECT_NE(std::find(optimal.begin(), optimal.end(), entry->move), optimal.end())
            << (*game)->to_text(*s);
        ++checked;
      }
      for (Move m : (*game)->legal_moves(*s)) {
        auto child = s->clone();
        (*game)->apply(*child, m, rng);
        if (!(*game)->is_terminal(*child)) next.push_back(std::move(child));
      }
    }
    frontier = std::move(next);
  }
  EXPECT_GE(checked, 200);  // transpositions are probed more than once
}

}  // namespace
}  // namespace tabula
