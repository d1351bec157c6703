// Incremental evaluation of a value network: every player's first-layer
// state for the positions along a search path, one ply each, each derived
// from its parent's by the cells the move changed (HasIncrementalFeatures,
// engine/features.h), as NNUE keeps its first layer's accumulator for both
// sides (Y. Nasu, "Efficiently updatable neural-network-based evaluation
// functions for computer shogi", 2018). A move changes a few cells, so a ply
// costs those cells, where encoding a leaf from scratch costs every cell.
//
// The network says what it keeps (its Accumulation, engine/ntuple.h and
// engine/mlp.h): an n-tuple network the weight indices of its tuples (a cell
// read by many tuples, the checkers phase in 18 of 19, costs one addition per
// tuple when it changes, still less than encoding); an MLP its first layer's
// sums (a changed cell costs a column subtracted and one added).
//
// Indices, not a running sum of weights, for the n-tuple network: a leaf's
// value sums the mover's indices' weights in tuple order, as network_value
// does, so it is the same float, bit for bit (a running sum would round
// differently move by move). The MLP's sums are a running sum: their value
// differs from network_value's by float rounding, a few ulps per ply of the
// path (games/checkers/incremental_eval_test.cc bounds it).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "engine/features.h"
#include "engine/ntuple.h"

namespace tabula {

template <HasIncrementalFeatures G, class Net = NTupleNetwork>
class NetworkAccumulator {
 public:
  using State = typename G::State;
  using Accumulation = typename Net::Accumulation;

  // Room for plies 0 .. plies - 1.
  NetworkAccumulator(const G& game, const Net& net, int plies)
      : game_(&game),
        net_(&net),
        size_(net.accumulation_size()),
        states_(plies),
        indices_(static_cast<std::size_t>(plies) * G::kNumPlayers * size_) {}

  // Ply 0 is `s`, encoded from scratch. `s` must outlive the path's use.
  void set(const State& s) {
    states_[0] = &s;
    std::uint8_t cells[kMaxCells];
    for (int player = 0; player < G::kNumPlayers; ++player) {
      game_->encode_cells_as(s, player, cells);
      net_->accumulate(cells, at(0, player));
      current_[player] = 0;
    }
  }

  // Ply `ply` + 1 is `after`, a successor of the position at `ply` (which
  // must outlive the path's use at ply + 1 and beyond). Nothing is computed
  // yet: most positions are never evaluated (a table cut, an inner node), and
  // a leaf needs only its mover's view, so value() brings that view up to
  // date when it is asked (as Stockfish updates its accumulators).
  void push(int ply, const State& after) {
    states_[ply + 1] = &after;
    for (std::size_t& current : current_)
      current = std::min(current, static_cast<std::size_t>(ply));
  }

  // The network's value of the position at `ply` (not terminal) for the
  // player to move: network_value(game, net, *that position).
  double value(int ply) {
    const auto end = static_cast<std::size_t>(ply);
    const int player = game_->current_player(*states_[end]);
    CellChange changes[kMaxCells];
    for (std::size_t p = current_[player]; p < end; ++p) {
      const Accumulation* parent = at(p, player);
      Accumulation* child = at(p + 1, player);
      std::copy(parent, parent + size_, child);
      const int n = game_->cell_changes(*states_[p], *states_[p + 1], player, changes);
      for (int i = 0; i < n; ++i)
        net_->change(child, changes[i].cell, changes[i].from, changes[i].to);
    }
    current_[player] = end;
    return net_->accumulated_value(at(end, player));
  }

 private:
  Accumulation* at(std::size_t ply, int player) {
    return indices_.data() + (ply * G::kNumPlayers + player) * size_;
  }

  const G* game_;
  const Net* net_;
  int size_;
  std::vector<const State*> states_;          // the path: ply 0 the root
  std::vector<Accumulation> indices_;         // [ply][player][accumulation]
  std::size_t current_[G::kNumPlayers] = {};  // per view: the deepest ply its indices are up to
};

template <HasIncrementalFeatures G>
using NTupleAccumulator = NetworkAccumulator<G, NTupleNetwork>;

}  // namespace tabula
