// Incremental n-tuple evaluation: every player's weight indices for the
// positions along a search path, one ply each, each derived from its parent's
// by the cells the move changed (HasIncrementalFeatures, engine/features.h),
// as NNUE keeps its first layer's accumulator for both sides (Y. Nasu,
// "Efficiently updatable neural-network-based evaluation functions for
// computer shogi", 2018). A move changes a few cells and each cell is read by
// a few tuples, so a ply costs those tuples, where encoding a leaf from
// scratch costs every cell and every tuple. A cell read by many tuples (the
// checkers phase, in 18 of 19) costs one addition per tuple when it changes,
// still less than encoding, so no change falls back to a refresh.
//
// Indices, not a running sum of weights: a leaf's value sums the mover's
// indices' weights in tuple order, as network_value does, so it is the same
// float, bit for bit (a running sum would round differently move by move).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "engine/features.h"
#include "engine/ntuple.h"

namespace tabula {

template <HasIncrementalFeatures G>
class NTupleAccumulator {
 public:
  using State = typename G::State;

  // Room for plies 0 .. plies - 1.
  NTupleAccumulator(const G& game, const NTupleNetwork& net, int plies)
      : game_(&game),
        net_(&net),
        tuples_(net.num_tuples()),
        states_(plies),
        indices_(static_cast<std::size_t>(plies) * G::kNumPlayers * tuples_) {}

  // Ply 0 is `s`, encoded from scratch. `s` must outlive the path's use.
  void set(const State& s) {
    states_[0] = &s;
    std::uint8_t cells[kMaxCells];
    for (int player = 0; player < G::kNumPlayers; ++player) {
      game_->encode_cells_as(s, player, cells);
      net_->indices(cells, at(0, player));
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
      const std::uint32_t* parent = at(p, player);
      std::uint32_t* child = at(p + 1, player);
      std::copy(parent, parent + tuples_, child);
      const int n = game_->cell_changes(*states_[p], *states_[p + 1], player, changes);
      for (int i = 0; i < n; ++i)
        net_->change(child, changes[i].cell, changes[i].from, changes[i].to);
    }
    current_[player] = end;
    return net_->value_at(at(end, player));
  }

 private:
  std::uint32_t* at(std::size_t ply, int player) {
    return indices_.data() + (ply * G::kNumPlayers + player) * tuples_;
  }

  const G* game_;
  const NTupleNetwork* net_;
  int tuples_;
  std::vector<const State*> states_;          // the path: ply 0 the root
  std::vector<std::uint32_t> indices_;        // [ply][player][tuple]
  std::size_t current_[G::kNumPlayers] = {};  // per view: the deepest ply its indices are up to
};

}  // namespace tabula
