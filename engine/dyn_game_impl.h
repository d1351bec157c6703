// DynGameOf<G>: wraps a concrete Game as a DynGame. Included only by
// games/registry.cc, where each game is registered, so the algorithm templates
// are instantiated once per game.
#pragma once

#include <chrono>
#include <cmath>
#include <memory>
#include <utility>

#include "engine/agent.h"
#include "engine/dyn_game.h"
#include "engine/game.h"
#include "engine/mlp.h"
#include "engine/oracle.h"
#include "engine/search.h"
#include "engine/solver.h"
#include "engine/training_impl.h"
#include "engine/value_learner.h"
#include "engine/value_search.h"

namespace tabula {

template <Game G>
class StateBox final : public DynState {
 public:
  explicit StateBox(typename G::State state) : state(std::move(state)) {}
  std::unique_ptr<DynState> clone() const override { return std::make_unique<StateBox>(state); }
  typename G::State state;
};

template <Game G>
const typename G::State& unbox(const DynState& state) {
  return static_cast<const StateBox<G>&>(state).state;
}
template <Game G>
typename G::State& unbox(DynState& state) {
  return static_cast<StateBox<G>&>(state).state;
}

template <Game G>
class DynSolverOf final : public DynSolver {
 public:
  explicit DynSolverOf(std::shared_ptr<const G> game) : game_(std::move(game)), solver_(*game_) {}
  // Solves everything reachable from `start`; an error if the game cannot be solved.
  Result<double> check(const typename G::State& start) { return solver_.value(start); }
  int value(const DynState& state) override {
    auto v = solver_.value(unbox<G>(state));
    assert(v.ok());  // make_solver() checked the game is solvable
    return static_cast<int>(std::lround(*v));
  }
  std::vector<Move> optimal_moves(const DynState& state) override {
    auto moves = solver_.optimal_moves(unbox<G>(state));
    assert(moves.ok());
    return std::move(moves).value();
  }

 private:
  std::shared_ptr<const G> game_;
  Solver<G> solver_;
};

// The `alphabeta` agent: iterative deepening to options.depth (default: no
// limit) within options.movetime seconds (default 1 s unless a depth is given),
// with the game's oracle from options.oracle_dir when it has one (HasOracle).
template <HasEvaluation G>
class SearchAgentOf final : public Agent {
 public:
  SearchAgentOf(std::shared_ptr<const G> game, const AgentOptions& options,
                std::shared_ptr<const Oracle<typename G::State>> oracle)
      : game_(std::move(game)), oracle_(std::move(oracle)), search_(*game_) {
    search_.set_oracle(oracle_.get());
    limits_.depth = options.depth;
    limits_.seconds = options.movetime > 0 ? options.movetime : options.depth > 0 ? 0.0 : 1.0;
  }
  std::string name() const override { return "alphabeta"; }
  Move choose_move(const DynState& state, Rng&) override {
    const SearchResult result = search_.search(unbox<G>(state), limits_);
    from_oracle_ = result.from_oracle;
    return result.best;
  }
  void set_movetime(double seconds) override { limits_.seconds = seconds; }
  bool last_move_from_oracle() const override { return from_oracle_; }

 private:
  std::shared_ptr<const G> game_;
  std::shared_ptr<const Oracle<typename G::State>> oracle_;
  AlphaBeta<G> search_;
  SearchLimits limits_;
  bool from_oracle_ = false;
};

template <Game G>
class DynGameOf final : public DynGame {
 public:
  using State = typename G::State;

  DynGameOf(G game, GameParams params)
      : game_(std::make_shared<const G>(std::move(game))), params_(std::move(params)) {}

  const G& game() const { return *game_; }

  std::string_view name() const override { return G::kName; }
  const GameParams& params() const override { return params_; }
  int num_players() const override { return G::kNumPlayers; }
  int num_distinct_moves() const override { return game_->num_distinct_moves(); }

