// How a game describes its positions to a learned value function (engine/ntuple.h,
// engine/mlp.h).
#pragma once

#include <concepts>
#include <cstdint>

#include "engine/game.h"
#include "engine/ntuple.h"

namespace tabula {

// A game that describes its positions to an n-tuple network: ntuple_layout()
// (the cells' cardinalities and the tuples) and encode_cells(s, cells), which
// writes one value per cell for s from the view of the player to move.
template <class G>
concept HasFeatures = Game<G> &&
    requires(const G& game, const typename G::State& state, std::uint8_t* cells) {
  { game.ntuple_layout() } -> std::same_as<NTupleLayout>;
  {game.encode_cells(state, cells)};
};

// A cell whose value differs between two positions (HasIncrementalFeatures).
struct CellChange {
  int cell;
  std::uint8_t from, to;
};

// Optional: a game that also says which cells a move changes, so a search can
// keep each player's indices along its path and update only the tuples a move
// touches (engine/accumulator.h) instead of encoding every leaf from scratch.
// encode_cells_as(s, player, cells) encodes s from the view of `player`,
// whoever is to move (encode_cells(s) is the mover's view); cell_changes(a, b,
// player, out) writes, for that view, each cell whose value differs between a
// and its successor b (at most once per cell, so at most kMaxCells) and
// returns how many.
template <class G>
concept HasIncrementalFeatures = HasFeatures<G> &&
    requires(const G& game, const typename G::State& state, int player, std::uint8_t* cells,
             CellChange* changes) {
  {game.encode_cells_as(state, player, cells)};
  { game.cell_changes(state, state, player, changes) } -> std::same_as<int>;
};

// The network's value of `s` (not terminal) for the player to move: an
// n-tuple network's (engine/ntuple.h) or an MLP's (engine/mlp.h).
template <HasFeatures G, class Net>
double network_value(const G& game, const Net& net, const typename G::State& s) {
  std::uint8_t cells[kMaxCells];
  game.encode_cells(s, cells);
  return net.value(cells);
}

}  // namespace tabula
