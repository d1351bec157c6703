// The small neural network (engine/mlp.h): its backpropagated gradient
// against central finite differences of its own value, its first layer's
// incremental update against the sum from scratch, its bytes, and its
// self-play TD(lambda) learner (engine/value_learner.h) on the subtraction
// game, whose values are known in closed form (a pile of n is lost for the
// mover iff n % 4 == 0; engine/subtraction_game.h), as the n-tuple network's
// learner is tested (engine/ntuple_test.cc).
#include "engine/mlp.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <string>

#include "engine/ntuple.h"
#include "engine/rng.h"
#include "engine/subtraction_learning.h"

namespace tabula {
namespace {

using testing::Subtraction;

// A network whose every weight is random, the output layer included (a fresh
// one's is zero: its gradient would reach only the output layer).
Mlp random_network(std::vector<int> cardinality, std::uint64_t seed) {
  auto net = Mlp::create(std::move(cardinality), seed);
  EXPECT_TRUE(net.ok());
  Rng rng(seed + 100);
  for (float& w : net->weights()) w += static_cast<float>(rng.uniform() - 0.5) * 0.4f;
  return std::move(net).value();
}

TEST(Mlp, BackpropagationIsTheGradientOfTheValue) {
  // For each weight w: add_gradient(cells, s) moves it by s dV/dw; the
  // central difference (V(w + h) - V(w - h)) / 2h is the same derivative
  // measured from the value alone. Checked for every weight the position
  // reaches (its cells' columns, both dense layers, the biases) and for some
  // it does not (their derivative is zero). Skipped where w +- h moves a
  // clipped ReLU across a kink, where the difference is not a derivative.
  const Mlp net = random_network({5, 5, 13, 3}, 3);
  const std::uint8_t cells[4] = {4, 0, 7, 2};
  constexpr float kScale = 1e-3f;
  Mlp stepped = net;
  stepped.add_gradient(cells, kScale);
  int checked = 0, nonzero = 0;
  for (std::size_t i = 0; i < net.num_weights(); ++i) {
    const double analytic = (double{stepped.weights()[i]} - net.weights()[i]) / kScale;
    constexpr float h = 1e-3f;
    Mlp plus = net, minus = net, plus_half = net, minus_half = net;
    plus.weights()[i] += h;
    minus.weights()[i] -= h;
    plus_half.weights()[i] += h / 2;
    minus_half.weights()[i] -= h / 2;
    const double numeric = (plus.value(cells) - minus.value(cells)) / (2 * double{h});
    const double half = (plus_half.value(cells) - minus_half.value(cells)) / double{h};
    if (std::abs(numeric - half) > 1e-3) continue;  // a kink within h
    ++checked;
    if (analytic != 0) ++nonzero;
    EXPECT_NEAR(analytic, numeric, 2e-3 + 0.01 * std::abs(numeric)) << "weight " << i;
  }
  EXPECT_GT(checked, static_cast<int>(net.num_weights()) * 9 / 10);
  EXPECT_GT(nonzero, 4 * Mlp::kHidden1);
}

TEST(Mlp, FirstLayerSumsFollowChangedCells) {
  // Changing cells one at a time (a cell past the network's is no change)
  // keeps the sums those of the cells from scratch, to float rounding.
  const Mlp net = random_network({5, 3, 13, 4}, 5);
  const int sizes[5] = {5, 3, 13, 4, 7};
  std::uint8_t cells[5] = {4, 0, 12, 1, 0};
  float updated[Mlp::kHidden1], fresh[Mlp::kHidden1];
  net.accumulate(cells, updated);
  Rng rng(5);
  for (int step = 0; step < 1000; ++step) {
    const int cell = static_cast<int>(rng.below(5));
    const auto to = static_cast<std::uint8_t>(rng.below(static_cast<std::uint32_t>(sizes[cell])));
    net.change(updated, cell, cells[cell], to);
    cells[cell] = to;
    net.accumulate(cells, fresh);
    for (int i = 0; i < Mlp::kHidden1; ++i) ASSERT_NEAR(updated[i], fresh[i], 1e-4) << step;
    ASSERT_NEAR(net.accumulated_value(updated), net.value(cells), 1e-4);
  }
}

TEST(Mlp, AFreshNetworkValuesEveryPositionZero) {
  auto net = Mlp::create({5, 5});
  ASSERT_TRUE(net.ok());
  const std::uint8_t cells[2] = {3, 1};
  EXPECT_EQ(net->value(cells), 0.0);
  auto again = Mlp::create({5, 5});
  EXPECT_EQ(net->serialize(), again->serialize());  // the same seed, the same weights
}

TEST(Mlp, SerializeRoundTripsBitForBit) {
  Mlp net = random_network({5, 5, 13}, 11);
  net.weights()[3] = -0.0f;  // a sign bit that == would not see
  const std::string bytes = net.serialize();
  EXPECT_TRUE(Mlp::is_mlp(bytes));
  auto loaded = Mlp::deserialize(bytes);
  ASSERT_TRUE(loaded.ok()) << loaded.error();
  EXPECT_EQ(loaded->cardinality(), net.cardinality());
  ASSERT_EQ(loaded->num_weights(), net.num_weights());
  for (std::size_t i = 0; i < net.num_weights(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint32_t>(loaded->weights()[i]),
              std::bit_cast<std::uint32_t>(net.weights()[i]));
  }
  EXPECT_EQ(loaded->serialize(), bytes);
}

TEST(Mlp, DamagedBytesAreErrorsThatSayWhat) {
  auto net = Mlp::create({3, 3});
  ASSERT_TRUE(net.ok());
  const std::string bytes = net->serialize();
  auto truncated = Mlp::deserialize(bytes.substr(0, bytes.size() - 1));
  ASSERT_FALSE(truncated.ok());
  EXPECT_NE(truncated.error().find("bytes of weights"), std::string::npos) << truncated.error();
  auto header = Mlp::deserialize(bytes.substr(0, 10));
  ASSERT_FALSE(header.ok());
  EXPECT_NE(header.error().find("truncated"), std::string::npos) << header.error();
  // An n-tuple network's bytes are not an MLP's, and the other way round.
  auto ntuple = NTupleNetwork::create({{3, 3}, {{0, 1}}});
  ASSERT_TRUE(ntuple.ok());
  EXPECT_FALSE(Mlp::is_mlp(ntuple->serialize()));
  auto not_mlp = Mlp::deserialize(ntuple->serialize());
  ASSERT_FALSE(not_mlp.ok());
  EXPECT_NE(not_mlp.error().find("not a Tabula MLP"), std::string::npos) << not_mlp.error();
  EXPECT_FALSE(NTupleNetwork::deserialize(bytes).ok());
  EXPECT_FALSE(Mlp::create({}).ok());
  EXPECT_FALSE(Mlp::create({3, 0}).ok());
}

Mlp train(int games, int threads, std::uint64_t seed = 7) {
  const Subtraction game(testing::kSubtractionStart);
  auto net = Mlp::create(game.ntuple_layout().cardinality, seed);
  EXPECT_TRUE(net.ok());
  return testing::train_on_subtraction(std::move(net).value(), 0.05, games, threads, seed);
}

TEST(MlpLearner, LearnsWhichPilesAreLostFromSelfPlayAlone) {
  testing::expect_lost_piles_known(train(4000, 1));
}

TEST(MlpLearner, SameSeedAndThreadsGiveTheSameWeightsBitForBit) {
  EXPECT_EQ(train(400, 2).serialize(), train(400, 2).serialize());
  EXPECT_NE(train(400, 2, 7).serialize(), train(400, 2, 8).serialize());
}

}  // namespace
}  // namespace tabula
