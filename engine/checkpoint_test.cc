// Checkpoints of train_model (engine/training.h): by wall time by default, by
// episodes on request (that a checkpoint writes only the rows changed since the
// previous one is store/repositories_test.cc's). Ground truth: the clock and
// the episode counts.
#include <gtest/gtest.h>

#include <chrono>
#include <vector>

#include "engine/registry.h"
#include "engine/training.h"
#include "store/models.h"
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
    auto sink = store::TrainingStore::open(dir_.file(o.model + ".db"));
    EXPECT_TRUE(sink.ok()) << sink.error();
    if (!sink) return saved;
    auto report = train_model(*game_, o, **sink, [&](const TrainProgress& p) {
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

}  // namespace
}  // namespace tabula
