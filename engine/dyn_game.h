// DynGame: the run-time, type-erased face of a Game, for tools that pick a game by
// name (the CLI, the server, tournaments). Each registered game is wrapped once by
// DynGameOf<G> (dyn_game_impl.h), which forwards to the concrete rules and
// instantiates the templated algorithms (solver, perft, learner, ...) for G, so a
// tool gets the fast inlined code through one virtual call per job.
//
// The rules operations have the contracts documented in engine/game.h.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "engine/game.h"
#include "engine/result.h"
#include "engine/rng.h"
#include "engine/trainer.h"
#include "engine/value_trainer.h"

namespace tabula {

class Agent;          // engine/agent.h
struct AgentOptions;  // engine/agent.h
class LearnedModel;   // engine/model.h
class Mlp;            // engine/mlp.h
class OpeningBook;    // engine/opening_book.h

// A state of some game; only the DynGame that made it can read it.
class DynState {
 public:
  virtual ~DynState() = default;
  virtual std::unique_ptr<DynState> clone() const = 0;
};

// What `tabula solve` reports.
struct SolveSummary {
  int value = 0;               // game-theoretic value of the start for the first player
  std::int64_t positions = 0;  // distinct positions (exact keys) solved
  double seconds = 0;
};

// Perfect play for a solvable game, built once and queried per position.
class DynSolver {
 public:
  virtual ~DynSolver() = default;
  // Game-theoretic value of `state` for the player to move (+1 win, 0 draw, -1 loss).
  virtual int value(const DynState& state) = 0;
  // Every move that achieves value(state); empty iff the state is terminal.
  virtual std::vector<Move> optimal_moves(const DynState& state) = 0;
};

class DynGame {
 public:
  virtual ~DynGame() = default;

  // --- identity ---
  virtual std::string_view name() const = 0;
  virtual const GameParams& params() const = 0;
  virtual int num_players() const = 0;
  virtual int num_distinct_moves() const = 0;

  // --- rules (contracts in engine/game.h) ---
  virtual std::unique_ptr<DynState> initial_state() const = 0;
  virtual std::unique_ptr<DynState> sample_initial_state(Rng& rng) const = 0;
  virtual int current_player(const DynState& state) const = 0;
  virtual bool is_terminal(const DynState& state) const = 0;
  virtual std::vector<Move> legal_moves(const DynState& state) const = 0;
  virtual double apply(DynState& state, Move move, Rng& rng) const = 0;
  virtual double result(const DynState& state, int player) const = 0;
  // Why a terminal state ended: "" when the position decided it, else the
  // rule's name ("forty_move", "repetition"; engine/game.h HasEndReason).
  virtual std::string end_reason(const DynState& state) const = 0;
  virtual std::string move_to_text(const DynState& state, Move move) const = 0;
  virtual Result<Move> parse_move(const DynState& state, std::string_view text) const = 0;
  virtual std::string to_text(const DynState& state) const = 0;
  virtual Result<std::unique_ptr<DynState>> parse_state(std::string_view text) const = 0;
  virtual std::string render(const DynState& state) const = 0;
  virtual std::uint64_t hash(const DynState& state) const = 0;
  virtual std::string key(const DynState& state) const = 0;
  virtual Canonical canonical(const DynState& state) const = 0;
  virtual Move to_canonical(Move move, int transform) const = 0;
  virtual Move from_canonical(Move move, int transform) const = 0;
  virtual double state_space_size() const = 0;
  // Whether the game has an exact oracle for some positions (engine/oracle.h:
  // checkers' endgame databases).
  virtual bool has_oracle() const = 0;

  // --- algorithms, instantiated for the concrete game ---
  // Solves every position reachable from the start (small games only; an error
  // says why a game cannot be solved this way).
  virtual Result<SolveSummary> solve() const = 0;
  virtual Result<std::unique_ptr<DynSolver>> make_solver() const = 0;
  // Leaf count of the move tree to `depth` (every distinct move counted); `bulk`
  // counts the last ply's moves without making them.
  virtual std::uint64_t perft(const DynState& state, int depth, bool bulk) const = 0;
  // A Q-learner for this game (engine/training_impl.h), or an error if `config`
  // does not fit it (an opponent in a one-player game, minimax on an unsolvable one).
  virtual Result<std::unique_ptr<DynTrainer>> make_trainer(const TrainerConfig& config) const = 0;
  // The `alphabeta` agent (engine/search.h) with options.depth / options.movetime,
  // or an error for a game without an evaluation function.
  virtual Result<std::unique_ptr<Agent>> make_search_agent(const AgentOptions& options) const = 0;
  // The self-play TD(lambda) learner of an n-tuple value function
  // (engine/value_learner.h), or an error for a game without a feature encoding.
  virtual Result<std::unique_ptr<DynValueTrainer>> make_value_trainer(
      const ValueTrainerConfig& config) const = 0;
  // A player searching with `net` at the leaves (engine/value_search.h): depth
  // and movetime from `options` (default depth kValueModelDefaultDepth), the
  // game's oracle from options.oracle_dir; its opening `book` (nullptr: none)
  // unless options.book is off.
  virtual Result<std::unique_ptr<LearnedModel>> make_value_model(
      std::string name, std::shared_ptr<const NTupleNetwork> net,
      std::shared_ptr<const OpeningBook> book, const AgentOptions& options) const = 0;
  // The same two for a small neural network (engine/mlp.h) as the value
  // function: the same learner, the same search.
  virtual Result<std::unique_ptr<DynMlpTrainer>> make_mlp_trainer(
      const ValueTrainerConfig& config) const = 0;
  virtual Result<std::unique_ptr<LearnedModel>> make_mlp_model(
      std::string name, std::shared_ptr<const Mlp> net, std::shared_ptr<const OpeningBook> book,
      const AgentOptions& options) const = 0;
};

}  // namespace tabula
