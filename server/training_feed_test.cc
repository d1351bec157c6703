// The training feed's pure part (server/training_feed.h) and its message: a
// run's state by its row and age, the curve points of stored checkpoints and
// runs, and the JSON the training page reads (docs/protocol.md, "Training").
#include "server/training_feed.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace tabula::server {
namespace {

using protocol::TrainingState;

TEST(TrainingFeed, ARunningTrainingSilentPastTheLimitIsStalledAFinishedOneIsNot) {
  EXPECT_EQ(training_state(RunStatus::kRunning, 0, 10'000), TrainingState::kRunning);
  EXPECT_EQ(training_state(RunStatus::kRunning, 10'000, 10'000), TrainingState::kRunning);
  EXPECT_EQ(training_state(RunStatus::kRunning, 10'001, 10'000), TrainingState::kStalled);
  EXPECT_EQ(training_state(RunStatus::kFinished, 99'000, 10'000), TrainingState::kFinished);
  EXPECT_EQ(training_state(RunStatus::kInterrupted, 0, 10'000), TrainingState::kInterrupted);
}

TEST(TrainingFeed, TheValueCurveHasAPointPerEvaluatedCheckpointWithItsScores) {
  const std::vector<ValueCheckpoint> checkpoints = {
      {0,
       0,
       R"({"depth":1,"pairs":1,"vs":{"random":{"score":0.5},"alphabeta-2":{"score":0.25}}})",
       {},
       0},
      {100, 1, "{}", {}, 0},  // not measured yet
      {200, 2, R"({"vs":{"random":{"score":1.0}}})", {}, 0},
      {300, 3, "not json", {}, 0},
      {400, 4, R"({"vs":{"random":{"elo":3}}})", {}, 0},  // no score
  };
  const auto curve = value_curve(checkpoints);
  ASSERT_EQ(curve.size(), 2u);
  EXPECT_EQ(curve[0].games, 0);
  ASSERT_EQ(curve[0].scores.size(), 2u);
  EXPECT_EQ(curve[0].scores[0], (std::pair<std::string, double>{"alphabeta-2", 0.25}));
  EXPECT_EQ(curve[0].scores[1], (std::pair<std::string, double>{"random", 0.5}));
  EXPECT_EQ(curve[1].games, 200);
  EXPECT_FALSE(curve[1].mean_outcome.has_value());
}

TEST(TrainingFeed, TheTableCurveHasAPointPerCheckpointOfEveryRun) {
  std::vector<store::TrainingRun> runs(2);
  runs[0].metrics = R"([{"episodes":10,"mean_outcome":0.5,"epsilon":0.9},{"episodes":20}])";
  runs[1].metrics = R"([{"episodes":30,"mean_outcome":-0.25,"epsilon":0.1},{"no":"episodes"}])";
  const auto curve = table_curve(runs);
  ASSERT_EQ(curve.size(), 3u);
  EXPECT_EQ(curve[0].games, 10);
  EXPECT_EQ(curve[0].mean_outcome, 0.5);
  EXPECT_EQ(curve[0].epsilon, 0.9);
  EXPECT_FALSE(curve[1].mean_outcome.has_value());
  EXPECT_EQ(curve[2].games, 30);
  EXPECT_EQ(curve[2].mean_outcome, -0.25);
}

TEST(TrainingFeed, TheMessageSaysEveryFigureOfEveryRun) {
  protocol::TrainingView view;
  view.model = "v\"1";  // escaped
  view.game = "checkers";
  view.value_model = true;
  view.distributed = true;
  view.state = TrainingState::kStalled;
  view.games = 1500;
  view.target = 6000;
  view.games_per_second = 0;
  view.weights_version = 1000;
  view.workers = 2;
  view.started_at = 1'798'000'000;
  view.curve = {{0, {{"random", 0.5}}, std::nullopt, std::nullopt}, {1000, {}, 0.25, 0.75}};
  const auto message = nlohmann::json::parse(protocol::training({view}, "7"));
  EXPECT_EQ(message["type"], "training");
  EXPECT_EQ(message["id"], 7);
  ASSERT_EQ(message["runs"].size(), 1u);
  const auto& run = message["runs"][0];
  EXPECT_EQ(run["model"], "v\"1");
  EXPECT_EQ(run["learner"], "ntuple");
  EXPECT_EQ(run["mode"], "distributed");
  EXPECT_EQ(run["status"], "stalled");
  EXPECT_EQ(run["games"], 1500);
  EXPECT_EQ(run["target"], 6000);
  EXPECT_EQ(run["games_per_second"], 0.0);
  EXPECT_EQ(run["weights_version"], 1000);
  EXPECT_EQ(run["workers"], 2);
  EXPECT_EQ(run["started_at"], "2026-12-23T04:26:40Z");
  EXPECT_EQ(run["curve"][0], nlohmann::json::parse(R"({"games":0,"vs":{"random":0.5}})"));
  EXPECT_EQ(run["curve"][1],
            nlohmann::json::parse(R"({"games":1000,"mean_outcome":0.25,"epsilon":0.75})"));
  EXPECT_EQ(nlohmann::json::parse(protocol::training({}, ""))["runs"], nlohmann::json::array());
}

}  // namespace
}  // namespace tabula::server
