// QLearner<G> driven episode by episode on two tiny games defined here, checked
// against ground truth computed independently: value iteration for a one-player
// chain, and the negamax solver (engine/solver.h) for a two-player Nim.
#include "engine/qlearner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/solver.h"

namespace tabula {
namespace {

// The minimal rest of the Game concept for the test games (no symmetries).
template <class Derived>
struct SimpleGame {
  std::string move_to_text(const int&, Move m) const { return std::to_string(m); }
  Result<Move> parse_move(const int&, std::string_view) const { return make_error("unused"); }
  std::string to_text(const int& s) const { return std::to_string(s); }
  Result<int> parse_state(std::string_view) const { return make_error("unused"); }
  std::string render(const int& s) const { return std::to_string(s); }
  std::uint64_t hash(const int& s) const {
    std::uint64_t seed = static_cast<std::uint64_t>(s);
    return splitmix64(seed);
  }
  std::string key(const int& s) const { return std::string(1, static_cast<char>(s)); }
  Canonical canonical(const int& s) const { return {key(s), hash(s), 0}; }
  Move to_canonical(Move m, int) const { return m; }
  Move from_canonical(Move m, int) const { return m; }
};

// One player walks a corridor of cells 0..4 from cell 0; move 0 steps left (a
// wall at 0), move 1 steps right; reaching cell 4 pays 1 and ends the episode.
struct Chain : SimpleGame<Chain> {
  using State = int;
  using Moves = MoveList<2>;
  static constexpr std::string_view kName = "chain";
  static constexpr int kNumPlayers = 1;
  static constexpr int kGoal = 4;
  int num_distinct_moves() const { return 2; }
  double state_space_size() const { return kGoal + 1; }
  State initial_state() const { return 0; }
  int current_player(const State&) const { return 0; }
  bool is_terminal(const State& s) const { return s == kGoal; }
  void legal_moves(const State& s, Moves& out) const {
    out.clear();
    if (s == kGoal) return;
    out.push_back(0);
    out.push_back(1);
  }
  double apply(State& s, Move m, Rng&) const {
    s = m == 1 ? s + 1 : std::max(0, s - 1);
    return s == kGoal ? 1.0 : 0.0;
  }
  double result(const State& s, int) const { return s == kGoal ? 1.0 : 0.0; }
};
static_assert(Game<Chain>);

// Nim: take 1 or 2 of the stones (move m takes m + 1); taking the last one wins.
struct Nim : SimpleGame<Nim> {
  using State = int;
  using Moves = MoveList<2>;
  static constexpr std::string_view kName = "nim";
  static constexpr int kNumPlayers = 2;
  int num_distinct_moves() const { return 2; }
  double state_space_size() const { return 2 * 8; }  // 0..7 stones, either to move
  State initial_state() const { return 2 * 7; }      // stones * 2 + player to move
  int current_player(const State& s) const { return s % 2; }
  bool is_terminal(const State& s) const { return s / 2 == 0; }
  void legal_moves(const State& s, Moves& out) const {
    out.clear();
    for (int take = 1; take <= std::min(2, s / 2); ++take) out.push_back(take - 1);
  }
  double apply(State& s, Move m, Rng&) const {
    const int stones = s / 2 - (m + 1);
    s = stones * 2 + (1 - s % 2);
    return stones == 0 ? 1.0 : 0.0;
  }
  double result(const State& s, int player) const { return current_player(s) == player ? -1 : 1; }
};
static_assert(Game<Nim>);

TEST(QLearner, OnePlayerChainConvergesToValueIteration) {
  // Ground truth: Q*(s,a) = r + gamma * max Q*(s', .) by value iteration.
  constexpr double kGamma = 0.8;
  Chain game;
  double v[Chain::kGoal + 1] = {};
  for (int sweep = 0; sweep < 100; ++sweep) {
    for (int s = 0; s < Chain::kGoal; ++s) {
      double best = -1e9;
      for (Move m : {0, 1}) {
        int next = s;
        Rng rng;
        const double r = game.apply(next, m, rng);
        best = std::max(best, r + kGamma * v[next]);
      }
      v[s] = best;
    }
  }
  QTable table;
  LearnerParams params;
  params.alpha = 1.0;  // the textbook setting: alpha 1, Q starts at 0
  params.gamma = kGamma;
  QLearner<Chain> learner(game, table, params);
  Rng rng(3);
  for (int episode = 0; episode < 300; ++episode) learner.run_episode(rng, 1.0);
  for (int s = 0; s < Chain::kGoal; ++s) {
    for (Move m : {0, 1}) {
      int next = s;
      Rng unused;
      const double r = game.apply(next, m, unused);
      EXPECT_DOUBLE_EQ(learner.q(s, m), r + kGamma * v[next]) << "cell " << s << " move " << m;
    }
    EXPECT_EQ(learner.greedy_move(s), 1);
  }
  EXPECT_DOUBLE_EQ(learner.q(3, 1), 1.0);  // the step into the goal pays exactly r
}

TEST(QLearner, FirstUpdateIsTheTextbookStep) {
  // One step from Q = 0 with alpha 1: Q(s,a) becomes the target r + gamma * 0.
  Chain game;
  QTable table;
  LearnerParams params;
  params.alpha = 1.0;
  params.gamma = 0.8;
  params.max_steps = 1;
  QLearner<Chain> learner(game, table, params);
  Rng rng(1);
  learner.run_episode(rng, 1.0);
  double changed = 0;
  for (Move m : {0, 1}) changed += std::abs(learner.q(0, m));
  EXPECT_EQ(changed, 0.0);         // no reward yet, so Q stays 0
  EXPECT_EQ(table.num_rows(), 2);  // cell 0 and the cell it reached
}

TEST(QLearner, NegamaxSelfPlayLearnsTheSolverValuesOfNim) {
  Nim game;
  Solver<Nim> solver(game);
  QTable table;
  LearnerParams params;
  params.alpha = 1.0;
  params.gamma = 1.0;  // undiscounted: Q must equal the game-theoretic move values
  QLearner<Nim> learner(game, table, params);
  Rng rng(5);
  for (int episode = 0; episode < 2000; ++episode) learner.run_episode(rng, 1.0);
  // Every position reachable from the start (breadth first over the moves).
  std::vector<int> reachable = {game.initial_state()};
  for (std::size_t i = 0; i < reachable.size(); ++i) {
    Nim::Moves moves;
    game.legal_moves(reachable[i], moves);
    for (Move m : moves) {
      auto expected = solver.move_value(reachable[i], m);
      ASSERT_TRUE(expected.ok());
      EXPECT_DOUBLE_EQ(learner.q(reachable[i], m), *expected)
          << reachable[i] / 2 << " stones, move " << m;
      int next = reachable[i];
      game.apply(next, m, rng);
      if (!game.is_terminal(next) &&
          std::find(reachable.begin(), reachable.end(), next) == reachable.end()) {
        reachable.push_back(next);
      }
    }
  }
  // 7 stones with the first player to move, 6 with the second, 5..1 with either.
  EXPECT_EQ(reachable.size(), 12u);
}

TEST(QLearner, LambdaBackupCarriesTheResultToTheFirstMoveInOneEpisode) {
  // With Q all 0 every move is greedy, so lambda 1 gives the Monte-Carlo return:
  // the first move of a T-move episode gets gamma^(T-1). One-step Q-learning
  // (lambda 0) moves only the last move's Q in the first episode.
  Chain game;
  for (double lambda : {0.0, 1.0}) {
    QTable table;
    LearnerParams params;
    params.gamma = 0.9;
    params.lambda = lambda;
    QLearner<Chain> learner(game, table, params);
    Rng rng(9);
    const EpisodeStats stats = learner.run_episode(rng, 0.0);
    ASSERT_GE(stats.plies, Chain::kGoal);
    const double first = std::pow(0.9, stats.plies - 1);
    if (lambda == 0.0) {
      EXPECT_EQ(learner.q(0, 0), 0.0);
      EXPECT_EQ(learner.q(0, 1), 0.0);
    } else {
      EXPECT_TRUE(std::abs(learner.q(0, 0) - first) < 1e-12 ||
                  std::abs(learner.q(0, 1) - first) < 1e-12)
          << learner.q(0, 0) << " " << learner.q(0, 1) << " vs " << first;
    }
    EXPECT_EQ(learner.q(3, 1), 1.0);
  }
}

TEST(QLearner, SameSeedSameTableBitForBit) {
  Nim game;
  QTable a, b;
  LearnerParams params;
  params.alpha = 0.3;
  QLearner<Nim> first(game, a, params), second(game, b, params);
  Rng rng_a(42), rng_b(42);
  for (int episode = 0; episode < 500; ++episode) {
    first.run_episode(rng_a, 0.3);
    second.run_episode(rng_b, 0.3);
  }
  EXPECT_TRUE(a.same_values(b));
}

TEST(QTable, VerifiesTheExactKeyOnAHashCollision) {
  QTable table;
  const Move moves[] = {0, 1};
  const int r1 = table.insert("abc", 7, moves);
  const int r2 = table.insert("xyz", 7, moves);  // same hash, other state
  EXPECT_NE(r1, r2);
  EXPECT_EQ(table.find("abc", 7), r1);
  EXPECT_EQ(table.find("xyz", 7), r2);
  EXPECT_EQ(table.find("abd", 7), QTable::kNotFound);
  table.row(r1)[0].q = 0.5;
  EXPECT_EQ(table.row(r2)[0].q, 0.0);
}

TEST(QTable, GrowsPastItsInitialIndexAndFindsEveryRow) {
  QTable table;
  const Move moves[] = {3};
  for (int i = 0; i < 5000; ++i)
    table.insert(std::to_string(i), static_cast<std::uint64_t>(i) * 31, moves);
  for (int i = 0; i < 5000; ++i)
    EXPECT_EQ(table.find(std::to_string(i), static_cast<std::uint64_t>(i) * 31), i);
  EXPECT_EQ(table.num_entries(), 5000);
}

TEST(EpsilonSchedule, DecaysFromEpsilonToEpsilonMin) {
  LearnerParams p;
  p.epsilon = 1.0;
  p.epsilon_min = 0.1;
  p.schedule = EpsilonSchedule::kLinear;
  EXPECT_DOUBLE_EQ(epsilon_at(p, 0, 100), 1.0);
  EXPECT_DOUBLE_EQ(epsilon_at(p, 50, 100), 0.55);
  EXPECT_DOUBLE_EQ(epsilon_at(p, 100, 100), 0.1);
  EXPECT_DOUBLE_EQ(epsilon_at(p, 500, 100), 0.1);
  p.schedule = EpsilonSchedule::kExponential;
  EXPECT_NEAR(epsilon_at(p, 50, 100), std::sqrt(0.1), 1e-12);
  EXPECT_NEAR(epsilon_at(p, 100, 100), 0.1, 1e-12);
  p.schedule = EpsilonSchedule::kConstant;
  EXPECT_DOUBLE_EQ(epsilon_at(p, 70, 100), 1.0);
}

}  // namespace
}  // namespace tabula
