// The value learner's ground truth for its tests (engine/ntuple_test.cc,
// engine/mlp_test.cc): self-play TD(lambda) of a value network on the
// subtraction game (engine/subtraction_game.h), whose values are known in
// closed form: a pile of n is lost for the player to move iff n % 4 == 0.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>

#include "engine/features.h"
#include "engine/subtraction_game.h"
#include "engine/value_learner.h"

namespace tabula::testing {

inline constexpr int kSubtractionStart = 21;

// `net` (a fresh network of the game's cells) after `games` self-play games
// at step size `alpha`, played in rounds as the training loop plays them.
template <class Net>
Net train_on_subtraction(Net net, double alpha, int games, int threads, std::uint64_t seed) {
  auto game = std::make_shared<const Subtraction>(kSubtractionStart);
  ValueTrainerConfig config;
  config.params.alpha = alpha;
  config.params.epsilon = 0.3;
  config.params.epsilon_min = 0.05;
  config.seed = seed;
  config.threads = threads;
  config.horizon = games;
  ValueTrainerOf<Subtraction, Net> trainer(game, config);
  const std::int64_t round = DynValueTrainerFor<Net>::kRoundGamesPerThread * threads;
  for (std::int64_t done = 0; done < games; done += round) {
    EXPECT_EQ(trainer.run_round(net, done, round).games, round);
  }
  return net;
}

// The sign of V(n) is the closed form's for every pile, by a margin.
template <class Net>
void expect_lost_piles_known(const Net& net) {
  const Subtraction game(kSubtractionStart);
  for (int n = 1; n <= kSubtractionStart; ++n) {
    const double v = network_value(game, net, Pile{n, 0});
    if (n % 4 == 0) {
      EXPECT_LT(v, -0.5) << "pile " << n << " is lost for the mover";
    } else {
      EXPECT_GT(v, 0.5) << "pile " << n << " is won for the mover";
    }
  }
}

}  // namespace tabula::testing
