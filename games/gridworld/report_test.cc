// The grid world's Q-table drawings and the comparison with value iteration, on
// fields small enough to check by hand.
#include "games/gridworld/report.h"

#include <gtest/gtest.h>

#include <cmath>

#include "games/gridworld/gridworld_test_util.h"

namespace tabula::gridworld {
namespace {

using namespace ::tabula::gridworld::test_util;

//      1  2  3
//  A   .  .  o     ball on A3; gamma 0.5 keeps the numbers short:
//  B   #  .  .     V*(A2) = 5, V*(A1) = V*(B2) = 2.5, V*(B3) = 5
TEST(GridWorldReport, QTablesAndArrowsAsTheLessonDrawsThem) {
  const GridWorld game = make({{"rows", "2"}, {"cols", "3"}, {"ball", "A3"}, {"cliffs", "B1"}});
  auto solution = value_iteration(game, {.gamma = 0.5});
  ASSERT_TRUE(solution.ok()) << solution.error();
  QGrid grid = q_grid_from_solution(game, *solution);
  const std::string tables = render_q_tables(game, grid);
  EXPECT_NE(tables.find("Q(s, RIGHT)\n"
                        "         1      2      3\n"
                        " A    2.50   5.00   5.00\n"
                        " B       #   2.50   2.50\n"),
            std::string::npos)
      << tables;
  EXPECT_NE(tables.find("Q(s, KICK)\n"
                        "         1      2      3\n"
                        " A    1.25   2.50  10.00\n"
                        " B       #   1.25   2.50\n"),
            std::string::npos)
      << tables;
  EXPECT_EQ(render_greedy_arrows(game, grid),
            "greedy actions (K = KICK)\n"
            "     1  2  3\n"
            " A   →  →  K\n"
            " B   #  ↑  ↑\n");
  grid.known[*game.parse_field("B2")] = false;
  EXPECT_NE(render_greedy_arrows(game, grid).find(" B   #  ?  ↑"), std::string::npos);
}

TEST(GridWorldReport, OptimalQHasNoErrorAndWalksShortestPaths) {
  const GridWorld game = make();
  auto solution = value_iteration(game, {.gamma = 0.8});
  ASSERT_TRUE(solution.ok());
  auto comparison = compare_with_value_iteration(game, q_grid_from_solution(game, *solution), 0.8);
  ASSERT_TRUE(comparison.ok()) << comparison.error();
  EXPECT_EQ(comparison->max_q_error, 0.0);
  EXPECT_EQ(comparison->optimal_starts, 48);
  const std::vector<int> distance = distances_to_ball(game);
  for (const StartComparison& start : comparison->starts) {
    const int cell = *game.parse_field(start.field);
    EXPECT_DOUBLE_EQ(start.steps, distance[cell] + 1) << start.field;
    EXPECT_DOUBLE_EQ(start.optimal_steps, distance[cell] + 1);
    EXPECT_NEAR(start.value, 10.0 * std::pow(0.8, distance[cell]), 1e-9);
  }
  const nlohmann::json json = to_json(*comparison);
  EXPECT_EQ(json["vs"], "value-iteration");
  EXPECT_EQ(json["starts"], 48);
  EXPECT_EQ(json["paths"][0]["start"], "A1");
  EXPECT_EQ(json["paths"][0]["steps"], 9);
}

// A table that kicks the air on B7 never ends an episode from B7, nor from the
// fields whose greedy walk passes it: infinite steps, shown as '-'. An empty
// table's greedy action is UP everywhere, which never ends either.
TEST(GridWorldReport, BrokenPoliciesAreCaught) {
  const GridWorld game = make();
  auto solution = value_iteration(game, {.gamma = 0.8});
  ASSERT_TRUE(solution.ok());
  QGrid grid = q_grid_from_solution(game, *solution);
  const int b7 = *game.parse_field("B7");
  grid.q[b7][kKick] = 100.0;
  auto comparison = compare_with_value_iteration(game, grid, 0.8);
  ASSERT_TRUE(comparison.ok());
  EXPECT_EQ(comparison->max_q_error, 100.0 - 6.4);
  EXPECT_EQ(comparison->worst_entry, "B7 KICK");
  int never = 0;
  for (const StartComparison& start : comparison->starts) never += std::isinf(start.steps);
  EXPECT_EQ(never, 48 - comparison->optimal_starts);
  EXPECT_EQ(never, 2);  // B7, and A7 whose walk goes DOWN through it (ties: lowest action)
  EXPECT_TRUE(to_json(*comparison)["paths"][*game.parse_field("B7")]["steps"].is_null());
  EXPECT_NE(to_text(game, *comparison).find("-/2"), std::string::npos);

  QGrid empty{std::vector<std::array<double, kNumActions>>(game.num_cells()),
              std::vector<bool>(game.num_cells(), false)};
  auto blank = compare_with_value_iteration(game, empty, 0.8);
  ASSERT_TRUE(blank.ok());
  EXPECT_EQ(blank->optimal_starts, 0);
  EXPECT_EQ(blank->max_q_error, 10.0);
}

}  // namespace
}  // namespace tabula::gridworld
