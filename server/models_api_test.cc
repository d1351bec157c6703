// GET /api/models against a real database (SQLite and PostgreSQL): what
// training wrote (two runs of one model, checkpointed) is what the endpoint lists.
#include "server/models_api.h"

#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "engine/registry.h"
#include "engine/training.h"
#include "engine/value_training.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula::server {
namespace {

// On both backends: the endpoint is the store's rows as JSON.
class ModelsApi : public ::testing::TestWithParam<store::Backend> {
 protected:
  std::unique_ptr<store::TrainingStore> sink() {
    auto opened = store::TrainingStore::open(database_.url());
    EXPECT_TRUE(opened.ok()) << opened.error();
    return opened ? std::move(opened).value() : nullptr;
  }
  Result<std::string> models() {
    auto library = store::ModelLibrary::open(database_.url());
    if (!library) return library.failure();
    return models_json(library->get());
  }
  tabula::testing::ScratchDir dir_{"tabula_models_api_"};
  tabula::testing::TestDatabase database_{GetParam(), dir_, "models.db"};
};
INSTANTIATE_TEST_SUITE_P(Backends, ModelsApi, ::testing::ValuesIn(tabula::testing::both_backends()),
                         tabula::testing::backend_test_name);

TEST_P(ModelsApi, ListsEachModelWithItsRunsAndTheirCheckpoints) {
  auto game = make_game("tictactoe");
  ASSERT_TRUE(game.ok()) << game.error();
  TrainOptions options;
  options.model = "ttt";
  options.checkpoint_every = 1000;
  options.checkpoint_seconds = 0;
  options.episodes = 3000;
  ASSERT_TRUE(train_model(**game, options, *sink()).ok());
  options.episodes = 5000;  // a second run resumes the model
  ASSERT_TRUE(train_model(**game, options, *sink()).ok());

  auto text = models();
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
  // Times as ISO 8601 UTC, as the training page reads them.
  EXPECT_EQ(model["created_at"].get<std::string>().size(), 20u) << model["created_at"];
  EXPECT_EQ(model["runs"][1]["ended_at"].get<std::string>().back(), 'Z');
  EXPECT_EQ(models_json(nullptr).value(), R"({"models":[]})");
}

// A checkers value model keeps every checkpoint (NAME@GAMES plays it) with its
// matches against the fixed opponents: the endpoint lists them, oldest first.
TEST_P(ModelsApi, AValueModelListsEveryCheckpointWithItsMatches) {
  auto game = make_game("checkers");
  ASSERT_TRUE(game.ok()) << game.error();
  ValueTrainOptions options;
  options.model = "net";
  options.games = 40;
  options.checkpoint_every = 20;
  options.eval_pairs = 1;
  options.eval_depth = 1;
  options.learner.max_plies = 60;
  auto trained = train_value_model(**game, options, *sink());
  ASSERT_TRUE(trained.ok()) << trained.error();

  auto text = models();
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

TEST(ModelsApiErrors, NoDatabaseIsNoModelsAndABadFileIsAnErrorNamingIt) {
  EXPECT_EQ(*models_json(nullptr), R"({"models":[]})");
  const tabula::testing::ScratchDir dir("tabula_models_api_");
  const std::string bad = dir.file("bad.db");
  std::ofstream(bad) << "not a database";
  auto text = models_json(store::ModelLibrary::at(bad).get());
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.error().find("bad.db"), std::string::npos) << text.error();
}

}  // namespace
}  // namespace tabula::server
