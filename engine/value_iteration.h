// Model-based planning for one-player games that expose their transition model:
// value iteration (Bellman 1957; Sutton & Barto, "Reinforcement Learning: An
// Introduction", 2nd ed., section 4.4). With the model one can plan; the
// Q-learner has no model and learns by trial and error, and value iteration's Q*
// is the ground truth it is measured against (the grid world, issue 6).
//
//   V(s)    <- max_a Q(s, a)
//   Q(s, a)  = sum over transitions (p, s', r, terminal) of p * (r + gamma * V(s')),
//              with V(s') = 0 when the transition ends the episode.
//
// Sweeps are synchronous (every Q computed from the previous sweep's V). For
// gamma < 1 the sweep operator is a gamma-contraction in the max norm, so after a
// sweep that changed V by at most d, |V - V*| <= gamma / (1 - gamma) * d
// (Williams & Baird 1993; Puterman, "Markov Decision Processes", theorem 6.3.1);
// iteration stops once that bound is below the tolerance. For gamma = 1 (episodic,
// every policy ending) the bound does not apply and iteration stops when d itself
// is below the tolerance.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "engine/game.h"
#include "engine/result.h"

namespace tabula {

// One outcome of taking a move in a state: with `probability`, the game goes to
// `next`, pays `reward`, and (if `terminal`) the episode ends there.
template <class State>
struct Transition {
  double probability = 0.0;
  State next;
  double reward = 0.0;
  bool terminal = false;
};

// A finite Markov decision process: every non-terminal state listed by states(),
// the legal moves of each, and the distribution over outcomes of each move
// (probabilities summing to 1). key() identifies a state exactly.
template <class M>
concept FiniteModel = requires(const M& model, const typename M::State& state, Move move,
                               typename M::Moves& moves) {
  typename M::State;
  typename M::Moves;
  { model.states() } -> std::convertible_to<std::vector<typename M::State>>;
  {model.legal_moves(state, moves)};
  { model.key(state) } -> std::convertible_to<std::string>;
  {
    model.transitions(state, move)
    } -> std::convertible_to<std::vector<Transition<typename M::State>>>;
};

struct ValueIterationOptions {
  double gamma = 0.8;        // discount
  double tolerance = 1e-10;  // bound on max |V - V*| at the end (see the header comment)
  int max_sweeps = 100'000;
};

// V* and Q* of a FiniteModel, as value_iteration() computed them.
template <FiniteModel M>
class ValueSolution {
 public:
  using State = typename M::State;

  // V*(s) for a non-terminal state of the model.
  double value(const M& model, const State& state) const { return v_[index(model, state)]; }

  // Q*(s, a) for a legal move a of a non-terminal state s.
  double q(const M& model, const State& state, Move move) const {
    for (const auto& [m, value] : q_[index(model, state)])
      if (m == move) return value;
    assert(false && "move is not legal in the state");
    return 0.0;
  }

  // The moves achieving V*(s) (within `slack`, for ties), in legal_moves order.
  std::vector<Move> optimal_moves(const M& model, const State& state, double slack = 1e-9) const {
    const std::size_t i = index(model, state);
    std::vector<Move> best;
    for (const auto& [m, value] : q_[i])
      if (value >= v_[i] - slack) best.push_back(m);
    return best;
  }

  // max over all states of max_a |Q*(s, a)|: the scale tolerances are stated in.
  double max_abs_q() const {
    double most = 0.0;
    for (const auto& moves : q_)
      for (const auto& entry : moves) most = std::max(most, std::abs(entry.second));
    return most;
  }

  int sweeps() const { return sweeps_; }
  double last_change() const { return last_change_; }
  std::size_t num_states() const { return v_.size(); }

 private:
  template <FiniteModel N>
  friend Result<ValueSolution<N>> value_iteration(const N&, const ValueIterationOptions&);

  std::size_t index(const M& model, const State& state) const {
    const auto it = index_.find(model.key(state));
    assert(it != index_.end() && "not a non-terminal state of the model");
    return it->second;
  }

  std::unordered_map<std::string, std::size_t> index_;
  std::vector<double> v_;
  std::vector<std::vector<std::pair<Move, double>>> q_;
  int sweeps_ = 0;
  double last_change_ = 0.0;
};

// Value iteration over every state of `model`; an error if a transition leads to
// a non-terminal state the model does not list, probabilities do not sum to 1, or
// the values do not settle within max_sweeps.
template <FiniteModel M>
Result<ValueSolution<M>> value_iteration(const M& model, const ValueIterationOptions& options) {
  using State = typename M::State;
  ValueSolution<M> solution;
  const std::vector<State> states = model.states();
  for (const State& state : states)
    solution.index_.emplace(model.key(state), solution.index_.size());
  if (solution.index_.size() != states.size()) return make_error("model lists a state twice");

  // The model flattened once: per state, per move, the outcomes with successor indices.
  struct Outcome {
    double probability;
    double reward;
    std::size_t next;  // index of the successor, or npos when the episode ends
  };
  constexpr std::size_t kEnd = static_cast<std::size_t>(-1);
  std::vector<std::vector<std::pair<Move, std::vector<Outcome>>>> flat(states.size());
  for (std::size_t i = 0; i < states.size(); ++i) {
    typename M::Moves moves;
    model.legal_moves(states[i], moves);
    if (moves.empty()) return make_error("model state with no legal move");
    for (Move move : moves) {
      std::vector<Outcome> outcomes;
      double total = 0.0;
      for (const auto& t : model.transitions(states[i], move)) {
        total += t.probability;
        std::size_t next = kEnd;
        if (!t.terminal) {
          const auto it = solution.index_.find(model.key(t.next));
          if (it == solution.index_.end())
            return make_error("a transition leads to a state the model does not list");
          next = it->second;
        }
        outcomes.push_back({t.probability, t.reward, next});
      }
      if (std::abs(total - 1.0) > 1e-9)
        return make_error("transition probabilities sum to " + std::to_string(total) + ", not 1");
      flat[i].emplace_back(move, std::move(outcomes));
    }
  }

  const double gamma = options.gamma;
  solution.v_.assign(states.size(), 0.0);
  solution.q_.resize(states.size());
  std::vector<double> next_v(states.size());
  for (int sweep = 1; sweep <= options.max_sweeps; ++sweep) {
    double change = 0.0;
    for (std::size_t i = 0; i < states.size(); ++i) {
      auto& q = solution.q_[i];
      q.clear();
      double best = -INFINITY;
      for (const auto& [move, outcomes] : flat[i]) {
        double value = 0.0;
        for (const Outcome& o : outcomes)
          value +=
              o.probability * (o.reward + (o.next == kEnd ? 0.0 : gamma * solution.v_[o.next]));
        q.emplace_back(move, value);
        best = std::max(best, value);
      }
      next_v[i] = best;
      change = std::max(change, std::abs(best - solution.v_[i]));
    }
    solution.v_.swap(next_v);
    solution.sweeps_ = sweep;
    solution.last_change_ = change;
    const double bound = gamma < 1.0 ? gamma / (1.0 - gamma) * change : change;
    if (bound < options.tolerance) return solution;
  }
  return make_error("value iteration did not converge in " + std::to_string(options.max_sweeps) +
                    " sweeps (last change " + std::to_string(solution.last_change_) + ")");
}

}  // namespace tabula
