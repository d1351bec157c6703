// The grid world's rules, notation and model, and value iteration on it checked
// against values derived by hand: on the deterministic field the robot walks a
// shortest path and kicks, so V*(s) = 10 * gamma^d(s) with d the shortest-path
// distance to the ball (Manhattan distance without cliffs, breadth-first search
// with them).
#include "games/gridworld/gridworld.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <deque>
#include <map>

#include "engine/value_iteration.h"
#include "games/gridworld/gridworld_test_util.h"

namespace tabula::gridworld {
namespace {

using namespace ::tabula::gridworld::test_util;

//      1  2  3  4  5  6  7  8
//  A   .  .  .  .  .  .  .  .
//  B   .  .  .  .  .  .  .  .
//  C   .  .  .  .  .  .  o  .     the default field: 6 x 8, ball on C7
//  D   .  .  .  .  .  .  .  .
//  E   .  .  .  .  .  .  .  .
//  F   .  .  .  .  .  .  .  .
TEST(GridWorld, DefaultFieldNamesAndMoves) {
  GridWorld game = make();
  EXPECT_EQ(game.rows(), 6);
  EXPECT_EQ(game.cols(), 8);
  EXPECT_EQ(game.field_name(game.ball()), "C7");
  EXPECT_EQ(game.field_name(0), "A1");
  EXPECT_EQ(game.field_name(47), "F8");
  EXPECT_EQ(game.start(), GridWorld::kRandomStart);
  Rng rng(1);
  State s = at(game, "A1");
  EXPECT_EQ(game.apply(s, kUp, rng), 0.0);  // into the edge: stays
  EXPECT_EQ(game.to_text(s), "A1");
  EXPECT_EQ(game.apply(s, kLeft, rng), 0.0);
  EXPECT_EQ(game.to_text(s), "A1");
  game.apply(s, kRight, rng);
  EXPECT_EQ(game.to_text(s), "A2");
  game.apply(s, kDown, rng);
  EXPECT_EQ(game.to_text(s), "B2");
  EXPECT_EQ(game.apply(s, kKick, rng), 0.0);  // a kick off the ball does nothing
  EXPECT_EQ(game.to_text(s), "B2");
  EXPECT_FALSE(game.is_terminal(s));
  State corner = at(game, "F8");
  game.apply(corner, kDown, rng);
  game.apply(corner, kRight, rng);
  EXPECT_EQ(game.to_text(corner), "F8");
}

TEST(GridWorld, KickOnTheBallPaysTenAndEndsTheEpisode) {
  GridWorld game = make();
  Rng rng(1);
  State s = at(game, "B7");
  EXPECT_EQ(game.apply(s, kDown, rng), 0.0);
  EXPECT_EQ(game.to_text(s), "C7");
  EXPECT_FALSE(game.is_terminal(s));
  EXPECT_EQ(game.apply(s, kKick, rng), 10.0);
  EXPECT_TRUE(game.is_terminal(s));
  EXPECT_EQ(game.to_text(s), "C7*");
  EXPECT_EQ(game.result(s, 0), 10.0);
  GridWorld::Moves moves;
  game.legal_moves(s, moves);
  EXPECT_TRUE(moves.empty());
}

//      1  2  3  4
//  A   .  .  .  .
//  B   .  #  #  o     cliffs B2, B3 on a 3 x 4 field; step cost 0.5
//  C   .  .  .  .
TEST(GridWorld, CliffsAndStepCost) {
  GridWorld game = make(
      {{"rows", "3"}, {"cols", "4"}, {"ball", "B4"}, {"cliffs", "B2,b3"}, {"step_cost", "0.5"}});
  Rng rng(1);
  State s = at(game, "A2");
  EXPECT_EQ(game.apply(s, kRight, rng), -0.5);
  EXPECT_EQ(game.apply(s, kDown, rng), -10.5);
  EXPECT_TRUE(game.is_terminal(s));
  EXPECT_EQ(game.to_text(s), "B3*");
  EXPECT_EQ(game.result(s, 0), -10.0);
  State goal = at(game, "B4");
  EXPECT_EQ(game.apply(goal, kKick, rng), 9.5);
  // A random start never lands on a cliff and reaches every other field.
  std::map<std::string, int> starts;
  for (int i = 0; i < 2000; ++i) ++starts[game.to_text(game.sample_initial_state(rng))];
  EXPECT_EQ(starts.size(), 10u);
  EXPECT_FALSE(starts.contains("B2"));
  EXPECT_FALSE(starts.contains("B3"));
  EXPECT_EQ(game.states().size(), 10u);
  EXPECT_EQ(game.render(at(game, "A1")),
            "     1  2  3  4\n"
            " A   R  .  .  .\n"
            " B   .  #  #  o\n"
            " C   .  .  .  .\n"
            "R robot, o ball, @ robot on the ball, # cliff\n");
}

TEST(GridWorld, FixedStartAndStepLimitParams) {
  GridWorld game = make({{"start", "a1"}, {"max_steps", "50"}});
  Rng rng(7);
  EXPECT_EQ(game.to_text(game.initial_state()), "A1");
  EXPECT_EQ(game.to_text(game.sample_initial_state(rng)), "A1");
  EXPECT_EQ(game.default_max_steps(), 50);
  EXPECT_EQ(make().default_max_steps(), 1000);
}

// With slip 0.2, UP from D4 goes up with 0.8 and left or right with 0.1 each; the
// sampled frequencies match the model's probabilities.
TEST(GridWorld, SlipGoesPerpendicularWithTheModelsProbabilities) {
  GridWorld game = make({{"slip", "0.2"}});
  const State from = at(game, "D4");
  std::map<std::string, double> model;
  for (const auto& t : game.transitions(from, kUp)) model[game.to_text(t.next)] += t.probability;
  EXPECT_EQ(model, (std::map<std::string, double>{{"C4", 0.8}, {"D3", 0.1}, {"D5", 0.1}}));
  Rng rng(42);
  std::map<std::string, int> seen;
  constexpr int kTrials = 100'000;
  for (int i = 0; i < kTrials; ++i) {
    State s = from;
    game.apply(s, kUp, rng);
    ++seen[game.to_text(s)];
  }
  ASSERT_EQ(seen.size(), 3u);
  for (const auto& [field, p] : model) {
    // 5 standard deviations of a binomial proportion.
    EXPECT_NEAR(seen[field] / double(kTrials), p, 5 * std::sqrt(p * (1 - p) / kTrials)) << field;
  }
  EXPECT_EQ(game.transitions(from, kKick).size(), 1u);  // a kick never slips
}

TEST(GridWorld, NotationRoundTripsAndBadInputGetsClearErrors) {
  GridWorld game = make({{"cliffs", "D3,D4"}});
  const State s = at(game, "b7");
  for (Move m = 0; m < kNumActions; ++m) {
    EXPECT_EQ(*game.parse_move(s, game.move_to_text(s, m)), m);
  }
  EXPECT_EQ(*game.parse_move(s, "kick"), kKick);
  EXPECT_EQ(*game.parse_move(s, "Left"), kLeft);
  EXPECT_NE(game.parse_move(s, "JUMP").error().find("UP, DOWN, LEFT, RIGHT or KICK"),
            std::string::npos);
  EXPECT_NE(game.parse_move(at(game, "C7*"), "UP").error().find("episode is over"),
            std::string::npos);
  EXPECT_EQ(game.to_text(at(game, "D3*")), "D3*");
  EXPECT_NE(game.parse_state("D3").error().find("is a cliff"), std::string::npos);
  EXPECT_NE(game.parse_state("A1*").error().find("ends only at the ball"), std::string::npos);
  for (const char* bad : {"", "A", "A0", "A9", "G1", "A01", "1A", "AA", "A1**", "A-1"}) {
    auto parsed = game.parse_state(bad);
    ASSERT_FALSE(parsed.ok()) << bad;
    EXPECT_NE(parsed.error().find("fields are A1-F8"), std::string::npos) << parsed.error();
  }
  const auto error = [](const GameParams& params) {
    auto game = GridWorld::create(params);
    EXPECT_FALSE(game.ok());
    return game.ok() ? std::string() : game.error();
  };
  EXPECT_NE(error({{"slip", "1.5"}}).find("slip='1.5': expected a number from 0 to 1"),
            std::string::npos);
  EXPECT_NE(error({{"slip", "0.2x"}}).find("slip"), std::string::npos);
  EXPECT_NE(error({{"rows", "0"}}).find("rows='0': expected an integer 1-26"), std::string::npos);
  EXPECT_NE(error({{"rows", "2"}}).find("ball='C7': bad field"), std::string::npos);
  EXPECT_NE(error({{"ball", "Z1"}}).find("ball='Z1'"), std::string::npos);
  EXPECT_NE(error({{"cliffs", "C7"}}).find("the ball's field cannot be a cliff"),
            std::string::npos);
  EXPECT_NE(error({{"cliffs", "D3,D3"}}).find("D3 is listed twice"), std::string::npos);
  EXPECT_NE(error({{"cliffs", "D3,"}}).find("bad field ''"), std::string::npos);
  EXPECT_NE(error({{"start", "D3"}, {"cliffs", "D3"}}).find("the start field is a cliff"),
            std::string::npos);
  EXPECT_NE(error({{"start", "nowhere"}}).find("or 'random'"), std::string::npos);
  EXPECT_NE(error({{"step_cost", "-1"}}).find("step_cost"), std::string::npos);
  EXPECT_NE(error({{"max_steps", "0"}}).find("max_steps"), std::string::npos);
  EXPECT_NE(error({{"speed", "1"}}).find("unknown gridworld parameter 'speed'"), std::string::npos);
}

TEST(GridWorld, NoSymmetriesAndDistinctKeys) {
  GridWorld game = make({{"cliffs", "A2"}});
  std::map<std::string, std::string> keys;
  std::map<std::uint64_t, std::string> hashes;
  for (int cell = 0; cell < game.num_cells(); ++cell) {
    for (bool done : {false, true}) {
      const State s{static_cast<std::int16_t>(cell), done};
      EXPECT_TRUE(keys.emplace(game.key(s), game.to_text(s)).second);
      EXPECT_TRUE(hashes.emplace(game.hash(s), game.to_text(s)).second);
      EXPECT_EQ(game.canonical(s).bytes, game.key(s));
      EXPECT_EQ(game.canonical(s).transform, 0);
    }
  }
}

TEST(ValueIteration, DeterministicFieldIsTenTimesGammaToTheDistance) {
  GridWorld game = make();
  auto solution = value_iteration(game, {.gamma = 0.8});
  ASSERT_TRUE(solution.ok()) << solution.error();
  EXPECT_EQ(solution->num_states(), 48u);
  EXPECT_NEAR(solution->q(game, at(game, "C7"), kKick), 10.0, 1e-9);
  EXPECT_NEAR(solution->q(game, at(game, "B7"), kDown), 8.0, 1e-9);
  EXPECT_NEAR(solution->q(game, at(game, "A7"), kDown), 6.4, 1e-9);
  EXPECT_NEAR(solution->max_abs_q(), 10.0, 1e-9);
  for (const State& s : game.states()) {
    const int row = s.cell / 8, col = s.cell % 8;
    const int d = std::abs(row - 2) + std::abs(col - 6);
    EXPECT_NEAR(solution->value(game, s), 10.0 * std::pow(0.8, d), 1e-9) << game.to_text(s);
  }
  // Every optimal move from B6 heads for the ball: DOWN or RIGHT.
  EXPECT_EQ(solution->optimal_moves(game, at(game, "B6")), (std::vector<Move>{kDown, kRight}));
}

//      1  2  3  4  5  6  7  8
//  A   .  .  .  .  .  .  .  .
//  B   .  .  .  .  .  .  .  .
//  C   .  .  .  .  .  .  o  .
//  D   .  .  #  #  #  #  #  .     a wall of cliffs between the lower rows and the ball
//  E   .  .  .  .  .  .  .  .
//  F   .  .  .  .  .  .  .  .
TEST(ValueIteration, CliffsAreWalkedAround) {
  GridWorld game = make({{"cliffs", "D3,D4,D5,D6,D7"}});
  auto solution = value_iteration(game, {.gamma = 0.8});
  ASSERT_TRUE(solution.ok()) << solution.error();
  const std::vector<int> distance = distances_to_ball(game);
  for (const State& s : game.states()) {
    EXPECT_NEAR(solution->value(game, s), 10.0 * std::pow(0.8, distance[s.cell]), 1e-9)
        << game.to_text(s);
  }
  EXPECT_EQ(distance[*game.parse_field("E7")], 4);  // around D8
  EXPECT_NEAR(solution->q(game, at(game, "E7"), kUp), -10.0, 1e-9);
}

// With slip the values are lower than the deterministic ones but keep the same
// shape; each satisfies the Bellman optimality equation it was solved for.
TEST(ValueIteration, SlipperyFieldSatisfiesTheBellmanEquation) {
  GridWorld game = make({{"slip", "0.2"}});
  auto solution = value_iteration(game, {.gamma = 0.8, .tolerance = 1e-12});
  ASSERT_TRUE(solution.ok()) << solution.error();
  EXPECT_NEAR(solution->q(game, at(game, "C7"), kKick), 10.0, 1e-9);
  for (const State& s : game.states()) {
    double best = -1e9;
    for (Move m = 0; m < kNumActions; ++m) {
      double q = 0.0;
      for (const auto& t : game.transitions(s, m))
        q += t.probability * (t.reward + (t.terminal ? 0.0 : 0.8 * solution->value(game, t.next)));
      EXPECT_NEAR(solution->q(game, s, m), q, 1e-9);
      best = std::max(best, q);
    }
    EXPECT_NEAR(solution->value(game, s), best, 1e-9);
    const int d = std::abs(s.cell / 8 - 2) + std::abs(s.cell % 8 - 6);
    EXPECT_LE(solution->value(game, s), 10.0 * std::pow(0.8, d) + 1e-9);
  }
  // From B7, DOWN reaches the ball with 0.8; the slips go to B6/B8, each a step away.
  const double v_c7 = 10.0, v_b6 = solution->value(game, at(game, "B6")),
               v_b8 = solution->value(game, at(game, "B8"));
  EXPECT_NEAR(solution->q(game, at(game, "B7"), kDown),
              0.8 * (0.8 * v_c7) + 0.1 * 0.8 * v_b6 + 0.1 * 0.8 * v_b8, 1e-9);
}

}  // namespace
}  // namespace tabula::gridworld
