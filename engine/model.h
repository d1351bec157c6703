// A learned model as the players of games use it: the Q-values of a position's
// moves, read through a ModelSource (engine/model_source.h; the store's
// ModelLibrary). The server's AI, `analyze`, `tabula eval` and the terminal
// `play --vs MODEL` go through this.
//
// Contract:
//  - load_model() finds `model` in the source and checks it was trained on
//    `game` (same name and parameters); errors name the database and model.
//  - move_values(state) lists every legal move of a non-terminal state with its
//    learned Q-value and visit count, in the state's own frame (moves mapped back
//    through the canonical transform); moves never visited have q 0, visits 0.
//  - knows(state) is true iff the table has an entry for the state's canonical key.
//  - greedy_move(state) is the move with the highest Q (deterministic tie-break:
//    the lowest move in the canonical frame).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/dyn_game.h"
#include "engine/model_source.h"
#include "engine/result.h"
#include "engine/search.h"

namespace tabula {

struct MoveValue {
  Move move = kNoMove;
  double q = 0.0;
  std::int64_t visits = 0;
};

class LearnedModel {
 public:
  virtual ~LearnedModel() = default;
  virtual const std::string& name() const = 0;
  virtual std::vector<MoveValue> move_values(const DynState& state) const = 0;
  virtual bool knows(const DynState& state) const = 0;
  virtual Move greedy_move(const DynState& state) const = 0;
  // greedy_move() within `seconds` (> 0) of thinking, for a model that searches
  // (a value model: its iterative deepening stops at that deadline and plays the
  // last finished depth, as a tournament clock needs); a lookup ignores it.
  // Thread-safe like greedy_move: the limit is the call's, not the model's.
  virtual Move greedy_move_within(const DynState& state, double seconds) const {
    (void)seconds;
    return greedy_move(state);
  }
  // True when greedy_move() runs a search (a value model) rather than a lookup.
  virtual bool searches() const { return false; }
  // A value model's own search of the non-terminal `state` within `limits`,
  // without its opening book (what builds the book); nullopt for a table.
  virtual std::optional<SearchResult> search(const DynState& state, SearchLimits limits) const {
    (void)state;
    (void)limits;
    return std::nullopt;
  }
  // Where its values come from, as the protocol names it (AiInfo::source).
  virtual std::string source() const { return "q_table"; }
  // True when the model's oracle (engine/oracle.h, e.g. the endgame database a
  // value model searches with) knows the exact value of the non-terminal
  // `state`: greedy_move(state) and move_values(state) then follow the
  // oracle, not the learned values. Thread-safe like greedy_move (the model
  // keeps no "last move": one model serves many games at once).
  virtual bool oracle_knows(const DynState& state) const {
    (void)state;
    return false;
  }
};

// `game` must outlive the model. `model` is a name, or NAME@GAMES for a kept
// checkpoint of a value model (engine/model_source.h). A value model searches
// with `options`' depth, movetime and oracle_dir (engine/value_search.h).
Result<std::unique_ptr<LearnedModel>> load_model(const ModelSource& source,
                                                 const std::string& model, const DynGame& game,
                                                 const AgentOptions* options = nullptr);

}  // namespace tabula
