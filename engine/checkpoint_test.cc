// Checkpoints of train_model (engine/training.h): by wall time by default, by
// episodes on request, and each one writing only the Q-table rows changed since
// the previous one. Ground truth: the clock, the episode counts, and SQLite's own
// count of the rows a transaction changed (sqlite3_total_changes64).
#include <sqlite3.h>

#include <gtest/gtest.h>

#include <chrono>
#include <vector>

#include "engine/registry.h"
#include "engine/store.h"
#include "engine/training.h"
#include "tests/scratch_dir.h"

namespace tabula {
namespace {

using Clock = std::chrono::steady_clock;

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto made = make_game("tictactoe");
    ASSERT_TRUE(made.ok()) << made.error();
    game_ = std::move(made).value();
  }

  TrainOptions options(const std::string& name) const {
    TrainOptions o;
    o.db_path = dir_.file(name + ".db");
    o.model = name;
    return o;
  }

  // The run's checkpoints: the episodes and the time (since the start) of each
  // one before the last (the last is the one at the end of the run).
  struct Saved {
    std::int64_t episodes;
    double seconds;
  };
  std::vector<Saved> checkpoints_of(const TrainOptions& o) {
    std::vector<Saved> saved;
    const auto start = Clock::now();
    auto report = train_model(*game_, o, [&](const TrainProgress& p) {
      if (p.checkpoint) {
        saved.push_back({p.episodes, std::chrono::duration<double>(Clock::now() - start).count()});
      }
    });
    EXPECT_TRUE(report.ok()) << report.error();
    EXPECT_FALSE(saved.empty());
    EXPECT_EQ(saved.back().episodes, o.episodes);
    saved.pop_back();
    return saved;
  }

  testing::ScratchDir dir_{"tabula_checkpoint_"};
  std::unique_ptr<DynGame> game_;
};

TEST_F(CheckpointTest, ByDefaultCheckpointsComeEveryCheckpointSecondsOfWallTime) {
  TrainOptions o = options("timed");
  EXPECT_EQ(o.checkpoint_seconds, 2.0);
  EXPECT_EQ(o.checkpoint_every, 0);
  o.checkpoint_seconds = 0.03;
  o.episodes = 1'000'000;  // 0.25 s to 1.5 s, as fast as the machine is (and its load)
  const std::vector<Saved> saved = checkpoints_of(o);
  ASSERT_GE(saved.size(), 3u);
  double previous = 0;
  for (const Saved& s : saved) {
    // Never sooner than the interval after the previous one (the time of a
    // checkpoint is measured after it was written, so the gap is at least that).
    EXPECT_GE(s.seconds - previous, o.checkpoint_seconds - 1e-3) << s.episodes;
    EXPECT_EQ(s.episodes % DynTrainer::kRoundEpisodes, 0) << "at the end of a round";
    previous = s.seconds;
  }
}

TEST_F(CheckpointTest, CheckpointEveryCountsEpisodesWhenTimeIsOff) {
  TrainOptions o = options("counted");
  o.checkpoint_seconds = 0;
  o.checkpoint_every = 3'000;
  o.episodes = 20'000;
  std::vector<std::int64_t> episodes;
  for (const Saved& s : checkpoints_of(o)) episodes.push_back(s.episodes);
  EXPECT_EQ(episodes, (std::vector<std::int64_t>{3'000, 6'000, 9'000, 12'000, 15'000, 18'000}));
}

TEST_F(CheckpointTest, NeitherIntervalMeansOneCheckpointAtTheEnd) {
  TrainOptions o = options("once");
  o.checkpoint_seconds = 0;
  o.episodes = 50'000;
  EXPECT_TRUE(checkpoints_of(o).empty());
}

TEST_F(CheckpointTest, BadIntervalsAreRejected) {
  TrainOptions o = options("bad");
  o.checkpoint_seconds = -1;
  EXPECT_TRUE(check_train_options(o).has_value());
  o.checkpoint_seconds = 1;
  o.checkpoint_every = -5;
  EXPECT_TRUE(check_train_options(o).has_value());
}

// Rows of `table` with keys "0".."n-1", two entries each.
QTable table_of_rows(int n) {
  QTable table;
  for (int r = 0; r < n; ++r) {
    const std::string key = std::to_string(r);
    const QEntry entries[] = {{0, 1, 0.5}, {1, 2, -0.25}};
    table.insert_entries(key, static_cast<std::uint64_t>(r) * 0x9E3779B97F4A7C15ULL, entries);
  }
  return table;
}

TEST_F(CheckpointTest, ACheckpointWritesOnlyTheRowsChangedSinceThePreviousOne) {
  auto store = Store::open(dir_.file("dirty.db"), sql::Database::Access::kWrite);
  ASSERT_TRUE(store.ok()) << store.error();
  auto model = (*store)->create_model("m", "tictactoe", "{}", "{}");
  ASSERT_TRUE(model.ok()) << model.error();
  QTable table = table_of_rows(1000);
  sqlite3* db = (*store)->database().handle();
  Checkpoint c;
  c.model_id = model->id;
  const auto rows_written = [&] {
    const sqlite3_int64 before = sqlite3_total_changes64(db);
    EXPECT_TRUE((*store)->save_checkpoint(c, table).ok());
    EXPECT_TRUE(table.dirty_rows().empty());
    return sqlite3_total_changes64(db) - before - 1;  // and the models row
  };
  table.mark_all_dirty();
  EXPECT_EQ(rows_written(), 2000);  // every entry, the first time
  EXPECT_EQ(rows_written(), 0);     // nothing changed since

  // Three states learned something: only their six entries are written.
  for (int r : {7, 500, 999}) {
    table.row(r)[1].q += 1;
    ++table.row(r)[1].visits;
    table.mark_dirty(r);
  }
  EXPECT_EQ(rows_written(), 6);
  QTable loaded;
  ASSERT_TRUE((*store)->load_table(model->id, loaded).ok());
  EXPECT_TRUE(loaded.same_values(table));  // and they are the new values
}

}  // namespace
}  // namespace tabula
