// GET /api/models against a real database: what `tabula train` wrote (two runs
// of one model, checkpointed) is what the endpoint lists.
#include "server/models_api.h"

#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "engine/registry.h"
#include "engine/training.h"
#include "engine/value_training.h"
#include "tests/scratch_dir.h"

namespace tabula::server {
namespace {

TEST(ModelsApi, ListsEachModelWithItsRunsAndTheirCheckpoints) {
  const tabula::testing::ScratchDir dir("tabula_models_api_");
  const std::string db = dir.file("models.db");
  auto game = make_game("tictactoe");
  ASSERT_TRUE(game.ok()) << game.error();
  TrainOptions options;
  options.db_path = db;
  options.model = "ttt";
  options.checkpoint_every = 1000;
  options.checkpoint_seconds = 0;
  options.episodes = 3000;
  ASSERT_TRUE(train_model(**game, options).ok());
  options.episodes = 5000;  // a second run resumes the model
  ASSERT_TRUE(train_model(**game, options).ok());

  auto text = models_json(db);
  ASSERT_TRUE(text.ok()) << text.error();
  const auto json = nlohmann::json::parse(*text);
  ASSERT_EQ(json["models"].size(), 1u) << *text;
  const auto& model = json["models"][0];
  EXPECT_EQ(model["name"], "ttt");
  EXPECT_EQ(model["game"], "tictactoe");
  EXPECT_EQ(model["episodes"], 5000);
  EXPECT_GT(model["states"].get<int>(), 0);
  ASSERT_EQ(model["runs"].size(), 2u);
  EXPECT_EQ(model["runs"][0]["episodes_start"], 0);
  EXPECT_EQ(model["runs"][0]["episodes"], 3000);
  EXPECT_EQ(model["runs"][1]["episodes_start"], 3000);
  EXPECT_EQ(model["runs"][1]["episodes"], 2000);
  EXPECT_EQ(model["runs"][1]["status"], "finished");
  // One metrics object per checkpoint, the last at the model's total.
  const auto& last = model["runs"][1]["metrics"];
  ASSERT_EQ(last.size(), 2u);
  EXPECT_EQ(last[1]["episodes"], 5000);
  EXPECT_EQ(last[1]["states"], model["states"]);
  EXPECT_EQ(model["runs"][0]["metrics"].size(), 3u);
  EXPECT_EQ(model["learner"], "table");
  EXPECT_FALSE(model.contains("checkpoints"));
}

// A checkers value model keeps every checkpoint (NAME@GAMES plays it) with its
// matches against the fixed opponents: the endpoint lists them, oldest first.
TEST(ModelsApi, AValueModelListsEveryCheckpointWithItsMatches) {
  const tabula::testing::ScratchDir dir("tabula_models_api_");
  const std::string db = dir.file("models.db");
  auto game = make_game("checkers");
  ASSERT_TRUE(game.ok()) << game.error();
  ValueTrainOptions options;
  options.db_path = db;
  options.model = "net";
  options.games = 40;
  options.checkpoint_every = 20;
  options.eval_pairs = 1;
  options.eval_depth = 1;
  options.learner.max_plies = 60;
  auto trained = train_value_model(**game, options);
  ASSERT_TRUE(trained.ok()) << trained.error();

  auto text = models_json(db);
  ASSERT_TRUE(text.ok()) << text.error();
  const auto json = nlohmann::json::parse(*text);
  ASSERT_EQ(json["models"].size(), 1u) << *text;
  const auto& model = json["models"][0];
  EXPECT_EQ(model["learner"], "ntuple");
  EXPECT_EQ(model["episodes"], 40);
  // The untrained start, then every 20 games.
  ASSERT_EQ(model["checkpoints"].size(), 3u) << *text;
  EXPECT_EQ(model["checkpoints"][0]["games"], 0);
  EXPECT_EQ(model["checkpoints"][1]["games"], 20);
  EXPECT_EQ(model["checkpoints"][2]["games"], 40);
  for (const auto& checkpoint : model["checkpoints"]) {
    const auto& random = checkpoint["evaluation"]["vs"]["random"];
    // One opening pair: two games against random, each counted once.
    EXPECT_EQ(random["win"].get<int>() + random["draw"].get<int>() + random["loss"].get<int>(), 2)
        << checkpoint;
  }
}

TEST(ModelsApi, NoDatabaseIsNoModelsAndABadFileIsAnErrorNamingIt) {
  EXPECT_EQ(*models_json(""), R"({"models":[]})");
  const tabula::testing::ScratchDir dir("tabula_models_api_");
  EXPECT_EQ(*models_json(dir.file("missing.db")), R"({"models":[]})");
  const std::string bad = dir.file("bad.db");
  std::ofstream(bad) << "not a database";
  auto text = models_json(bad);
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.error().find("bad.db"), std::string::npos) << text.error();
}

}  // namespace
}  // namespace tabula::server
