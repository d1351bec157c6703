// An n-tuple network: a learned value function for positions too many to
// tabulate. The game encodes a position as a row of cells, each a small integer
// (checkers: the contents of each square from the mover's view, plus the piece
// counts); a tuple is a fixed set of cells whose joint contents index a table of
// weights, and the value is tanh of the sum of every tuple's weight. Each tuple
// sees every combination of its cells, so it learns patterns (a man guarded
// from behind, a king on a double corner) without any of them written down.
//
// After W. Bledsoe and I. Browning, "Pattern recognition and reading by machine"
// (1959), as used for Othello by S. Lucas ("Learning to play Othello with n-tuple
// systems", 2008) and for 2048 by M. Szubert and W. Jaskowski ("Temporal
// difference learning of n-tuple networks for the game 2048", 2014).
//
// Game-independent: the layout (cell cardinalities and tuples) comes from the
// game. Weights are float32 and serialize() writes them bit for bit, so a model
// saved and loaded plays exactly as before.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/result.h"

namespace tabula {

struct NTupleLayout {
  std::vector<int> cardinality;          // per cell: it holds 0 .. cardinality - 1
  std::vector<std::vector<int>> tuples;  // the cells of each tuple
  friend bool operator==(const NTupleLayout&, const NTupleLayout&) = default;
};

// True when a network of layout `net` can read positions encoded for `cells`:
// its cells are the first of them, with the same cardinalities (a game that
// adds cells keeps its older networks playable).
inline bool layout_fits(const NTupleLayout& net, const NTupleLayout& cells) {
  return net.cardinality.size() <= cells.cardinality.size() &&
         std::equal(net.cardinality.begin(), net.cardinality.end(), cells.cardinality.begin());
}

// Cells a layout may have (callers keep encodings on the stack).
inline constexpr int kMaxCells = 128;

class NTupleNetwork {
 public:
  // An error when a tuple names a cell outside the layout, is empty, or its
  // table would pass 2^24 weights.
  static Result<NTupleNetwork> create(NTupleLayout layout);

  const NTupleLayout& layout() const { return layout_; }
  int num_cells() const { return static_cast<int>(layout_.cardinality.size()); }
  int num_tuples() const { return static_cast<int>(layout_.tuples.size()); }
  std::size_t num_weights() const { return weights_.size(); }

  // The weight index each tuple reads for `cells` (num_cells() values), into
  // `out` (num_tuples() entries).
  void indices(const std::uint8_t* cells, std::uint32_t* out) const;
  // Moves the `indices` of a position from cell `cell` holding `from` to it
  // holding `to`: each tuple reading the cell moves by (to - from) times its
  // stride there, so an update costs the tuples a change touches, not all of
  // them (the incremental evaluation of engine/accumulator.h). Cells past the
  // layout's are no change (a game may encode more cells than an older
  // network reads: layout_fits).
  void change(std::uint32_t* indices, int cell, int from, int to) const {
    if (cell >= num_cells()) return;
    // Unsigned: a move down wraps, and the sum is exact modulo 2^32.
    const auto delta = static_cast<std::uint32_t>(to - from);
    const std::uint32_t end = cell_first_[cell + 1];  // once: `indices` may alias it
    for (std::uint32_t k = cell_first_[cell]; k < end; ++k)
      indices[cell_tuple_[k]] += delta * cell_stride_[k];
  }
  // The sum of the weights at `indices` (before tanh).
  float sum(const std::uint32_t* indices) const {
    float total = 0;
    for (int t = 0; t < num_tuples(); ++t) total += weights_[indices[t]];
    return total;
  }
  // The value in (-1, 1): tanh of the sum.
  double value(const std::uint8_t* cells) const;
  double value_at(const std::uint32_t* indices) const;
  // Adds `delta` to every weight at `indices`.
  void add(const std::uint32_t* indices, float delta) {
    for (int t = 0; t < num_tuples(); ++t) weights_[indices[t]] += delta;
  }

  // The face the value learner and the search path see of any value network
  // (engine/value_learner.h, engine/accumulator.h; engine/mlp.h has the
  // same): for an n-tuple network both keep a position's indices.
  using Feature = std::uint32_t;
  int num_features() const { return num_tuples(); }
  void features(const std::uint8_t* cells, Feature* out) const { indices(cells, out); }
  // One TD step at `indices` of value `value`: step = alpha * error, through tanh.
  void learn(const Feature* indices, double value, double step) {
    add(indices, static_cast<float>(step * (1 - value * value)));
  }
  using Accumulation = std::uint32_t;
  int accumulation_size() const { return num_tuples(); }
  void accumulate(const std::uint8_t* cells, Accumulation* out) const { indices(cells, out); }
  double accumulated_value(const Accumulation* indices) const { return value_at(indices); }

  std::span<const float> weights() const { return weights_; }
  std::span<float> weights() { return weights_; }

  // Layout and weights as bytes (little-endian, float32 bit patterns), and back;
  // deserialize names what is wrong with damaged bytes.
  std::string serialize() const;
  static Result<NTupleNetwork> deserialize(std::string_view bytes);

 private:
  NTupleNetwork() = default;
  NTupleLayout layout_;
  std::vector<std::uint32_t> offsets_;  // first weight of each tuple
  std::vector<std::uint32_t> strides_;  // per tuple cell, flattened in tuple order
  // The same strides by cell: cell c is read at cell_tuple_[k] with stride
  // cell_stride_[k] for k in [cell_first_[c], cell_first_[c + 1]).
  std::vector<std::uint32_t> cell_first_, cell_tuple_, cell_stride_;
  std::vector<float> weights_;
};

}  // namespace tabula
