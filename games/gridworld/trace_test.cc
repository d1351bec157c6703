// The recorded training run the browser page replays: replaying its steps with
// the Q-learning rule written out here (alpha = 1: Q(s,a) = r + gamma max Q(s'))
// must give exactly the Q after every step the learner reported, and its final
// table; every step must follow the rules of the field.
#include "games/gridworld/trace.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <vector>

#include "games/gridworld/gridworld_test_util.h"

namespace tabula::gridworld {
namespace {

using namespace ::tabula::gridworld::test_util;

nlohmann::json trace(std::string_view query) {
  auto json = trace_json(query);
  EXPECT_TRUE(json.ok()) << json.error();
  return json.ok() ? nlohmann::json::parse(*json) : nlohmann::json();
}

TEST(GridWorldTrace, ReplayingTheStepsRebuildsEveryQTable) {
  const nlohmann::json run = trace("episodes=150&seed=4&start=A1");
  const GridWorld game = make({{"start", "A1"}});
  ASSERT_EQ(run["episodes"].size(), 150u);
  EXPECT_EQ(run["game"]["ball"], "C7");
  EXPECT_EQ(run["game"]["fields"][0], "A1");
  EXPECT_EQ(run["learner"]["gamma"], 0.8);
  std::vector<std::array<double, kNumActions>> q(game.num_cells());
  const auto max_q = [&](int cell) { return *std::max_element(q[cell].begin(), q[cell].end()); };
  int kicks = 0;
  for (const auto& episode : run["episodes"]) {
    const auto& cells = episode["cells"];
    const auto& actions = episode["actions"];
    ASSERT_EQ(cells.size(), actions.size() + 1);
    ASSERT_EQ(episode["q"].size(), actions.size());
    EXPECT_EQ(cells[0], *game.parse_field("A1"));
    for (std::size_t t = 0; t < actions.size(); ++t) {
      const int from = cells[t], to = cells[t + 1], action = actions[t];
      ASSERT_EQ(to, game.neighbour(from, action));  // a deterministic field
      const bool kick = action == kKick && from == game.ball();
      ASSERT_EQ(kick, t + 1 == actions.size() && episode["return"] == 10.0);
      const double expected = kick ? 10.0 : 0.8 * max_q(to);
      q[from][action] = episode["q"][t].get<double>();
      ASSERT_NEAR(q[from][action], expected, 1e-12) << "step " << t;
    }
    kicks += episode["return"] == 10.0;
  }
  EXPECT_EQ(kicks, 150);
  for (int cell = 0; cell < game.num_cells(); ++cell)
    for (Move m = 0; m < kNumActions; ++m)
      EXPECT_EQ(q[cell][m], run["q_final"][cell][m].get<double>());
  // By the end the robot walks straight from A1 to C7 and kicks: 2 + 6 + 1 actions.
  EXPECT_EQ(run["episodes"].back()["actions"].size(), 9u);
  EXPECT_GT(run["episodes"][0]["actions"].size(), 9u);
  EXPECT_DOUBLE_EQ(run["q_star"][game.ball()][kKick].get<double>(), 10.0);
}

TEST(GridWorldTrace, SameSeedSameRunAndGameParamsApply) {
  EXPECT_EQ(trace_json("episodes=20&seed=9").value(), trace_json("?seed=9&episodes=20").value());
  EXPECT_NE(trace_json("episodes=20&seed=9").value(), trace_json("episodes=20&seed=10").value());
  const nlohmann::json run = trace("episodes=5&slip=0.2&cliffs=D3%2CD4&gamma=0.9&rows=6");
  EXPECT_EQ(run["game"]["slip"], 0.2);
  EXPECT_EQ(run["game"]["cliffs"], (nlohmann::json{"D3", "D4"}));
  EXPECT_EQ(run["q_star"][*make().parse_field("D3")], nullptr);
  EXPECT_EQ(run["learner"]["gamma"], 0.9);
}

TEST(GridWorldTrace, BadQueriesGetClearErrors) {
  const auto error = [](std::string_view query) {
    auto json = trace_json(query);
    EXPECT_FALSE(json.ok()) << query;
    return json.ok() ? std::string() : json.error();
  };
  EXPECT_NE(error("episodes=0").find("episodes='0'"), std::string::npos);
  EXPECT_NE(error("episodes=100000").find("episodes"), std::string::npos);
  EXPECT_NE(error("gamma=abc").find("gamma='abc'"), std::string::npos);
  EXPECT_NE(error("slip=2").find("slip='2'"), std::string::npos);
  EXPECT_NE(error("colour=red").find("unknown gridworld parameter 'colour'"), std::string::npos);
  EXPECT_NE(error("ball=C7&ball=C6").find("given twice"), std::string::npos);
  EXPECT_NE(error("cliffs=D3%G4").find("bad escape"), std::string::npos);
  EXPECT_NE(error("cliffs=D3%4").find("bad escape"), std::string::npos);
  EXPECT_NE(error("episodes").find("expected NAME=VALUE"), std::string::npos);
  EXPECT_NE(error("epsilon=0.1&epsilon_min=0.5").find("epsilon_min"), std::string::npos);
}

TEST(GridWorldTrace, AStepLimitRefusesALongerRunAndTheKeyTellsRunsApart) {
  auto options = parse_trace_query("episodes=50&seed=3").value();
  const auto run = record_trace(options).value();
  std::int64_t steps = 0;
  for (const auto& episode : run["episodes"])
    steps += static_cast<std::int64_t>(episode["actions"].size());
  ASSERT_GT(steps, 50);
  options.max_steps = steps;  // exactly enough
  EXPECT_TRUE(record_trace(options).ok());
  options.max_steps = steps - 1;
  const auto refused = record_trace(options);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("over " + std::to_string(steps - 1) + " steps"), std::string::npos)
      << refused.error();
  // The key: equal for the same run however the query was spelt, apart for
  // any difference, and escaped so that no parameter text can fake another's.
  const auto key = [](std::string_view query) {
    return trace_key(parse_trace_query(query).value());
  };
  EXPECT_EQ(key("episodes=20&seed=9&slip=0.2"), key("slip=0.2&seed=9&episodes=20"));
  EXPECT_NE(key("episodes=20&seed=9"), key("episodes=20&seed=10"));
  EXPECT_NE(key("episodes=20&gamma=0.8"), key("episodes=20&gamma=0.81"));
  EXPECT_NE(key("slip=0.1%26rows%3D5"), key("slip=0.1&rows=5"));
  auto limited = parse_trace_query("episodes=20").value();
  const std::string unlimited = trace_key(limited);
  limited.max_steps = 1000;
  EXPECT_NE(trace_key(limited), unlimited);
}

}  // namespace
}  // namespace tabula::gridworld
