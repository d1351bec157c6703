// The learner on tic-tac-toe through the run-time API (train_model, load_model,
// the model agent, evaluation), with a real database: a SQLite file, and for the
// tests of resuming and of the stored table, a PostgreSQL database too. Ground truth: the
// negamax solver, exhaustive enumeration of the opponent's replies, and the
// published counts in /work/shared/REFERENCES.md (4,520 non-terminal positions).
#include "engine/training.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "engine/agent.h"
#include "engine/evaluate.h"
#include "engine/model.h"
#include "engine/model_io.h"
#include "engine/registry.h"
#include "store/models.h"
#include "tests/scratch_dir.h"
#include "tests/test_database.h"

namespace tabula {
namespace {

namespace fs = std::filesystem;

// Databases in a per-test temporary directory (SQLite) or on the tests'
// PostgreSQL server; each model trains into the database options() gave it.
class TrainingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto made = make_game("tictactoe");
    ASSERT_TRUE(made.ok()) << made.error();
    game_ = std::move(made).value();
  }
  virtual store::Backend backend() const { return store::Backend::kSqlite; }
  // The database `name` (its file on SQLite), made on first use.
  std::string db(const std::string& name = "tabula.db") {
    auto& made = databases_[name];
    if (!made) made = std::make_unique<testing::TestDatabase>(backend(), dir_, name);
    return made->url();
  }
  const testing::TestDatabase& database(const std::string& name = "tabula.db") {
    db(name);
    return *databases_[name];
  }

  TrainOptions options(const std::string& model, const std::string& url) {
    TrainOptions o;
    o.model = model;
    o.seed = 2026;
    db_of_[model] = url;
    return o;
  }

  // train_model() into the model's database, through the store's sink.
  Result<TrainReport> run(const TrainOptions& o, const TrainProgressFn& progress = {}) {
    auto sink = store::TrainingStore::open(db_of_.at(o.model));
    if (!sink) return sink.failure();
    return train_model(*game_, o, **sink, progress);
  }

  TrainReport train(const TrainOptions& o) {
    auto report = run(o);
    EXPECT_TRUE(report.ok()) << report.error();
    return report.ok() ? *report : TrainReport{};
  }

  QTable table_of(const std::string& url, const std::string& model) {
    QTable table;
    auto models = store::ModelLibrary::open(url);
    EXPECT_TRUE(models.ok()) << models.error();
    if (!models) return table;
    auto info = require_model(**models, model);
    EXPECT_TRUE(info.ok()) << info.error();
    auto loaded = (*models)->load_table(info->id, table);
    EXPECT_TRUE(loaded.ok()) << loaded.error();
    return table;
  }

  std::unique_ptr<Agent> policy(const std::string& url, const std::string& model) {
    AgentOptions agent_options;
    agent_options.models = store::ModelLibrary::at(url);
    auto agent = make_agent(*game_, "model:" + model, agent_options);
    EXPECT_TRUE(agent.ok()) << agent.error();
    return std::move(agent).value();
  }

  testing::ScratchDir dir_{"tabula_training_"};
  std::unique_ptr<DynGame> game_;
  std::map<std::string, std::unique_ptr<testing::TestDatabase>> databases_;
  std::map<std::string, std::string> db_of_;  // model -> its database
};

// The tests of what the database keeps, on both backends.
class TrainingOnBothTest : public TrainingTest,
                           public ::testing::WithParamInterface<store::Backend> {
 protected:
  store::Backend backend() const override { return GetParam(); }
};
INSTANTIATE_TEST_SUITE_P(Backends, TrainingOnBothTest,
                         ::testing::ValuesIn(testing::both_backends()), testing::backend_test_name);

