// The server's AI with a learned checkers evaluation (issue 14): the committed
// default model, installed as `tabula serve` does, answers `analyze` with every
// legal move's searched value ("source":"learned"), plays by search off the
// I/O threads, and a checkpoint (NAME@GAMES) is an AI too. With an endgame
// database, the model and the search baseline both say when it decided
// ("source":"endgame_db").
#include "server/ai.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

#include "engine/registry.h"
#include "engine/value_training.h"
#include "games/checkers/endgame_test_file.h"
#include "store/models.h"
#include "tests/scratch_dir.h"

namespace tabula::server {
namespace {

class LearnedAiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto made = make_game("checkers");
    ASSERT_TRUE(made.ok()) << made.error();
    game_ = std::move(made).value();
    auto sink = store::TrainingStore::open(db());
    ASSERT_TRUE(sink.ok()) << sink.error();
    auto installed =
        install_value_model(*game_, **sink, "checkers", TABULA_DATA_DIR "/checkers-ntuple.weights",
                            R"({"learner":"ntuple"})", 200000, 0);
    ASSERT_TRUE(installed.ok()) << installed.error();
  }
  std::string db() const { return dir_.file("ai.db"); }
  AiOptions options() const { return {store::ModelLibrary::at(db()), 0.05, ""}; }

  tabula::testing::ScratchDir dir_{"learned_ai_test_"};
  std::unique_ptr<DynGame> game_;
};

TEST_F(LearnedAiTest, AnalyzeGivesEveryLegalMoveALearnedValue) {
  auto ai = Ai::create(*game_, "", options());  // the default model's name: "checkers"
  ASSERT_TRUE(ai.ok()) << ai.error();
  EXPECT_EQ((*ai)->model_name(), "checkers");
  const auto start = game_->initial_state();
  auto analysis = (*ai)->analyze(*start);
  ASSERT_TRUE(analysis.ok()) << analysis.error();
  EXPECT_EQ(analysis->source, "learned");
  EXPECT_EQ(analysis->model, "checkers");
  std::set<std::string> legal;
  for (Move m : game_->legal_moves(*start)) legal.insert(game_->move_to_text(*start, m));
  std::set<std::string> analysed;
  double best = -2;
  for (const auto& move : analysis->moves) {
    analysed.insert(move.move);
    EXPECT_GT(move.q, -1.0);
    EXPECT_LT(move.q, 1.0);  // no forced result from the start
    best = std::max(best, move.q);
  }
  EXPECT_EQ(analysed, legal);
  // The best move is the one the AI plays (its deeper search within the move
  // time), so it is legal but need not have the highest 4-ply value.
  EXPECT_TRUE(legal.count(analysis->best)) << analysis->best;
  EXPECT_GT(best, -1.0);
  // Playing is a search within the move time, so the lobby runs it off the I/O threads.
  EXPECT_TRUE((*ai)->searches(*start));
  Rng rng(1);
  const AiChoice choice = (*ai)->choose(*start, rng);
  EXPECT_EQ(choice.info.source, "learned");
  EXPECT_TRUE(legal.count(game_->move_to_text(*start, choice.move)));
}

TEST_F(LearnedAiTest, ACheckpointIsAnAiAndAMissingOneIsAnError) {
  auto ai = Ai::create(*game_, "checkers@200000", options());
  ASSERT_TRUE(ai.ok()) << ai.error();
  EXPECT_EQ((*ai)->model_name(), "checkers@200000");
  auto missing = Ai::create(*game_, "checkers@5", options());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("no checkpoint at 5 games"), std::string::npos) << missing.error();
}

