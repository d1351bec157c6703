// A small neural network as a learned value function, the alternative to the
// n-tuple network (engine/ntuple.h) that issue 27 measures against it. Its
// input is the game's cell encoding (engine/features.h) one-hot: one input per
// (cell, value), so the first layer is the sum of one weight column per cell
// plus a bias, which a search keeps along its path by subtracting the column
// of a changed cell's old value and adding its new one, as NNUE keeps its
// accumulator (Y. Nasu, "Efficiently updatable neural-network-based evaluation
// functions for computer shogi", 2018). Then two small dense layers with
// clipped ReLU (NNUE's activation: min(max(x, 0), 1)) and a tanh output, the
// value in (-1, 1) for the player to move, as NTupleNetwork::value.
//
//   inputs (sum of cardinalities) -> kHidden1 -> kHidden2 -> 1
//
// The dense part and the backpropagation use Eigen (engine/mlp.cc). Weights
// are float32, one flat array (the layers' order below), and serialize()
// writes them bit for bit after a magic of its own, so the store's loader
// (engine/model.cc) tells an MLP's weights from an n-tuple network's.
//
// A fresh network has small random hidden weights (a fixed seed: the same
// network every time) and a zero output layer, so it values every position 0,
// as an empty n-tuple network does; self-play teaches it everything else.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/result.h"

namespace tabula {

class Mlp {
 public:
  static constexpr int kHidden1 = 64;
  static constexpr int kHidden2 = 32;

  // An error when there is no cell, a cardinality is outside 1..256, or there
  // are more cells than kMaxCells (engine/ntuple.h).
  static Result<Mlp> create(std::vector<int> cardinality, std::uint64_t seed = 1);

  const std::vector<int>& cardinality() const { return cardinality_; }
  int num_cells() const { return static_cast<int>(cardinality_.size()); }
  int num_inputs() const { return static_cast<int>(cell_first_.back()); }
  std::size_t num_weights() const { return weights_.size(); }

  // The value in (-1, 1) of a position encoded as `cells` (num_cells() values).
  double value(const std::uint8_t* cells) const;

  // --- the search path (engine/accumulator.h): the first layer's sums ---
  using Accumulation = float;
  static constexpr int accumulation_size() { return kHidden1; }
  // `out` (kHidden1 floats): the bias plus the column of each cell's value.
  void accumulate(const std::uint8_t* cells, float* out) const;
  // `sums` of a position whose cell `cell` went from `from` to `to`; cells
  // past the network's are no change (a game may encode more cells than an
  // older network reads).
  void change(float* sums, int cell, int from, int to) const {
    if (cell >= num_cells()) return;
    const float* old_column = column(cell, from);
    const float* new_column = column(cell, to);
    for (int i = 0; i < kHidden1; ++i) sums[i] += new_column[i] - old_column[i];
  }
  // The value of the position whose first-layer sums are `sums`.
  double accumulated_value(const float* sums) const;

  // --- the value learner (engine/value_learner.h): a position is its cells ---
  using Feature = std::uint8_t;
  int num_features() const { return num_cells(); }
  void features(const std::uint8_t* cells, Feature* out) const;
  double value_at(const Feature* cells) const { return value(cells); }
  // Moves every weight by `step` times the value's gradient with respect to
  // it at `cells` (backpropagation; `value` is unused, the network computes
  // its own): a TD step of size alpha * error is step = alpha * error.
  void learn(const Feature* cells, double value, double step) {
    (void)value;
    add_gradient(cells, static_cast<float>(step));
  }
  void add_gradient(const std::uint8_t* cells, float scale);

  std::span<const float> weights() const { return weights_; }
  std::span<float> weights() { return weights_; }

  // Cardinalities and weights as bytes (little-endian, float32 bit patterns),
  // and back; deserialize names what is wrong with damaged bytes.
  std::string serialize() const;
  static Result<Mlp> deserialize(std::string_view bytes);
  // True when `bytes` start as serialize()'s do (an MLP, not an n-tuple network).
  static bool is_mlp(std::string_view bytes);

 private:
  Mlp() = default;
  const float* column(int cell, int value) const {
    return weights_.data() + (cell_first_[cell] + static_cast<std::uint32_t>(value)) * kHidden1;
  }
  float* column(int cell, int value) {
    return weights_.data() + (cell_first_[cell] + static_cast<std::uint32_t>(value)) * kHidden1;
  }
  // Offsets of each layer in weights_: W1 (kHidden1 x inputs, column-major),
  // b1, W2 (kHidden2 x kHidden1, column-major), b2, w3 (kHidden2), b3.
  std::size_t b1() const { return static_cast<std::size_t>(num_inputs()) * kHidden1; }
  std::size_t w2() const { return b1() + kHidden1; }
  std::size_t b2() const { return w2() + std::size_t{kHidden2} * kHidden1; }
  std::size_t w3() const { return b2() + kHidden2; }
  std::size_t b3() const { return w3() + kHidden2; }

  std::vector<int> cardinality_;
  std::vector<std::uint32_t> cell_first_;  // first input of each cell; the last: inputs
  std::vector<float> weights_;
};

}  // namespace tabula
