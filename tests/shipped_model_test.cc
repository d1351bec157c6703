// The shipped default checkers model as a new user meets it (issues 22, 23):
// no server has installed it, the user's data folder is empty, and every
// command that plays a model finds it and its checkpoints (the learning ladder,
// checkers@GAMES) all the same. The ground truth is the shipped manifest,
// data/checkers-ntuple.json, which says which checkpoints there are and what
// each one's matches measured.
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/process.h"
#include "tests/scratch_dir.h"

namespace tabula {
namespace {

using nlohmann::json;

json shipped_manifest() {
  std::ifstream file(TABULA_SOURCE_DIR "/data/checkers-ntuple.json");
  return json::parse(file);
}

// `tabula ARGS` with the user's data folder in `home` (XDG_DATA_HOME).
testing::ProcessResult tabula_at(const std::string& home, std::vector<std::string> args,
                                 const std::string& input = "") {
  args.insert(args.begin(), {"XDG_DATA_HOME=" + home, testing::tabula_binary()});
  return testing::run_process("/usr/bin/env", args, input);
}

TEST(ShippedModel, EveryCommandThatPlaysFindsTheDefaultModelAndItsCheckpoints) {
  testing::ScratchDir dir("tabula-shipped-model-");
  const std::string home = dir.file("xdg");
  const json manifest = shipped_manifest();
  const json& shipped = manifest["checkpoints"];
  ASSERT_GE(shipped.size(), 3u);
  const std::string oldest = "checkers@" + std::to_string(shipped[0]["games"].get<int>());
  const std::string middle = "checkers@" + std::to_string(shipped[1]["games"].get<int>());

  // match: the first command run; it installs the model into the user's database.
  const auto match = tabula_at(home, {"match", "--game", "checkers", "--a", oldest, "--b",
                                      "checkers", "--depth", "2", "--pairs", "1", "--json"});
  ASSERT_EQ(match.exit_code, 0) << match.err;
  EXPECT_NE(match.err.find(home + "/tabula/tabula.db"), std::string::npos)
      << "the install names the database it wrote: " << match.err;
  EXPECT_EQ(json::parse(match.out)["a"], oldest);

  // Every shipped checkpoint is there, with the matches that measured it.
  const auto listed = tabula_at(home, {"models", "--checkpoints", "checkers", "--json"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  const json kept = json::parse(listed.out);
  ASSERT_EQ(kept.size(), shipped.size()) << kept;
  for (std::size_t i = 0; i < shipped.size(); ++i) {
    EXPECT_EQ(kept[i]["games"], shipped[i]["games"]);
    EXPECT_EQ(kept[i]["evaluation"], shipped[i]["evaluation"]) << i;
  }

  // eval, play: the same database, nothing installed twice.
  const auto eval = tabula_at(home, {"eval", "--game", "checkers", "--model", middle, "--vs",
                                     "random", "--games", "1", "--json"});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_EQ(eval.err.find("Installed"), std::string::npos) << eval.err;
  const auto play =
      tabula_at(home, {"play", "--game", "checkers", "--vs", "checkers", "--depth", "1"}, "quit\n");
  EXPECT_EQ(play.exit_code, 0) << play.err;
  EXPECT_NE(play.out.find("against checkers"), std::string::npos) << play.out;
}

// A model called `checkers` that the user trained is theirs: the shipped one
// is not mixed into it, nor put in its place.
TEST(ShippedModel, AModelOfTheSameNameTrainedHereIsLeftAlone) {
  testing::ScratchDir dir("tabula-shipped-model-");
  const std::string home = dir.file("xdg");
  const auto trained =
      tabula_at(home, {"train", "--game", "checkers", "--learner", "ntuple", "--model", "checkers",
                       "--episodes", "20", "--checkpoint-every", "10", "--eval-pairs", "0"});
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const auto match = tabula_at(home, {"match", "--game", "checkers", "--a", "checkers", "--b",
                                      "random", "--depth", "1", "--pairs", "1", "--json"});
  ASSERT_EQ(match.exit_code, 0) << match.err;
  EXPECT_EQ(match.err.find("Installed"), std::string::npos) << match.err;
  const auto listed = tabula_at(home, {"models", "--checkpoints", "checkers", "--json"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  std::vector<int> games;
  for (const json& checkpoint : json::parse(listed.out)) games.push_back(checkpoint["games"]);
  EXPECT_EQ(games, (std::vector<int>{0, 10, 20}));
}

}  // namespace
}  // namespace tabula