  std::unique_ptr<DynState> initial_state() const override { return box(game_->initial_state()); }
  std::unique_ptr<DynState> sample_initial_state(Rng& rng) const override {
    return box(start_state(*game_, rng));
  }
  int current_player(const DynState& s) const override {
    return game_->current_player(unbox<G>(s));
  }
  bool is_terminal(const DynState& s) const override { return game_->is_terminal(unbox<G>(s)); }
  std::vector<Move> legal_moves(const DynState& s) const override {
    typename G::Moves moves;
    game_->legal_moves(unbox<G>(s), moves);
    return {moves.begin(), moves.end()};
  }
  double apply(DynState& s, Move move, Rng& rng) const override {
    return game_->apply(unbox<G>(s), move, rng);
  }
  double result(const DynState& s, int player) const override {
    return game_->result(unbox<G>(s), player);
  }
  std::string move_to_text(const DynState& s, Move move) const override {
    return game_->move_to_text(unbox<G>(s), move);
  }
  Result<Move> parse_move(const DynState& s, std::string_view text) const override {
    return game_->parse_move(unbox<G>(s), text);
  }
  std::string to_text(const DynState& s) const override { return game_->to_text(unbox<G>(s)); }
  Result<std::unique_ptr<DynState>> parse_state(std::string_view text) const override {
    auto state = game_->parse_state(text);
    if (!state) return make_error(state.error());
    return std::unique_ptr<DynState>(box(std::move(state).value()));
  }
  std::string render(const DynState& s) const override { return game_->render(unbox<G>(s)); }
  std::string end_reason(const DynState& s) const override {
    if constexpr (HasEndReason<G>) {
      return std::string(game_->end_reason(unbox<G>(s)));
    } else {
      (void)s;
      return {};
    }
  }
  std::uint64_t hash(const DynState& s) const override { return game_->hash(unbox<G>(s)); }
  std::string key(const DynState& s) const override { return game_->key(unbox<G>(s)); }
  Canonical canonical(const DynState& s) const override { return game_->canonical(unbox<G>(s)); }
  Move to_canonical(Move move, int transform) const override {
    return game_->to_canonical(move, transform);
  }
  Move from_canonical(Move move, int transform) const override {
    return game_->from_canonical(move, transform);
  }
  double state_space_size() const override { return game_->state_space_size(); }
  bool has_oracle() const override { return HasOracle<G>; }

  Result<SolveSummary> solve() const override {
    const auto start = std::chrono::steady_clock::now();
    Solver<G> solver(*game_);
    auto value = solver.value(game_->initial_state());
    if (!value) return make_error(std::string(G::kName) + ": " + value.error());
    SolveSummary summary;
    summary.value = static_cast<int>(std::lround(*value));
    summary.positions = solver.positions();
    summary.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return summary;
  }
  Result<std::unique_ptr<DynSolver>> make_solver() const override {
    auto solver = std::make_unique<DynSolverOf<G>>(game_);
    if (auto check = solver->check(game_->initial_state()); !check) {
      return make_error(std::string(G::kName) + ": " + check.error());
    }
    return std::unique_ptr<DynSolver>(std::move(solver));
  }
  std::uint64_t perft(const DynState& s, int depth, bool bulk) const override {
    return tabula::perft(*game_, unbox<G>(s), depth, bulk);
  }
  Result<std::unique_ptr<DynTrainer>> make_trainer(const TrainerConfig& config) const override {
    if (config.opponent != OpponentKind::kSelf && G::kNumPlayers != 2) {
      return make_error(std::string(G::kName) + " has one player: train it without --opponent");
    }
    if (config.opponent == OpponentKind::kMinimax) {
      Solver<G> solver(*game_);
      if (auto check = solver.value(game_->initial_state()); !check) {
        return make_error("minimax opponent unavailable: " + std::string(G::kName) + ": " +
                          check.error());
      }
    }
    return std::unique_ptr<DynTrainer>(std::make_unique<TrainerOf<G>>(game_, config));
  }
  Result<std::unique_ptr<Agent>> make_search_agent(const AgentOptions& options) const override {
    if constexpr (HasEvaluation<G>) {
      auto oracle = open_oracle(options);
      if (!oracle) return make_error(oracle.error());
      return std::unique_ptr<Agent>(
          std::make_unique<SearchAgentOf<G>>(game_, options, std::move(oracle).value()));
    } else {
      (void)options;
      return make_error("alphabeta opponent unavailable: " + std::string(G::kName) +
                        " has no evaluation function");
    }
  }

