// The server's AI player for one game: the learned Q-table when the database has
// a model for the game (greedy move, "source":"q_table"), or a value model's
// search with its learned evaluation ("source":"learned"), and where the table has
// no entry for a position, or there is no model at all, a search baseline
// ("source":"search"): perfect play (minimax) for tic-tac-toe, alpha-beta with a
// bounded move time for larger games. A move or analysis the endgame database
// decided (the position is in it: engine/oracle.h, AiOptions::endgame_dir) says
// "source":"endgame_db", whichever of the model or the search probed it. One Ai serves every game
// of its kind, so the model is loaded once and read concurrently (its table is immutable). The
// search agents keep caches that are not thread-safe, so each call borrows one
// from a pool (made on demand, as many as calls at once): a search with a time
// bound in one game never waits for another game's.
#pragma once

#include <algorithm>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "engine/agent.h"
#include "engine/dyn_game.h"
#include "engine/model.h"
#include "engine/result.h"
#include "engine/rng.h"
#include "server/protocol.h"

namespace tabula::server {

struct AiOptions {
  std::shared_ptr<const ModelSource> models;  // where learned models live (null: none)
  double search_movetime = 0.2;               // seconds per move of the alpha-beta fallback
  std::string endgame_dir;                    // the alpha-beta's endgame databases ("" = none)
  int hash_mb = 0;         // a value model's search table in MiB (0: its default)
  int search_threads = 1;  // threads of one value model's search
  bool book = true;        // a value model plays its opening book
};

struct AiChoice {
  Move move = kNoMove;
  protocol::AiInfo info;
};

class Ai {
 public:
  // The AI for `game` (which must outlive it). `model` names a learned model;
  // "" takes the game's default model when it exists and plays by search
  // otherwise; a named model that cannot be loaded is an error.
  static Result<std::shared_ptr<Ai>> create(const DynGame& game, const std::string& model,
                                            const AiOptions& options);

  // A move for the non-terminal `state`; a search gets `seconds` (> 0), or
  // the configured move time.
  AiChoice choose(const DynState& state, Rng& rng, double seconds = 0);

  // True when choose(state) would run a time-bounded search rather than answer
  // at once from the Q-table or the solver (the lobby runs those off the I/O threads).
  bool searches(const DynState& state) const;

  // The value of every legal move of the non-terminal `state`: the model's Q-values
  // and visits, or without a model the solver's exact values (tic-tac-toe);
  // an error when the game has neither.
  Result<protocol::Analysis> analyze(const DynState& state);

  // The model's name, "" when the AI plays by search only.
  std::string model_name() const;

 private:
  Ai(const DynGame& game) : game_(game) {}

  // A search agent from the pool, or a new one.
  std::unique_ptr<Agent> borrow_agent();
  void return_agent(std::unique_ptr<Agent> agent);

  const DynGame& game_;
  std::unique_ptr<LearnedModel> model_;
  AgentOptions agent_options_;
  std::string fallback_name_;
  std::mutex mutex_;  // the pool and the solver
  std::vector<std::unique_ptr<Agent>> idle_agents_;
  std::unique_ptr<DynSolver> solver_;  // for analyze without a model (small games)
};

// The least time a search is given: its first iteration (depth 1) always
// finishes, so even a search that waited out its whole limit in the queue
// answers at once with a legal move.
inline constexpr double kLeastSearchSeconds = 0.001;

// Seconds a search that must end by `deadline` may take when it starts at
// `now`: what is left, and at least kLeastSearchSeconds.
inline double search_budget(std::chrono::steady_clock::time_point deadline,
                            std::chrono::steady_clock::time_point now) {
  return std::max(kLeastSearchSeconds, std::chrono::duration<double>(deadline - now).count());
}

// Name of the model `tabula serve` trains and serves for `game` by default.
std::string default_model_name(std::string_view game);

}  // namespace tabula::server
