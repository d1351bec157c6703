// Value iteration on a tiny model solved by hand.
//
//          safe: p=1, r=0            safe: p=1, r=1
//   [0] ----------------------> [1] ----------------> (end)
//    |  ^                        |  ^
//    |  | risky: p=1/2, r=0      |  | wait: p=1, r=0
//    +--+                        +--+
//    risky: p=1/2 -> (end), r=2
//
// V(1) = max(1, gamma V(1)) = 1. V(0) = max(gamma V(1), 1 + gamma/2 V(0)).
// With gamma = 0.9: safe gives 0.9, risky gives V = 1 / (1 - 0.45) = 20/11, so
// V(0) = 20/11, Q(0, safe) = 0.9, Q(0, risky) = 20/11, Q(1, wait) = 0.9.
// With gamma = 0.5: safe gives 0.5, risky 1 / (1 - 0.25) = 4/3.
// With gamma = 1: risky gives V = 2 (play risky until it ends).
#include "engine/value_iteration.h"

#include <gtest/gtest.h>

#include <cmath>

namespace tabula {
namespace {

struct TinyModel {
  using State = int;
  using Moves = MoveList<2>;
  static constexpr Move kSafe = 0, kRisky = 1, kWait = 1;
  double risky_probability = 0.5;  // chance that risky ends the episode
  bool list_state_one = true;

  std::vector<State> states() const {
    if (!list_state_one) return {0};
    return {0, 1};
  }
  void legal_moves(const State&, Moves& out) const {
    out.clear();
    out.push_back(0);
    out.push_back(1);
  }
  std::string key(const State& s) const { return std::to_string(s); }
  std::vector<Transition<State>> transitions(const State& s, Move move) const {
    if (s == 0 && move == kSafe) return {{1.0, 1, 0.0, false}};
    if (s == 0) return {{risky_probability, 0, 2.0, true}, {0.5, 0, 0.0, false}};
    if (move == kSafe) return {{1.0, 0, 1.0, true}};
    return {{1.0, 1, 0.0, false}};
  }
};
static_assert(FiniteModel<TinyModel>);

TEST(ValueIteration, TinyModelMatchesTheHandSolution) {
  TinyModel model;
  auto solution = value_iteration(model, {.gamma = 0.9, .tolerance = 1e-12});
  ASSERT_TRUE(solution.ok()) << solution.error();
  EXPECT_EQ(solution->num_states(), 2u);
  EXPECT_NEAR(solution->value(model, 0), 20.0 / 11.0, 1e-11);
  EXPECT_NEAR(solution->value(model, 1), 1.0, 1e-11);
  EXPECT_NEAR(solution->q(model, 0, TinyModel::kSafe), 0.9, 1e-11);
  EXPECT_NEAR(solution->q(model, 0, TinyModel::kRisky), 20.0 / 11.0, 1e-11);
  EXPECT_NEAR(solution->q(model, 1, TinyModel::kWait), 0.9, 1e-11);
  EXPECT_EQ(solution->optimal_moves(model, 0), std::vector<Move>{TinyModel::kRisky});
  EXPECT_EQ(solution->optimal_moves(model, 1), std::vector<Move>{TinyModel::kSafe});
  EXPECT_NEAR(solution->max_abs_q(), 20.0 / 11.0, 1e-11);
}

TEST(ValueIteration, ToleranceBoundsTheError) {
  TinyModel model;
  for (double tolerance : {1e-2, 1e-4, 1e-8}) {
    auto solution = value_iteration(model, {.gamma = 0.5, .tolerance = tolerance});
    ASSERT_TRUE(solution.ok()) << solution.error();
    EXPECT_NEAR(solution->value(model, 0), 4.0 / 3.0, tolerance);
    EXPECT_GT(solution->sweeps(), 1);
  }
  auto coarse = value_iteration(model, {.gamma = 0.5, .tolerance = 1e-2});
  auto fine = value_iteration(model, {.gamma = 0.5, .tolerance = 1e-8});
  EXPECT_LT(coarse->sweeps(), fine->sweeps());
}

TEST(ValueIteration, UndiscountedEpisodicModel) {
  TinyModel model;
  auto solution = value_iteration(model, {.gamma = 1.0, .tolerance = 1e-10});
  ASSERT_TRUE(solution.ok()) << solution.error();
  EXPECT_NEAR(solution->value(model, 0), 2.0, 1e-8);
  EXPECT_NEAR(solution->value(model, 1), 1.0, 1e-12);
}

// Policies measured with the model: always safe takes 2 actions from state 0;
// risky at 0 ends with probability 1/2 per try, so 1 + 1/2 + 1/4 + ... = 2
// actions in expectation, worth V = 1 + 0.45 V = 20/11 at gamma 0.9; waiting in
// state 1 forever never ends.
TEST(ValueIteration, PolicyEvaluationGivesReturnsAndExpectedSteps) {
  TinyModel model;
  auto safe = evaluate_policy(
      model, [](int) { return TinyModel::kSafe; }, 0.9, 1000);
  ASSERT_TRUE(safe.ok()) << safe.error();
  EXPECT_NEAR(safe->value[0], 0.9, 1e-9);
  EXPECT_NEAR(safe->value[1], 1.0, 1e-9);
  EXPECT_NEAR(safe->steps[0], 2.0, 1e-9);
  EXPECT_NEAR(safe->steps[1], 1.0, 1e-9);
  auto risky = evaluate_policy(
      model, [](int s) { return s == 0 ? TinyModel::kRisky : TinyModel::kSafe; }, 0.9, 1000);
  EXPECT_NEAR(risky->value[0], 20.0 / 11.0, 1e-9);
  EXPECT_NEAR(risky->steps[0], 2.0, 1e-9);
  auto wait = evaluate_policy(
      model, [](int s) { return s == 0 ? TinyModel::kSafe : TinyModel::kWait; }, 0.9, 1000);
  EXPECT_EQ(wait->value[1], 0.0);
  EXPECT_TRUE(std::isinf(wait->steps[0]));
  EXPECT_TRUE(std::isinf(wait->steps[1]));
}

TEST(ValueIteration, BadModelsAreErrors) {
  TinyModel unlisted;
  unlisted.list_state_one = false;
  auto a = value_iteration(unlisted, {});
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().find("does not list"), std::string::npos);

  TinyModel leaky;
  leaky.risky_probability = 0.4;
  auto b = value_iteration(leaky, {});
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().find("sum to 0.9"), std::string::npos) << b.error();

  TinyModel model;
  auto c = value_iteration(model, {.gamma = 0.999, .tolerance = 1e-12, .max_sweeps = 5});
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().find("did not converge in 5 sweeps"), std::string::npos);
}

}  // namespace
}  // namespace tabula