TEST_F(LearnedAiTest, InTheEndgameDatabaseTheModelAndTheSearchSayTheyAnsweredFromIt) {
  checkers::testing::write_endgame_dir(dir_.file("endgame"), 3);
  AiOptions with_db = options();
  with_db.endgame_dir = dir_.file("endgame");
  auto ai = Ai::create(*game_, "", with_db);
  ASSERT_TRUE(ai.ok()) << ai.error();
  // Black's kings on 1 and 5 against White's king on 14: 3 pieces.
  auto endgame = game_->parse_state("B:WK14:BK1,K5");
  ASSERT_TRUE(endgame.ok()) << endgame.error();
  auto analysis = (*ai)->analyze(**endgame);
  ASSERT_TRUE(analysis.ok()) << analysis.error();
  EXPECT_EQ(analysis->source, "endgame_db");
  EXPECT_EQ(analysis->model, "checkers");
  EXPECT_EQ(analysis->moves.size(), game_->legal_moves(**endgame).size());
  for (const auto& move : analysis->moves) {
    EXPECT_TRUE(move.q == 1.0 || move.q == 0.0 || move.q == -1.0) << move.move << " " << move.q;
  }
  Rng rng(1);
  EXPECT_EQ((*ai)->choose(**endgame, rng).info.source, "endgame_db");
  EXPECT_EQ((*ai)->choose(*game_->initial_state(), rng).info.source, "learned");

  // No model: the alpha-beta baseline probes the same database.
  auto search = Ai::create(*game_, "", {nullptr, 0.05, dir_.file("endgame")});
  ASSERT_TRUE(search.ok()) << search.error();
  const AiChoice choice = (*search)->choose(**endgame, rng);
  EXPECT_EQ(choice.info.source, "endgame_db");
  EXPECT_EQ(choice.info.agent, "alphabeta");
  EXPECT_EQ((*search)->choose(*game_->initial_state(), rng).info.source, "search");
}

// The server gives a search what is left of its limit (Lobby::play_ai_moves):
// the learned model's search keeps to that, not to its configured move time.
TEST_F(LearnedAiTest, ASearchGivenLessThanItsMoveTimeKeepsToIt) {
  auto ai = Ai::create(*game_, "", {store::ModelLibrary::at(db()), 5.0, ""});
  ASSERT_TRUE(ai.ok()) << ai.error();
  auto state = game_->initial_state();
  Rng rng(1);
  const auto started = std::chrono::steady_clock::now();
  const AiChoice choice = (*ai)->choose(*state, rng, kLeastSearchSeconds);
  const auto moves = game_->legal_moves(*state);
  EXPECT_NE(std::find(moves.begin(), moves.end(), choice.move), moves.end());
  EXPECT_EQ(choice.info.source, "learned");
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(2));
}

TEST(SearchBudget, ASearchGetsWhatIsLeftOfItsLimitAndAlwaysALittle) {
  const auto now = std::chrono::steady_clock::now();
  EXPECT_DOUBLE_EQ(search_budget(now + std::chrono::milliseconds(80), now), 0.08);
  // It waited out its whole limit in the queue: the least, which still finishes depth 1.
  EXPECT_DOUBLE_EQ(search_budget(now - std::chrono::milliseconds(30), now), kLeastSearchSeconds);
  EXPECT_DOUBLE_EQ(search_budget(now, now), kLeastSearchSeconds);
}

TEST(SearchBudget, TheLeastBudgetStillGivesALegalMove) {
  auto made = make_game("checkers");
  ASSERT_TRUE(made.ok()) << made.error();
  auto ai = Ai::create(**made, "", {nullptr, 5.0, ""});  // no model: the alpha-beta search
  ASSERT_TRUE(ai.ok()) << ai.error();
  auto state = (*made)->initial_state();
  Rng rng(1);
  const auto started = std::chrono::steady_clock::now();
  const AiChoice choice = (*ai)->choose(*state, rng, kLeastSearchSeconds);
  const auto moves = (*made)->legal_moves(*state);
  EXPECT_NE(std::find(moves.begin(), moves.end(), choice.move), moves.end());
  EXPECT_EQ(choice.info.source, "search");
  // Not the configured 5 s: the budget given was used.
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(2));
}

}  // namespace
}  // namespace tabula::server
