// How a game describes its positions to a learned value function (engine/ntuple.h).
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

// The network's value of `s` (not terminal) for the player to move.
template <HasFeatures G>
double network_value(const G& game, const NTupleNetwork& net, const typename G::State& s) {
  std::uint8_t cells[kMaxCells];
  game.encode_cells(s, cells);
  return net.value(cells);
}

}  // namespace tabula
