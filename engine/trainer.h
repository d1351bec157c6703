// The learner as the run-time tools see it: hyper-parameters, and DynTrainer,
// the type-erased face of the parallel Q-learner (engine/training_impl.h) that
// DynGame::make_trainer builds for a concrete game. The store and the training
// loop (engine/training.cc) drive it round by round; it knows nothing of SQLite.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>

#include "engine/qtable.h"

namespace tabula {

enum class EpsilonSchedule { kConstant, kLinear, kExponential };

// Hyper-parameters. The defaults learn tic-tac-toe to perfect play in a few
// thousand self-play episodes (docs in README.md, "Training"):
//  - alpha 1: the rules are deterministic, so the one-step target is exact once
//    the successor's values are; averaging (alpha < 1) only slows that down.
//    Stochastic settings (a random opponent, slippery grids) want omega > 0.
//  - gamma 0.9: a win sooner is worth more, which also makes the greedy policy
//    finish games instead of wandering (and beats weak opponents more often).
//  - epsilon from 1 down to 0.1 linearly: Q-learning is off-policy, so heavy
//    exploration costs nothing in the learned values and reaches every position.
struct LearnerParams {
  double alpha = 1.0;  // constant step size (when omega == 0)
  double omega = 0.0;  // > 0: step size 1/n(s,a)^omega instead of alpha
  double gamma = 0.9;
  double epsilon = 1.0;
  double epsilon_min = 0.1;
  EpsilonSchedule schedule = EpsilonSchedule::kLinear;
  double lambda = 0.0;    // > 0: Q(lambda) backup at the end of each episode
  int max_steps = 10000;  // learner moves per episode (ends one-player games that loop)
  // Negative rewards count loss_weight times in the targets (risk aversion). The
  // expected result is what Q-learning maximizes, and against a random opponent
  // that accepts a few losses for more wins (tic-tac-toe as O: 93.3% wins, 0.55%
  // losses); weighting losses makes the learner give up wins rather than risk
  // one (tic-tac-toe with weight 10: no losses; README.md, "Training").
  double loss_weight = 1.0;
};

// Exploration rate of episode `episode` of a run whose schedule spans `horizon`
// episodes: constant, or decaying linearly or exponentially from epsilon to
// epsilon_min at `horizon`, then staying there.
inline double epsilon_at(const LearnerParams& p, std::int64_t episode, std::int64_t horizon) {
  if (p.schedule == EpsilonSchedule::kConstant || horizon <= 0) return p.epsilon;
  const double progress =
      std::min(1.0, static_cast<double>(episode) / static_cast<double>(horizon));
  if (p.schedule == EpsilonSchedule::kLinear)
    return p.epsilon + (p.epsilon_min - p.epsilon) * progress;
  if (p.epsilon <= 0 || p.epsilon_min <= 0) return p.epsilon_min;
  return p.epsilon * std::pow(p.epsilon_min / p.epsilon, progress);
}

enum class OpponentKind { kSelf, kRandom, kMinimax, kModel };

struct TrainerConfig {
  LearnerParams params;
  std::uint64_t seed = 1;
  int threads = 1;
  std::int64_t horizon = 0;  // episodes over which epsilon decays
  OpponentKind opponent = OpponentKind::kSelf;
  std::shared_ptr<const QTable> opponent_table;  // kModel: the opponent's greedy policy
  const std::atomic<bool>* stop = nullptr;       // ends a round early when set
};

// What a round of episodes did (the per-checkpoint metrics are sums of these).
struct RoundStats {
  std::int64_t episodes = 0;
  std::int64_t plies = 0;
  double outcome = 0.0;  // sum of EpisodeStats::outcome
};

class DynTrainer {
 public:
  // Episodes per worker thread per round with several threads: workers learn on
  // private copies of the table for a round and are then merged
  // (training_impl.h). One thread learns on the table itself and may be run in
  // rounds of any size.
  static constexpr std::int64_t kRoundEpisodes = 4096;

  virtual ~DynTrainer() = default;
  // Runs the episodes [first_episode, first_episode + count) into `table`. Each
  // episode's random stream depends only on (seed, episode number), so a run cut
  // at a round boundary and resumed there equals the uninterrupted run (with
  // several threads, rounds must also start at multiples of the round size).
  virtual RoundStats run_round(QTable& table, std::int64_t first_episode, std::int64_t count) = 0;
};

}  // namespace tabula