  Result<std::unique_ptr<DynValueTrainer>> make_value_trainer(
      const ValueTrainerConfig& config) const override {
    return value_trainer<NTupleNetwork>(config, "ntuple");
  }
  Result<std::unique_ptr<LearnedModel>> make_value_model(
      std::string name, std::shared_ptr<const NTupleNetwork> net,
      std::shared_ptr<const OpeningBook> book, const AgentOptions& options) const override {
    return value_model(std::move(name), std::move(net), std::move(book), options);
  }
  Result<std::unique_ptr<DynMlpTrainer>> make_mlp_trainer(
      const ValueTrainerConfig& config) const override {
    return value_trainer<Mlp>(config, "mlp");
  }
  Result<std::unique_ptr<LearnedModel>> make_mlp_model(std::string name,
                                                       std::shared_ptr<const Mlp> net,
                                                       std::shared_ptr<const OpeningBook> book,
                                                       const AgentOptions& options) const override {
    return value_model(std::move(name), std::move(net), std::move(book), options);
  }

 private:
  template <class Net>
  Result<std::unique_ptr<DynValueTrainerFor<Net>>> value_trainer(const ValueTrainerConfig& config,
                                                                 const char* learner) const {
    if constexpr (HasFeatures<G>) {
      (void)learner;
      return std::unique_ptr<DynValueTrainerFor<Net>>(
          std::make_unique<ValueTrainerOf<G, Net>>(game_, config));
    } else {
      (void)config;
      return make_error("--learner " + std::string(learner) + ": " + std::string(G::kName) +
                        " has no feature encoding for a value function");
    }
  }

  // The cells a network reads: an n-tuple network's layout, an MLP's cardinalities.
  static NTupleLayout cells_of(const NTupleNetwork& net) { return net.layout(); }
  static NTupleLayout cells_of(const Mlp& net) { return {net.cardinality(), {}}; }

  template <class Net>
  Result<std::unique_ptr<LearnedModel>> value_model(std::string name,
                                                    std::shared_ptr<const Net> net,
                                                    std::shared_ptr<const OpeningBook> book,
                                                    const AgentOptions& options) const {
    if constexpr (HasFeatures<G>) {
      if (!layout_fits(cells_of(*net), game_->ntuple_layout())) {
        return make_error("model '" + name + "': its " +
                          (std::same_as<Net, Mlp> ? "MLP's cells are" : "n-tuple layout is") +
                          " not " + std::string(G::kName) +
                          "'s (trained by another Tabula version?)");
      }
      auto oracle = open_oracle(options);
      if (!oracle) return make_error(oracle.error());
      const typename ValueModelOf<G, Net>::Unbox read = &unbox<G>;
      return std::unique_ptr<LearnedModel>(std::make_unique<ValueModelOf<G, Net>>(
          std::move(name), game_, read, std::move(net), std::move(book), options,
          std::move(oracle).value()));
    } else {
      (void)net;
      (void)book;
      (void)options;
      return make_error("model '" + name + "': " + std::string(G::kName) +
                        " has no feature encoding for a value function");
    }
  }

  // The game's oracle from options.oracle_dir ("" or none: nullptr).
  Result<std::shared_ptr<const Oracle<State>>> open_oracle(const AgentOptions& options) const {
    if constexpr (HasOracle<G>) {
      if (!options.oracle_dir.empty()) return game_->open_oracle(options.oracle_dir);
    } else {
      (void)options;
    }
    return std::shared_ptr<const Oracle<State>>();
  }

  static std::unique_ptr<DynState> box(State state) {
    return std::make_unique<StateBox<G>>(std::move(state));
  }

  std::shared_ptr<const G> game_;
  GameParams params_;
};

}  // namespace tabula
