// A learned value function as a player: the principal-variation search
// (engine/pvs.h, with the game's oracle where it has one, e.g. the checkers
// endgame database) with a value network's (an n-tuple network's or an MLP's)
// value at the leaves; with
// AgentOptions::search "baseline", the baseline's plain alpha-beta
// (engine/search.h) instead, as the model played before issue 27 (the ladder of
// docs/benchmarks.md measures against it). One object serves many games at
// once (the server's AI): each call borrows a search (their transposition
// tables are not shared) from a pool.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "engine/accumulator.h"
#include "engine/agent.h"
#include "engine/model.h"
#include "engine/ntuple.h"
#include "engine/opening_book.h"
#include "engine/oracle.h"
#include "engine/pvs.h"
#include "engine/search.h"
#include "engine/value_learner.h"

namespace tabula {

template <HasFeatures G, class Net = NTupleNetwork>
struct NetworkEvaluation {
  const G* game;
  const Net* net;
  double operator()(const typename G::State& s) const { return network_value(*game, *net, s); }
  // Where the game says which cells a move changes, the search keeps the
  // indices along its path instead (PathEvaluation, engine/pvs.h): the same
  // values, bit for bit, without encoding every leaf.
  auto path(int plies) const requires HasIncrementalFeatures<G> {
    return NetworkAccumulator<G, Net>(*game, *net, plies);
  }
};

// Search limits of a value model when none are given: what the benchmarks and
// the checkpoint matches use (docs/benchmarks.md).
inline constexpr int kValueModelDefaultDepth = 6;
// analyze() searches each move this deep (the overlay wants an answer at once).
inline constexpr int kAnalyzeDepth = 4;

template <HasFeatures G, class Net = NTupleNetwork>
class ValueModelOf final : public LearnedModel {
 public:
  using State = typename G::State;
  using Evaluation = NetworkEvaluation<G, Net>;
  static constexpr double kWinScore = AlphaBeta<G, Evaluation>::kWinScore;
  static_assert(kWinScore == PvsSearch<G, Evaluation>::kWinScore);

  // `unbox` reads a DynState of this game (engine/dyn_game_impl.h).
  using Unbox = const State& (*)(const DynState&);
  ValueModelOf(std::string name, std::shared_ptr<const G> game, Unbox unbox,
               std::shared_ptr<const Net> net, std::shared_ptr<const OpeningBook> book,
               const AgentOptions& options, std::shared_ptr<const Oracle<State>> oracle)
      : name_(std::move(name)),
        game_(std::move(game)),
        unbox_(unbox),
        net_(std::move(net)),
        book_(options.book ? std::move(book) : nullptr),
        oracle_(std::move(oracle)),
        baseline_(options.search == "baseline") {
    config_.hash_mb = options.hash_mb > 0 ? options.hash_mb : config_.hash_mb;
    config_.threads = std::max(1, options.search_threads);
    fixed_depth_ = options.depth;
    limits_.depth = options.depth > 0      ? options.depth
                    : options.movetime > 0 ? 0
                                           : kValueModelDefaultDepth;
    limits_.seconds = options.movetime;
  }

  const std::string& name() const override { return name_; }
  bool knows(const DynState&) const override { return true; }
  bool searches() const override { return true; }
  std::string source() const override { return "learned"; }
  bool oracle_knows(const DynState& state) const override {
    return oracle_ && oracle_->probe(unbox_(state)).has_value();
  }

  Move greedy_move(const DynState& state) const override { return choose(unbox_(state), limits_); }

  // The time limit replaces the loaded one; a depth limit given at load
  // (AgentOptions::depth) still caps the search.
  Move greedy_move_within(const DynState& state, double seconds) const override {
    return choose(unbox_(state), {fixed_depth_, seconds});
  }

  std::optional<SearchResult> search(const DynState& state, SearchLimits limits) const override {
    return search_with(unbox_(state), limits);
  }