TEST_F(TrainingTest, DefaultSelfPlayLearnsPerfectTicTacToeIn50000Episodes) {
  TrainOptions o = options("ttt", db());
  o.episodes = 50'000;
  const TrainReport report = train(o);
  EXPECT_EQ(report.episodes, 50'000);
  EXPECT_EQ(report.states, 627);  // canonical non-terminal positions reachable in self-play
  auto greedy = policy(db(), "ttt");

  // Never loses in either seat against any opponent: every reply sequence tried.
  auto exhaustive = play_exhaustive(*game_, *greedy);
  ASSERT_TRUE(exhaustive.ok()) << exhaustive.error();
  EXPECT_EQ(exhaustive->first.loss, 0);
  EXPECT_EQ(exhaustive->second.loss, 0);
  EXPECT_GT(exhaustive->first.total(), 0);
  EXPECT_GT(exhaustive->second.total(), 0);

  // Optimal in at least 99% of the 4,520 reachable non-terminal positions.
  auto optimality = measure_optimality(*game_, *greedy);
  ASSERT_TRUE(optimality.ok()) << optimality.error();
  EXPECT_EQ(optimality->positions, 4520);
  EXPECT_GE(optimality->fraction(), 0.99);

  // Against uniform random, 10,000 games per seat.
  auto random = make_agent(*game_, "random");
  ASSERT_TRUE(random.ok());
  const MatchResult match = play_match(*game_, *greedy, **random, 10'000, 7);
  EXPECT_EQ(match.first.loss, 0);
  EXPECT_EQ(match.second.loss, 0);
  EXPECT_GE(match.first.win, 9'500);
  EXPECT_GE(match.second.win, 7'500);
}

TEST_F(TrainingTest, TwoMergedThreadsLearnPerfectTicTacToeToo) {
  TrainOptions o = options("ttt2", db());
  o.episodes = 50'000;
  o.threads = 2;
  train(o);
  auto greedy = policy(db(), "ttt2");
  auto exhaustive = play_exhaustive(*game_, *greedy);
  ASSERT_TRUE(exhaustive.ok()) << exhaustive.error();
  EXPECT_EQ(exhaustive->first.loss + exhaustive->second.loss, 0);
  auto optimality = measure_optimality(*game_, *greedy);
  ASSERT_TRUE(optimality.ok()) << optimality.error();
  EXPECT_GE(optimality->fraction(), 0.99);
}

TEST_F(TrainingTest, TrainingAgainstRandomLearnsToExploitIt) {
  TrainOptions o = options("exploit", db());
  o.episodes = 50'000;
  o.opponent = "random";
  o.learner.omega = 0.6;       // the opponent makes the environment stochastic: average
  o.learner.loss_weight = 10;  // and never risk a loss for a win (training.h)
  train(o);
  auto greedy = policy(db(), "exploit");
  auto random = make_agent(*game_, "random");
  ASSERT_TRUE(random.ok());
  const MatchResult match = play_match(*game_, *greedy, **random, 10'000, 11);
  EXPECT_EQ(match.first.loss, 0);
  EXPECT_EQ(match.second.loss, 0);
  EXPECT_GE(match.first.win, 9'900);   // best possible without losing: about 99.5%
  EXPECT_GE(match.second.win, 9'000);  // about 91.6%
}

TEST_F(TrainingTest, SameSeedGivesTheSameTableBitForBit) {
  for (int threads : {1, 2}) {
    TrainOptions a = options("a", db("a.db")), b = options("b", db("b.db"));
    a.episodes = b.episodes = 20'000;
    a.threads = b.threads = threads;
    train(a);
    train(b);
    EXPECT_TRUE(table_of(db("a.db"), "a").same_values(table_of(db("b.db"), "b"))) << threads;
    fs::remove(db("a.db"));
    fs::remove(db("b.db"));
  }
}

TEST_F(TrainingTest, OneThreadRunDoesNotDependOnItsCheckpoints) {
  TrainOptions a = options("a", db("a.db")), b = options("b", db("b.db"));
  a.episodes = b.episodes = 20'000;
  b.checkpoint_every = 777;  // rounds of 777 episodes instead of 4,096
  train(a);
  train(b);
  EXPECT_TRUE(table_of(db("a.db"), "a").same_values(table_of(db("b.db"), "b")));
}

TEST_P(TrainingOnBothTest, ResumedRunEqualsTheUninterruptedRun) {
  TrainOptions whole = options("whole", db("whole.db"));
  whole.episodes = 30'720;
  whole.checkpoint_every = 5'000;
  whole.checkpoint_seconds = 0;  // by episodes only: the second checkpoint is at 10,000
  train(whole);

  // The same run stopped after its second checkpoint (as SIGINT does), then the
  // same command again.
  TrainOptions cut = options("cut", db("cut.db"));
  cut.episodes = whole.episodes;
  cut.checkpoint_every = whole.checkpoint_every;
  cut.checkpoint_seconds = 0;
  std::atomic<bool> stop{false};
  cut.stop = &stop;
  int checkpoints = 0;
  auto first = run(cut, [&](const TrainProgress& p) {
    if (p.checkpoint && ++checkpoints == 2) stop = true;
  });
  ASSERT_TRUE(first.ok()) << first.error();
  EXPECT_TRUE(first->interrupted);
  EXPECT_LT(first->episodes, whole.episodes);
  stop = false;
  auto second = run(cut);
  ASSERT_TRUE(second.ok()) << second.error();
  EXPECT_TRUE(second->resumed);
  EXPECT_EQ(second->episodes_before, first->episodes);
  EXPECT_EQ(second->episodes, whole.episodes);
  EXPECT_TRUE(table_of(db("whole.db"), "whole").same_values(table_of(db("cut.db"), "cut")));
}

TEST_P(TrainingOnBothTest, SaveAndLoadRoundTripTheTableExactly) {
  // Awkward values: tiny, huge, negative zero-adjacent, long visit counts.
  QTable table;
  Rng rng(1);
  for (int r = 0; r < 3000; ++r) {
    std::string key(1 + r % 13, '\0');
    for (char& c : key) c = static_cast<char>(rng.below(256));
    key += std::to_string(r);
    std::vector<QEntry> entries;
    for (Move m = 0; m < 1 + r % 9; ++m) {
      entries.push_back({m * 3, static_cast<std::int64_t>(rng.next() >> 2),
                         (rng.uniform() - 0.5) * std::pow(10.0, static_cast<double>(r % 40) - 20)});
    }
    table.insert_entries(key, rng.next(), entries);
  }
  auto sink = store::TrainingStore::open(db());
  ASSERT_TRUE(sink.ok()) << sink.error();
  auto model = (*sink)->create_model("m", "tictactoe", "{}", "{}");
  ASSERT_TRUE(model.ok()) << model.error();
  table.mark_all_dirty();
  Checkpoint c;
  c.model_id = model->id;
  c.episodes = 1;
  ASSERT_TRUE((*sink)->save_checkpoint(c, table).ok());
  EXPECT_TRUE(table.dirty_rows().empty());
  QTable loaded;
  ASSERT_TRUE((*sink)->models()->load_table(model->id, loaded).ok());
  EXPECT_TRUE(loaded.same_values(table));
  EXPECT_EQ(loaded.num_entries(), table.num_entries());

  // Through both export formats and back.
  for (ModelFormat format : {ModelFormat::kJson, ModelFormat::kCsv}) {
    auto info = require_model(*(*sink)->models(), "m");
    ASSERT_TRUE(info.ok());
    auto imported = import_model_text(export_model(*info, loaded, format), "export");
    ASSERT_TRUE(imported.ok()) << imported.error();
    EXPECT_TRUE(imported->table.same_values(table));
    EXPECT_EQ(imported->model.name, "m");
    EXPECT_EQ(imported->model.episodes, 1);
  }
}

// Found by model_file_fuzz (tests/fuzz/crashes/model_file_fuzz/episodes-2e98):
// a count that is no int64 was converted, undefined behaviour; now an error.
TEST(ModelImport, CountsThatAreNoWholeNumberInRangeAreErrors) {
  const std::string header = "# tabula_model 1 {\"game\":\"tictactoe\",\"game_params\":{},";
  for (const std::string episodes : {"2e98", "1.5", "-3", "9223372036854775808"}) {
    auto imported = import_model_text(
        header + "\"name\":\"x\",\"episodes\":" + episodes + "}\nstate,hash,move,q,visits\n",
        "bad.csv");
    ASSERT_FALSE(imported.ok()) << episodes;
    EXPECT_NE(imported.error().find("episodes must be a whole number"), std::string::npos)
        << imported.error();
  }
  auto fine = import_model_text(
      header + "\"name\":\"x\",\"episodes\":9223372036854775807}\nstate,hash,move,q,visits\n",
      "ok.csv");
  ASSERT_TRUE(fine.ok()) << fine.error();
  EXPECT_EQ(fine->model.episodes, 9223372036854775807);
}

TEST_P(TrainingOnBothTest, LearnedModelAnswersInTheStatesOwnFrame) {
  TrainOptions o = options("ttt", db());
  o.episodes = 20'000;
  train(o);
  auto model = load_model(*store::ModelLibrary::at(db()), "ttt", *game_);
  ASSERT_TRUE(model.ok()) << model.error();
  auto solver = game_->make_solver();
  ASSERT_TRUE(solver.ok());
  // X to move wins at once (differently oriented boards, so the canonical
  // transform is exercised).
  for (const char* text : {"XX./OO./...", "..X/.OX/.O.", "O../O../XX."}) {
    auto state = game_->parse_state(text);
    ASSERT_TRUE(state.ok()) << state.error();
    EXPECT_TRUE((*model)->knows(**state));
    const auto values = (*model)->move_values(**state);
    EXPECT_EQ(values.size(), game_->legal_moves(**state).size());
    const Move greedy = (*model)->greedy_move(**state);
    EXPECT_EQ((*solver)->value(**state), 1);
    const auto best = (*solver)->optimal_moves(**state);
    EXPECT_NE(std::find(best.begin(), best.end(), greedy), best.end()) << text;
    for (const MoveValue& v : values) {
      if (v.move == greedy) {
        EXPECT_DOUBLE_EQ(v.q, 1.0) << text;  // an immediate win pays 1
      }
    }
  }
}

TEST_P(TrainingOnBothTest, AModelOnlyResumesWithTheSameGame) {
  TrainOptions o = options("ttt", db());
  o.episodes = 1'000;
  train(o);
  ASSERT_TRUE(database().exec("UPDATE models SET game_params = '{\"size\":\"4\"}'"));
  o.episodes = 2'000;
  auto resumed = run(o);
  ASSERT_FALSE(resumed.ok());
  EXPECT_NE(resumed.error().find("game parameters"), std::string::npos) << resumed.error();
  EXPECT_FALSE(load_model(*store::ModelLibrary::at(db()), "ttt", *game_).ok());
}

TEST_P(TrainingOnBothTest, BadOptionsAreRejectedBeforeAnythingIsWritten) {
  TrainOptions o = options("x", db());
  o.learner.alpha = 0;
  auto report = run(o);
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.error().find("--alpha"), std::string::npos);
  o = options("x", db());
  o.opponent = "nobody";
  report = run(o);
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.error().find("unknown opponent 'nobody'"), std::string::npos) << report.error();
  EXPECT_EQ(database().query("SELECT count(*) FROM models"), "0");
}

}  // namespace
}  // namespace tabula
