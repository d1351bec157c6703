// Q-learning on the grid world, measured against value iteration's Q* (the ground
// truth that knows the model) and against shortest paths found by breadth-first
// search: the numbers issue 6 asks for.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <set>

#include <unistd.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "engine/qlearner.h"
#include "engine/registry.h"
#include "engine/training.h"
#include "engine/value_iteration.h"
#include "games/gridworld/gridworld.h"
#include "games/gridworld/gridworld_test_util.h"
#include "store/models.h"

namespace tabula::gridworld {
namespace {

using namespace ::tabula::gridworld::test_util;

// The textbook's learner: alpha = 1, gamma = 0.8, the table starts at 0.
LearnerParams textbook_params(const GridWorld& game) {
  LearnerParams params;
  params.alpha = 1.0;
  params.gamma = 0.8;
  params.max_steps = game.default_max_steps();
  return params;
}

// Every (field, action) whose Q is not 0, as text, e.g. "C7 KICK".
std::map<std::string, double> non_zero(const GridWorld& game, const QLearner<GridWorld>& learner) {
  std::map<std::string, double> entries;
  for (const State& s : game.states())
    for (Move m = 0; m < kNumActions; ++m)
      if (learner.q(s, m) != 0.0)
        entries[game.to_text(s) + " " + game.move_to_text(s, m)] = learner.q(s, m);
  return entries;
}

//   A  R        a corridor of three fields, ball on C1, the robot starts on A1.
//   B  .        Greedy play with random tie-breaking: with an empty table the
//   C  o        robot wanders at random until it kicks the ball.
TEST(GridWorldLearning, TextbookWalkThroughInACorridor) {
  const GridWorld game = make({{"rows", "3"}, {"cols", "1"}, {"ball", "C1"}, {"start", "A1"}});
  QTable table;
  QLearner<GridWorld> learner(game, table, textbook_params(game));
  Rng rng(2024);
  using Entries = std::map<std::string, double>;
  // Episode 1: every update before the kick has target 0 + 0.8 * 0; the kick's is 10.
  EXPECT_EQ(learner.run_episode(rng, 0.0).outcome, 10.0);
  EXPECT_EQ(non_zero(game, learner), (Entries{{"C1 KICK", 10.0}}));
  // Episode 2: the step onto the ball from the field above gets 0 + 0.8 * 10 = 8.
  EXPECT_EQ(learner.run_episode(rng, 0.0).outcome, 10.0);
  EXPECT_EQ(non_zero(game, learner), (Entries{{"B1 DOWN", 8.0}, {"C1 KICK", 10.0}}));
  // Episode 3: one more step back, 0.8 * 8 = 6.4; then the robot walks straight.
  const EpisodeStats third = learner.run_episode(rng, 0.0);
  EXPECT_EQ(non_zero(game, learner),
            (Entries{{"A1 DOWN", 0.8 * 8.0}, {"B1 DOWN", 8.0}, {"C1 KICK", 10.0}}));
  EXPECT_GE(third.plies, 3);
  EXPECT_EQ(learner.run_episode(rng, 0.0).plies, 3);  // DOWN, DOWN, KICK
}

// The same lesson on the default 6 x 8 field with random exploration from random
// starts: after the first episode that ends with a kick the only non-zero entry is
// Q(C7, KICK) = 10; from then on every value is 0 or 10 * 0.8^k with k at least
// the number of steps the optimal path needs (values spread back from the ball
// and never overshoot), Q(B7, DOWN) is 0 or exactly 8, and once it is 8 the next
// update of Q(A7, DOWN) makes it exactly 6.4.
TEST(GridWorldLearning, TextbookValuesSpreadBackFromTheBall) {
  const GridWorld game = make();
  auto exact = value_iteration(game, {.gamma = 0.8});
  ASSERT_TRUE(exact.ok()) << exact.error();
  QTable table;
  QLearner<GridWorld> learner(game, table, textbook_params(game));
  Rng rng(7);
  const EpisodeStats first = learner.run_episode(rng, 1.0);
  ASSERT_EQ(first.outcome, 10.0) << "the first episode hit the step limit";
  EXPECT_EQ(non_zero(game, learner), (std::map<std::string, double>{{"C7 KICK", 10.0}}));

  const State b7 = at(game, "B7"), a7 = at(game, "A7");
  bool saw_eight = false, saw_six_four = false;
  for (int episode = 0; episode < 300; ++episode) {
    const double a7_before = learner.q(a7, kDown);
    const bool b7_was_eight = learner.q(b7, kDown) == 8.0;
    learner.run_episode(rng, 1.0);
    for (const State& s : game.states()) {
      for (Move m = 0; m < kNumActions; ++m) {
        const double q = learner.q(s, m);
        if (q == 0.0) continue;
        // k = log_0.8(q / 10) must be a whole number of steps, no fewer than Q*'s.
        const double k = std::log(q / 10.0) / std::log(0.8);
        const double k_star = std::log(exact->q(game, s, m) / 10.0) / std::log(0.8);
        ASSERT_NEAR(k, std::round(k), 1e-9) << game.to_text(s) << " " << q;
        ASSERT_GE(std::round(k), std::round(k_star)) << game.to_text(s);
      }
    }
    const double b7_down = learner.q(b7, kDown);
    ASSERT_TRUE(b7_down == 0.0 || b7_down == 8.0) << b7_down;
    saw_eight = saw_eight || b7_down == 8.0;
    if (b7_was_eight && learner.q(a7, kDown) != a7_before) {
      EXPECT_DOUBLE_EQ(learner.q(a7, kDown), 6.4);
      saw_six_four = true;
    }
  }
  EXPECT_TRUE(saw_eight);
  EXPECT_TRUE(saw_six_four);
}

// Trains `episodes` episodes with the exploration schedule of `params`.
std::vector<EpisodeStats> train(QLearner<GridWorld>& learner, const LearnerParams& params,
                                int episodes, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<EpisodeStats> stats;
  for (int e = 0; e < episodes; ++e)
    stats.push_back(learner.run_episode(rng, epsilon_at(params, e, episodes)));
  return stats;
}

double max_error(const GridWorld& game, const QLearner<GridWorld>& learner,
                 const ValueSolution<GridWorld>& exact) {
  double worst = 0.0;
  for (const State& s : game.states())
    for (Move m = 0; m < kNumActions; ++m)
      worst = std::max(worst, std::abs(learner.q(s, m) - exact.q(game, s, m)));
  return worst;
}

// Follows the greedy policy from `start` on a deterministic field; the number of
// actions to the kick, or -1 if it steps on a cliff or does not kick in time.
int greedy_path_length(const GridWorld& game, const QLearner<GridWorld>& learner, State s) {
  Rng rng(0);
  for (int steps = 1; steps <= game.num_cells() + 1; ++steps) {
    const Move m = learner.greedy_move(s);
    game.apply(s, m, rng);
    if (game.is_terminal(s)) return game.is_cliff(s.cell) ? -1 : steps;
  }
  return -1;
}

// Q-learning with the default hyper-parameters on the default field converges
// to Q*, and the greedy walk from every field is a shortest path plus the kick;
// the mean episode length falls as it learns.
TEST(GridWorldLearning, DefaultsConvergeToValueIterationOnTheDeterministicField) {
  const GridWorld game = make();
  LearnerParams params;  // the learner's defaults
  params.max_steps = game.default_max_steps();
  auto exact = value_iteration(game, {.gamma = params.gamma});
  ASSERT_TRUE(exact.ok()) << exact.error();
  QTable table;
  QLearner<GridWorld> learner(game, table, params);
  constexpr int kEpisodes = 2000;
  const auto stats = train(learner, params, kEpisodes, 1);
  EXPECT_LT(max_error(game, learner, *exact), 0.01);
  const std::vector<int> distance = distances_to_ball(game);
  for (const State& s : game.states())
    EXPECT_EQ(greedy_path_length(game, learner, s), distance[s.cell] + 1) << game.to_text(s);
  const auto mean_plies = [&](int begin, int end) {
    double total = 0;
    for (int e = begin; e < end; ++e) total += stats[e].plies;
    return total / (end - begin);
  };
  const double early = mean_plies(0, 100), late = mean_plies(kEpisodes - 100, kEpisodes);
  EXPECT_GT(early, 5 * late) << early << " vs " << late;
}

// `tabula train` on the grid world: the metrics of every checkpoint, as stored in
// training_runs (read here straight from the SQLite file), show the mean episode
// length falling as the robot learns the way to the ball.
TEST(GridWorldLearning, MeanEpisodeLengthFallsPerCheckpointInTrainingRuns) {
  const std::string db = (std::filesystem::path(::testing::TempDir()) /
                          ("gridworld_training_runs_" + std::to_string(getpid()) + ".db"))
                             .string();
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);
  auto game = make_game("gridworld");
  ASSERT_TRUE(game.ok()) << game.error();
  TrainOptions options;
  options.model = "robot";
  // 4096: a multiple of the trainer's round (DynTrainer::kRoundEpisodes).
  options.episodes = 8 * 4096;
  options.checkpoint_every = 4096;
  options.checkpoint_seconds = 0;  // by episodes only: one metrics object per 4,096
  nlohmann::json metrics;
  {
    auto sink = store::TrainingStore::open(db);
    ASSERT_TRUE(sink.ok()) << sink.error();
    auto report = train_model(**game, options, **sink);
    ASSERT_TRUE(report.ok()) << report.error();
    auto model = require_model(*(*sink)->models(), "robot");
    ASSERT_TRUE(model.ok()) << model.error();
    auto runs = store::ModelLibrary::at(db)->list_runs(model->id);
    ASSERT_TRUE(runs.ok() && runs->size() == 1u);
    metrics = nlohmann::json::parse(runs->front().metrics);
  }
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db + suffix);

