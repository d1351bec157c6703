// The conformance suite every registered game must pass (after OpenSpiel's
// RandomSimTest): random playouts checking the contracts of engine/game.h
// through the DynGame interface the tools use.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "engine/registry.h"

namespace tabula {
namespace {

constexpr int kPlayouts = 200;
constexpr int kMaxPlies = 400;

struct CanonicalView {
  bool terminal;
  std::set<Move> moves;  // legal moves mapped into the canonical frame
};

class Conformance : public testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    auto made = make_game(GetParam());
    ASSERT_TRUE(made.ok()) << made.error();
    game = std::move(made).value();
  }
  std::unique_ptr<DynGame> game;
};

TEST_P(Conformance, RandomPlayoutsKeepTheContracts) {
  Rng rng(12345);
  std::map<std::string, CanonicalView> seen;  // canonical key -> what it must look like
  for (int playout = 0; playout < kPlayouts; ++playout) {
    auto state = game->sample_initial_state(rng);
    for (int ply = 0; ply < kMaxPlies; ++ply) {
      // Hash and keys are functions of the state: stable under recomputation and
      // under a text round trip.
      const std::uint64_t hash = game->hash(*state);
      const std::string key = game->key(*state);
      EXPECT_EQ(game->hash(*state), hash);
      auto reparsed = game->parse_state(game->to_text(*state));
      ASSERT_TRUE(reparsed.ok()) << game->to_text(*state) << ": " << reparsed.error();
      EXPECT_EQ(game->to_text(**reparsed), game->to_text(*state));
      const auto copy = state->clone();
      EXPECT_EQ(game->key(*copy), key);
      EXPECT_EQ(game->hash(*copy), hash);

      const bool terminal = game->is_terminal(*state);
      const auto moves = game->legal_moves(*state);
      EXPECT_EQ(moves.empty(), terminal) << game->to_text(*state);

      // Symmetric states (equal canonical keys) must be the same position in the
      // canonical frame: same terminal status, same canonical moves.
      const Canonical canonical = game->canonical(*state);
      EXPECT_EQ(game->canonical(*state).bytes, canonical.bytes);
      CanonicalView view{terminal, {}};
      for (Move m : moves) {
        ASSERT_GE(m, 0);
        ASSERT_LT(m, game->num_distinct_moves());
        const Move c = game->to_canonical(m, canonical.transform);
        EXPECT_EQ(game->from_canonical(c, canonical.transform), m);
        view.moves.insert(c);
        // Notation round-trips.
        auto parsed = game->parse_move(*state, game->move_to_text(*state, m));
        ASSERT_TRUE(parsed.ok()) << parsed.error();
        EXPECT_EQ(*parsed, m);
      }
      EXPECT_EQ(view.moves.size(), moves.size()) << "transform is not one-to-one";
      auto [it, fresh] = seen.emplace(canonical.bytes, view);
      if (!fresh) {
        EXPECT_EQ(it->second.terminal, view.terminal);
        EXPECT_EQ(it->second.moves, view.moves) << game->to_text(*state);
      }
      if (terminal) {
        if (game->num_players() == 2) {
          EXPECT_DOUBLE_EQ(game->result(*state, 0) + game->result(*state, 1), 0.0);
        }
        break;
      }
      const int mover = game->current_player(*state);
      ASSERT_GE(mover, 0);
      ASSERT_LT(mover, game->num_players());
      const Move move = moves[rng.below(static_cast<std::uint32_t>(moves.size()))];
      const double reward = game->apply(*state, move, rng);
      // In two-player games the reward for the last move is the mover's result.
      if (game->num_players() == 2 && game->is_terminal(*state)) {
        EXPECT_DOUBLE_EQ(reward, game->result(*state, mover));
      }
    }
  }
  EXPECT_GT(seen.size(), 1u);
}

TEST_P(Conformance, BadTextIsAnErrorNotACrash) {
  auto state = game->initial_state();
  for (const char* bad : {"", "zz", "-1", "99999999999999999999", "\x01\xff", "1-2-3-4-5"}) {
    auto move = game->parse_move(*state, bad);
    if (move.ok()) {
      // A string that parses must name a legal move.
      const auto legal = game->legal_moves(*state);
      EXPECT_NE(std::find(legal.begin(), legal.end(), *move), legal.end());
    } else {
      EXPECT_FALSE(move.error().empty());
    }
    auto parsed = game->parse_state(bad);
    if (!parsed.ok()) {
      EXPECT_FALSE(parsed.error().empty());
    }
  }
}

std::vector<std::string> game_names() {
  std::vector<std::string> names;
  for (const GameInfo& info : registered_games()) names.push_back(info.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(AllGames, Conformance, testing::ValuesIn(game_names()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace tabula
