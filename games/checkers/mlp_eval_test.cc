// The MLP's incremental evaluation (engine/accumulator.h over engine/mlp.h)
// on checkers: along random games from the 174 ballots, through captures,
// multi-jumps, crownings and phase changes, and backed up half way as a
// search does, its value is network_value's from scratch to float rounding,
// for a network of random weights (a wrong column moves a sum by a weight, far
// more than rounding does); and the search keeps it along its path.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "engine/accumulator.h"
#include "engine/mlp.h"
#include "engine/pvs.h"
#include "engine/value_search.h"
#include "games/checkers/ballots_fixture.h"
#include "games/checkers/checkers.h"

namespace tabula::checkers {
namespace {

using MlpEvaluation = NetworkEvaluation<Checkers, Mlp>;
static_assert(PvsSearch<Checkers, MlpEvaluation>::kIncremental);

// Rounding of a running sum of a few hundred float columns: far below a
// weight (~0.1), far above the rounding of one sum (~1e-7).
constexpr double kTolerance = 1e-5;

using testing::ballots;

Mlp random_network(const Checkers& game) {
  auto net = Mlp::create(game.ntuple_layout().cardinality, 3);
  EXPECT_TRUE(net.ok());
  Rng rng(11);
  for (float& w : net->weights()) w += static_cast<float>(rng.uniform() - 0.5) * 0.2f;
  return std::move(net).value();
}

struct Seen {
  int evaluated = 0, captures = 0, phase_changes = 0;
  double largest_error = 0;
  int distinct_values = 0;
};

// Plays on from the end of `path` at random, pushing each move into `acc`
// and evaluating a random third of the plies (so a view is brought up over
// several plies at once).
void play_out(const Checkers& game, const Mlp& net, std::vector<State>& path,
              NetworkAccumulator<Checkers, Mlp>& acc, Rng& rng, Seen& seen) {
  while (!game.is_terminal(path.back()) && path.size() < path.capacity()) {
    const State& s = path.back();
    Checkers::Moves moves;
    game.legal_moves(s, moves);
    State next = s;
    game.apply(next, moves[rng.below(static_cast<std::uint32_t>(moves.size()))], rng);
    std::uint8_t before[kMaxCells], after[kMaxCells];
    game.encode_cells(s, before);
    game.encode_cells(next, after);
    seen.phase_changes += before[36] != after[36];
    seen.captures += std::popcount(s.board.black | s.board.white) >
                     std::popcount(next.board.black | next.board.white);
    path.push_back(next);  // within the reserved room: the path's states do not move
    const int ply = static_cast<int>(path.size()) - 1;
    acc.push(ply - 1, path.back());
    if (game.is_terminal(path.back()) || rng.below(3) != 0) continue;
    ++seen.evaluated;
    const double scratch = network_value(game, net, path.back());
    const double incremental = acc.value(ply);
    seen.largest_error = std::max(seen.largest_error, std::abs(incremental - scratch));
    seen.distinct_values += std::abs(scratch) > 0.01;
    ASSERT_NEAR(incremental, scratch, kTolerance) << game.to_text(path.back()) << " at ply " << ply;
  }
}

TEST(CheckersMlpEval, IncrementalValuesAreFromScratchsAlongRandomGames) {
  const Checkers game;
  const Mlp net = random_network(game);
  Rng rng(3);
  Seen seen;
  for (const State& ballot : ballots(game)) {
    std::vector<State> path{ballot};
    path.reserve(PvsSearch<Checkers, MlpEvaluation>::kMaxPly);
    NetworkAccumulator<Checkers, Mlp> acc(game, net, static_cast<int>(path.capacity()));
    acc.set(path[0]);
    EXPECT_NEAR(acc.value(0), network_value(game, net, path[0]), kTolerance);
    play_out(game, net, path, acc, rng, seen);
    path.resize((path.size() + 1) / 2);
    EXPECT_NEAR(acc.value(static_cast<int>(path.size()) - 1), network_value(game, net, path.back()),
                kTolerance);
    play_out(game, net, path, acc, rng, seen);
  }
  EXPECT_GT(seen.evaluated, 4000);
  EXPECT_GT(seen.captures, 2000);
  EXPECT_GT(seen.phase_changes, 600);
  EXPECT_GT(seen.distinct_values, seen.evaluated / 2);  // the values are not all ~0
}

TEST(CheckersMlpEval, TheSearchPlaysAsFromScratchOnMostBallots) {
  // Float rounding may tip a near tie between two moves; never more than a
  // few of 174 ballots, and the scores stay within rounding where the moves agree.
  struct FromScratch {
    const Checkers* game;
    const Mlp* net;
    double operator()(const State& s) const { return network_value(*game, *net, s); }
  };
  static_assert(!PvsSearch<Checkers, FromScratch>::kIncremental);
  const Checkers game;
  const Mlp net = random_network(game);
  PvsSearch<Checkers, MlpEvaluation> incremental(game, {&game, &net}, {.hash_mb = 4});
  PvsSearch<Checkers, FromScratch> scratch(game, {&game, &net}, {.hash_mb = 4});
  int same = 0, positions = 0;
  for (const State& s : ballots(game)) {
    const SearchResult a = incremental.search(s, {4, 0.0});
    const SearchResult b = scratch.search(s, {4, 0.0});
    ++positions;
    if (a.best == b.best) {
      ++same;
      EXPECT_NEAR(a.score, b.score, 1e-4) << game.to_text(s);
    }
  }
  EXPECT_GE(same, positions - 5);
}

}  // namespace
}  // namespace tabula::checkers