  // Each legal move's value for the mover in [-1, 1] (a forced win 1): the
  // result of a final move, else the search of the successor kAnalyzeDepth - 1
  // plies deep (the network alone at depth 1).
  std::vector<MoveValue> move_values(const DynState& dyn_state) const override {
    std::vector<MoveValue> values;
    const State& s = unbox_(dyn_state);
    if (game_->is_terminal(s)) return values;
    auto search = borrow();
    typename G::Moves moves;
    game_->legal_moves(s, moves);
    Rng unused(0);
    const int mover = game_->current_player(s);
    for (Move move : moves) {
      State next = s;
      double value = game_->apply(next, move, unused);
      if (!game_->is_terminal(next)) {
        double rest = 0;
        if (const auto plies = oracle_ ? oracle_->probe(next) : std::nullopt) {
          rest = *plies > 0 ? 1.0 : *plies < 0 ? -1.0 : 0.0;
        } else if (kAnalyzeDepth <= 1) {
          rest = network_value(*game_, *net_, next);
        } else {
          rest = to_unit(search->search(next, {kAnalyzeDepth - 1, 0.0}).score);
        }
        value += game_->current_player(next) == mover ? rest : -rest;
      }
      values.push_back({move, value, 0});
    }
    give_back(std::move(search));
    return values;
  }

 private:
  SearchResult search_with(const State& s, SearchLimits limits) const {
    auto search = borrow();
    const SearchResult result = search->search(s, limits);
    give_back(std::move(search));
    return result;
  }

  // Search scores: forced results near +-kWinScore, the network's values within (-1, 1).
  static double to_unit(double score) {
    if (std::abs(score) > kWinScore / 2) return score > 0 ? 1.0 : -1.0;
    return score;
  }

  // The book's move where it has the position (a legal one: the book is keyed
  // by hash), else the search's within `limits`.
  Move choose(const State& s, SearchLimits limits) const {
    if (book_ && !game_->is_terminal(s)) {
      if (const auto entry = book_->probe(game_->hash(s))) {
        typename G::Moves moves;
        game_->legal_moves(s, moves);
        if (std::find(moves.begin(), moves.end(), entry->move) != moves.end()) return entry->move;
      }
    }
    return search_with(s, limits).best;
  }

  // Either search, behind one face for the pool.
  struct Search {
    virtual ~Search() = default;
    virtual SearchResult search(const State& s, SearchLimits limits) = 0;
  };
  template <class S>
  struct SearchOf final : Search {
    template <class... Args>
    explicit SearchOf(Args&&... args) : s(std::forward<Args>(args)...) {}
    SearchResult search(const State& state, SearchLimits limits) override {
      return s.search(state, limits);
    }
    S s;
  };

  std::unique_ptr<Search> make_search() const {
    const Evaluation evaluation{game_.get(), net_.get()};
    if (baseline_) {
      auto search = std::make_unique<SearchOf<AlphaBeta<G, Evaluation>>>(*game_, evaluation, 18);
      search->s.set_oracle(oracle_.get());
      return search;
    }
    auto search = std::make_unique<SearchOf<PvsSearch<G, Evaluation>>>(*game_, evaluation, config_);
    search->s.set_oracle(oracle_.get());
    return search;
  }

  std::unique_ptr<Search> borrow() const {
    {
      std::lock_guard lock(mutex_);
      if (!idle_.empty()) {
        auto search = std::move(idle_.back());
        idle_.pop_back();
        return search;
      }
    }
    return make_search();
  }
  void give_back(std::unique_ptr<Search> search) const {
    std::lock_guard lock(mutex_);
    idle_.push_back(std::move(search));
  }

  std::string name_;
  std::shared_ptr<const G> game_;
  Unbox unbox_;
  std::shared_ptr<const Net> net_;
  std::shared_ptr<const OpeningBook> book_;
  std::shared_ptr<const Oracle<State>> oracle_;
  bool baseline_ = false;
  SearchConfig config_;
  SearchLimits limits_;
  int fixed_depth_ = 0;  // AgentOptions::depth (0: none)
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<Search>> idle_;
};

}  // namespace tabula
