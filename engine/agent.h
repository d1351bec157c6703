// Agents: things that choose a move in a position. The terminal `play`, `eval`,
// training opponents, the server's AI and tournament bots all go through this one
// interface, created by name from a spec string:
//   random      uniform over the legal moves
//   minimax     a uniformly random optimal move (perfect play; small games only)
//   alphabeta   iterative-deepening alpha-beta (engine/search.h; games with an
//               evaluation), limited by AgentOptions depth / movetime
//   model:NAME  the greedy policy of the learned model NAME in AgentOptions::models
//               (NAME@GAMES: a value model's checkpoint; engine/model_source.h)
//   NAME        any other spec is looked up as a model name the same way
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "engine/dyn_game.h"
#include "engine/result.h"
#include "engine/rng.h"

namespace tabula {

class Agent {
 public:
  virtual ~Agent() = default;
  virtual std::string name() const = 0;
  // A legal move in `state`, which is not terminal.
  virtual Move choose_move(const DynState& state, Rng& rng) = 0;
  // The time limit of later moves, in seconds (> 0), for an agent that searches
  // under a clock (a tournament bot's time per move changes from move to move);
  // agents that do not search ignore it.
  virtual void set_movetime(double seconds) { (void)seconds; }
  // True when the last choose_move() was decided by the agent's oracle
  // (engine/oracle.h, e.g. the checkers endgame database; AgentOptions::
  // oracle_dir): it knew the exact value of the position, so the move is the
  // oracle's rather than the agent's own judgement. The server reports it
  // (docs/protocol.md, "endgame_db"). False before the first move and for
  // agents without an oracle.
  virtual bool last_move_from_oracle() const { return false; }
};

class ModelSource;  // engine/model_source.h

struct AgentOptions {
  // Where learned models live (the store's ModelLibrary); null: none.
  std::shared_ptr<const ModelSource> models;
  int depth = 0;          // search depth limit (0: the agent's default)
  double movetime = 0.0;  // search time limit in seconds (0: the agent's default)
  // alphabeta and value models: exact values (engine/oracle.h) from this
  // directory; "": none.
  std::string oracle_dir;
  // Value models (engine/value_search.h): "" the principal-variation search
  // (engine/pvs.h), "baseline" the plain alpha-beta of engine/search.h; the
  // transposition table in MiB (0: the search's default) and the threads of
  // one search.
  std::string search;
  int hash_mb = 0;
  int search_threads = 1;
  // Value models: play the model's opening book where it has the position.
  bool book = true;
};

class LearnedModel;  // engine/model.h

// The greedy policy of a loaded model as an agent.
std::unique_ptr<Agent> model_agent(std::unique_ptr<LearnedModel> model);

// The agent `spec` names for `game` (which must outlive it), or an error listing
// the specs it accepts.
Result<std::unique_ptr<Agent>> make_agent(const DynGame& game, std::string_view spec,
                                          const AgentOptions& options = {});

}  // namespace tabula
