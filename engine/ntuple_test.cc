// The n-tuple network and its self-play TD(lambda) learner, on a game defined
// here whose values are known in closed form: the subtraction game (take 1, 2
// or 3 counters; whoever takes the last one wins). A pile of n is lost for the
// player to move iff n % 4 == 0 (Berlekamp, Conway & Guy, "Winning Ways", ch. 2).
// Ground truth for the learner: the sign of V(n) must match that rule for
// every pile, from self-play alone.
#include "engine/ntuple.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <string>

#include "engine/features.h"
#include "engine/subtraction_learning.h"

namespace tabula {
namespace {

using testing::Subtraction;

static_assert(HasFeatures<Subtraction>);

NTupleNetwork train(int games, int threads, std::uint64_t seed = 7) {
  auto net = NTupleNetwork::create(Subtraction(testing::kSubtractionStart).ntuple_layout());
  EXPECT_TRUE(net.ok());
  return testing::train_on_subtraction(std::move(net).value(), 0.1, games, threads, seed);
}

TEST(NTupleLearner, LearnsWhichPilesAreLostFromSelfPlayAlone) {
  testing::expect_lost_piles_known(train(4000, 1));
}

TEST(NTupleLearner, SameSeedAndThreadsGiveTheSameWeightsBitForBit) {
  EXPECT_EQ(train(400, 2).serialize(), train(400, 2).serialize());
  EXPECT_NE(train(400, 2, 7).serialize(), train(400, 2, 8).serialize());
}

TEST(NTupleNetwork, FitsATargetFunctionBySupervisedSteps) {
  // Three cells of 4 values, tuples over pairs; target tanh(0.3 (a - b) + 0.1 c).
  auto net = NTupleNetwork::create({{4, 4, 4}, {{0, 1}, {1, 2}, {0, 2}}});
  ASSERT_TRUE(net.ok()) << net.error();
  const auto target = [](const std::uint8_t* c) {
    return std::tanh(0.3 * (c[0] - c[1]) + 0.1 * c[2]);
  };
  std::uint32_t idx[3];
  Rng rng(3);
  for (int step = 0; step < 20000; ++step) {
    const std::uint8_t cells[3] = {static_cast<std::uint8_t>(rng.below(4)),
                                   static_cast<std::uint8_t>(rng.below(4)),
                                   static_cast<std::uint8_t>(rng.below(4))};
    net->indices(cells, idx);
    const double v = net->value_at(idx);
    net->add(idx, static_cast<float>(0.05 * (target(cells) - v) * (1 - v * v)));
  }
  for (std::uint8_t a = 0; a < 4; ++a)
    for (std::uint8_t b = 0; b < 4; ++b)
      for (std::uint8_t c = 0; c < 4; ++c) {
        const std::uint8_t cells[3] = {a, b, c};
        EXPECT_NEAR(net->value(cells), target(cells), 0.02);
      }
}

TEST(NTupleNetwork, SerializeRoundTripsBitForBit) {
  auto net = NTupleNetwork::create({{5, 5, 13}, {{0, 1}, {2}}});
  ASSERT_TRUE(net.ok());
  Rng rng(11);
  for (float& w : net->weights()) w = static_cast<float>(rng.uniform() * 2 - 1) * 1e-3f;
  net->weights()[3] = -0.0f;  // a sign bit that == would not see
  const std::string bytes = net->serialize();
  auto loaded = NTupleNetwork::deserialize(bytes);
  ASSERT_TRUE(loaded.ok()) << loaded.error();
  EXPECT_EQ(loaded->layout(), net->layout());
  ASSERT_EQ(loaded->num_weights(), net->num_weights());
  for (std::size_t i = 0; i < net->num_weights(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint32_t>(loaded->weights()[i]),
              std::bit_cast<std::uint32_t>(net->weights()[i]));
  }
  EXPECT_EQ(loaded->serialize(), bytes);
}

TEST(NTupleNetwork, ChangingACellMovesTheIndicesToThoseOfTheNewCells) {
  // Cells read by several tuples, twice by one, by none, and past the layout
  // (an older network reads a prefix of a game's cells): after each change
  // the updated indices are those computed from scratch.
  auto net = NTupleNetwork::create({{5, 3, 13, 4, 2}, {{0, 1, 3}, {3, 2}, {1}, {0, 3, 0}}});
  ASSERT_TRUE(net.ok());
  const int sizes[6] = {5, 3, 13, 4, 2, 7};
  std::uint8_t cells[6] = {4, 0, 12, 1, 1, 0};
  std::uint32_t updated[4], fresh[4];
  net->indices(cells, updated);
  Rng rng(5);
  for (int step = 0; step < 1000; ++step) {
    const int cell = static_cast<int>(rng.below(6));
    const auto to = static_cast<std::uint8_t>(rng.below(static_cast<std::uint32_t>(sizes[cell])));
    net->change(updated, cell, cells[cell], to);
    cells[cell] = to;
    net->indices(cells, fresh);
    for (int t = 0; t < 4; ++t)
      ASSERT_EQ(updated[t], fresh[t]) << "step " << step << " tuple " << t;
  }
}

TEST(NTupleNetwork, DamagedBytesAreErrorsThatSayWhat) {
  auto net = NTupleNetwork::create({{3, 3}, {{0, 1}}});
  ASSERT_TRUE(net.ok());
  const std::string bytes = net->serialize();
  auto truncated = NTupleNetwork::deserialize(bytes.substr(0, bytes.size() - 1));
  ASSERT_FALSE(truncated.ok());
  EXPECT_NE(truncated.error().find("bytes of weights"), std::string::npos) << truncated.error();
  EXPECT_FALSE(NTupleNetwork::deserialize("not weights").ok());
  EXPECT_FALSE(NTupleNetwork::create({{3}, {{1}}}).ok());  // a cell outside the layout
}

}  // namespace
}  // namespace tabula