  ASSERT_EQ(metrics.size(), 8u);
  std::vector<double> lengths;
  for (const auto& checkpoint : metrics) lengths.push_back(checkpoint["mean_episode_length"]);
  for (std::size_t i = 1; i < lengths.size(); ++i)
    EXPECT_LT(lengths[i], lengths[i - 1]) << "checkpoint " << i;
  // From the random walk's hundreds of steps to a few more than the shortest path
  // (4.5 steps from a random field, plus the kick, plus exploration).
  EXPECT_GT(lengths.front(), 5 * lengths.back());
  EXPECT_LT(lengths.back(), 10.0);
}

// With slip 0.2 the returns are random; a step size 1/n^omega that decays per
// visit averages the noise out, to within 5% of max |Q*|.
TEST(GridWorldLearning, SlipperyFieldConvergesWithADecayingStepSize) {
  const GridWorld game = make({{"slip", "0.2"}});
  LearnerParams params;
  params.omega = 0.7;
  params.max_steps = game.default_max_steps();
  auto exact = value_iteration(game, {.gamma = params.gamma});
  ASSERT_TRUE(exact.ok()) << exact.error();
  QTable table;
  QLearner<GridWorld> learner(game, table, params);
  train(learner, params, 15000, 3);
  const double error = max_error(game, learner, *exact);
  EXPECT_LT(error, 0.05 * exact->max_abs_q()) << error;
}

//      1  2  3  4  5  6  7  8
//  A   .  .  .  .  .  .  .  .
//  B   .  .  .  .  .  .  .  .
//  C   .  .  .  #  .  .  o  .     cliffs across the direct routes from below
//  D   .  .  .  #  #  #  #  .     and from the left
//  E   .  .  .  .  .  .  .  .
//  F   .  .  .  .  .  .  .  .
TEST(GridWorldLearning, LearnedPolicyNeverStepsOnACliff) {
  const GridWorld game = make({{"cliffs", "C4,D4,D5,D6,D7"}});
  LearnerParams params;
  params.max_steps = game.default_max_steps();
  QTable table;
  QLearner<GridWorld> learner(game, table, params);
  train(learner, params, 5000, 5);
  const std::vector<int> distance = distances_to_ball(game);
  for (const State& s : game.states()) {
    // -1 would mean a fall (or no kick); a shortest path also never falls.
    EXPECT_EQ(greedy_path_length(game, learner, s), distance[s.cell] + 1) << game.to_text(s);
  }
}

}  // namespace
}  // namespace tabula::gridworld
