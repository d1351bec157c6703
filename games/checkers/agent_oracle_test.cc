// Where an agent's move comes from (Agent::last_move_from_oracle,
// LearnedModel::oracle_knows; engine/agent.h, engine/model.h), on checkers
// through the registry as the server uses it: with the 3-piece endgame
// database in AgentOptions::oracle_dir, the alpha-beta agent and a learned
// value model (the committed default, data/checkers-ntuple.weights) say a
// 3-piece position was decided by the database, and their move and values are
// the database's own (EndgameDb::after_move, read from the file directly); a
// position of more pieces, or an agent without the database, is not.
#include <gtest/gtest.h>

#include "engine/agent.h"
#include "engine/model.h"
#include "engine/registry.h"
#include "engine/value_training.h"
#include "games/checkers/checkers.h"
#include "games/checkers/endgame_db.h"
#include "games/checkers/endgame_test_file.h"
#include "store/models.h"
#include "tests/scratch_dir.h"

namespace tabula {
namespace {

// Black's kings on 1 and 5 against White's king on 14, Black to move: inside
// the database.
constexpr const char* kInside = "B:WK14:BK1,K5";
// 4 pieces, White to move; its man on 23 must take 23x14, into the database.
constexpr const char* kAbove = "W:W23,K32:B18,K1";

class AgentOracleTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto made = make_game("checkers");
    ASSERT_TRUE(made.ok()) << made.error();
    game_ = std::move(made).value();
    checkers::testing::write_endgame_dir(dir_.file("endgame"), 3);
    auto db = checkers::EndgameDb::open(dir_.file("endgame/" + checkers::endgame_file_name(3)));
    ASSERT_TRUE(db.ok()) << db.error();
    db_ = std::move(db).value();
    with_db_.oracle_dir = dir_.file("endgame");
    with_db_.depth = 2;
  }
  std::unique_ptr<DynState> state(const char* fen) const {
    auto parsed = game_->parse_state(fen);
    EXPECT_TRUE(parsed.ok()) << parsed.error();
    return std::move(parsed).value();
  }
  // The database's value of `move` in `fen` for the mover (the ground truth).
  checkers::EndgameValue database_after(const char* fen, Move move) const {
    const checkers::State s = *rules_.parse_state(fen);
    const Move same = *rules_.parse_move(s, game_->move_to_text(*state(fen), move));
    return db_->after_move(s.board, rules_.native_move(s, same));
  }
  checkers::EndgameValue database_value(const char* fen) const {
    return *db_->probe(rules_.parse_state(fen)->board);
  }
  std::unique_ptr<LearnedModel> value_model(const AgentOptions& options) const {
    auto sink = store::TrainingStore::open(dir_.file("models.db"));
    EXPECT_TRUE(sink.ok()) << sink.error();
    auto installed =
        install_value_model(*game_, **sink, "checkers", TABULA_DATA_DIR "/checkers-ntuple.weights",
                            R"({"learner":"ntuple"})", 200000, 0);
    EXPECT_TRUE(installed.ok()) << installed.error();
    auto model = load_model(*(*sink)->models(), "checkers", *game_, &options);
    EXPECT_TRUE(model.ok()) << model.error();
    return std::move(model).value();
  }

  tabula::testing::ScratchDir dir_{"agent_oracle_test_"};
  std::unique_ptr<DynGame> game_;
  checkers::Checkers rules_;
  std::shared_ptr<const checkers::EndgameDb> db_;
  AgentOptions with_db_;
};

TEST_F(AgentOracleTest, AlphaBetaSaysTheDatabaseDecidedAnEndgameMove) {
  auto agent = make_agent(*game_, "alphabeta", with_db_);
  ASSERT_TRUE(agent.ok()) << agent.error();
  Rng rng(1);
  EXPECT_FALSE((*agent)->last_move_from_oracle());  // no move yet
  const Move move = (*agent)->choose_move(*state(kInside), rng);
  EXPECT_TRUE((*agent)->last_move_from_oracle());
  EXPECT_EQ(database_after(kInside, move), database_value(kInside));  // the fastest win
  // Outside the database the next move is the search's again.
  (*agent)->choose_move(*state(kAbove), rng);
  EXPECT_FALSE((*agent)->last_move_from_oracle());
  (*agent)->choose_move(*game_->initial_state(), rng);
  EXPECT_FALSE((*agent)->last_move_from_oracle());
}

TEST_F(AgentOracleTest, WithoutTheDatabaseNoMoveComesFromIt) {
  AgentOptions none = with_db_;
  none.oracle_dir = "";
  auto agent = make_agent(*game_, "alphabeta", none);
  ASSERT_TRUE(agent.ok()) << agent.error();
  Rng rng(1);
  (*agent)->choose_move(*state(kInside), rng);
  EXPECT_FALSE((*agent)->last_move_from_oracle());
  EXPECT_FALSE(value_model(none)->oracle_knows(*state(kInside)));
  auto random = make_agent(*game_, "random", with_db_);
  ASSERT_TRUE(random.ok());
  (*random)->choose_move(*state(kInside), rng);
  EXPECT_FALSE((*random)->last_move_from_oracle());
}

TEST_F(AgentOracleTest, AValueModelSaysTheDatabaseKnowsAnEndgameAndFollowsIt) {
  auto model = value_model(with_db_);
  const auto inside = state(kInside);
  EXPECT_TRUE(model->oracle_knows(*inside));
  EXPECT_FALSE(model->oracle_knows(*state(kAbove)));
  EXPECT_FALSE(model->oracle_knows(*game_->initial_state()));
  EXPECT_EQ(database_after(kInside, model->greedy_move(*inside)), database_value(kInside));
  // Each move's value is the database's result of it: +1 a win, -1 a loss, 0 a draw.
  const auto values = model->move_values(*inside);
  EXPECT_EQ(values.size(), game_->legal_moves(*inside).size());
  for (const MoveValue& value : values) {
    const auto outcome = database_after(kInside, value.move).outcome;
    const double expected = outcome == checkers::EndgameOutcome::kWin    ? 1.0
                            : outcome == checkers::EndgameOutcome::kLoss ? -1.0
                                                                         : 0.0;
    EXPECT_EQ(value.q, expected) << game_->move_to_text(*inside, value.move);
  }
  // As an agent (model:NAME), the same word for its last move.
  auto agent = model_agent(std::move(model));
  Rng rng(1);
  agent->choose_move(*inside, rng);
  EXPECT_TRUE(agent->last_move_from_oracle());
  agent->choose_move(*game_->initial_state(), rng);
  EXPECT_FALSE(agent->last_move_from_oracle());
}

}  // namespace
}  // namespace tabula
