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
#include <type_traits>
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

namespace detail {

// A model flattened once: per state (in states() order), per legal move, the
// outcomes with successor indices, so sweeps do no hashing.
struct FlatModel {
  static constexpr std::size_t kEnd = static_cast<std::size_t>(-1);  // episode ends
  struct Outcome {
    double probability;
    double reward;
    std::size_t next;  // index of the successor, or kEnd
  };
  std::unordered_map<std::string, std::size_t> index;
  std::vector<std::vector<std::pair<Move, std::vector<Outcome>>>> moves;
};

template <FiniteModel M>
Result<FlatModel> flatten(const M& model) {
  using State = typename M::State;
  FlatModel flat;
  const std::vector<State> states = model.states();
  for (const State& state : states) flat.index.emplace(model.key(state), flat.index.size());
  if (flat.index.size() != states.size()) return make_error("model lists a state twice");
  flat.moves.resize(states.size());
  for (std::size_t i = 0; i < states.size(); ++i) {
    typename M::Moves moves;
    model.legal_moves(states[i], moves);
    if (moves.empty()) return make_error("model state with no legal move");
    for (Move move : moves) {
      std::vector<FlatModel::Outcome> outcomes;
      double total = 0.0;
      for (const auto& t : model.transitions(states[i], move)) {
        total += t.probability;
        std::size_t next = FlatModel::kEnd;
        if (!t.terminal) {
          const auto it = flat.index.find(model.key(t.next));
          if (it == flat.index.end())
            return make_error("a transition leads to a state the model does not list");
          next = it->second;
        }
        outcomes.push_back({t.probability, t.reward, next});
      }
      if (std::abs(total - 1.0) > 1e-9)
        return make_error("transition probabilities sum to " + std::to_string(total) + ", not 1");
      flat.moves[i].emplace_back(move, std::move(outcomes));
    }
  }
  return flat;
}

// Expected reward plus discounted value of the successors.
inline double backup(const std::vector<FlatModel::Outcome>& outcomes, double gamma,
                     const std::vector<double>& value) {
  double sum = 0.0;
  for (const auto& o : outcomes)
    sum += o.probability * (o.reward + (o.next == FlatModel::kEnd ? 0.0 : gamma * value[o.next]));
  return sum;
}

}  // namespace detail

// Value iteration over every state of `model`; an error if a transition leads to
// a non-terminal state the model does not list, probabilities do not sum to 1, or
// the values do not settle within max_sweeps.
template <FiniteModel M>
Result<ValueSolution<M>> value_iteration(const M& model, const ValueIterationOptions& options) {
  auto flat = detail::flatten(model);
  if (!flat) return make_error(flat.error());
  const std::size_t num_states = flat->moves.size();
  ValueSolution<M> solution;
  solution.index_ = flat->index;
  const double gamma = options.gamma;
  solution.v_.assign(num_states, 0.0);
  solution.q_.resize(num_states);
  std::vector<double> next_v(num_states);
  for (int sweep = 1; sweep <= options.max_sweeps; ++sweep) {
    double change = 0.0;
    for (std::size_t i = 0; i < num_states; ++i) {
      auto& q = solution.q_[i];
      q.clear();
      double best = -INFINITY;
      for (const auto& [move, outcomes] : flat->moves[i]) {
        const double value = detail::backup(outcomes, gamma, solution.v_);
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

// A fixed policy measured with the model: per state (in model.states() order) the
// expected discounted return V^pi(s) and the expected number of actions until the
// episode ends, +infinity where that exceeds `step_limit` (a policy that walks in
// circles or kicks the air never ends). Iterative policy evaluation (Sutton &
// Barto 2018, section 4.1), synchronous sweeps until both settle.
struct PolicyEvaluation {
  std::vector<double> value;
  std::vector<double> steps;
};

template <FiniteModel M, class Policy>
requires std::convertible_to<std::invoke_result_t<Policy, const typename M::State&>, Move>
    Result<PolicyEvaluation> evaluate_policy(const M& model, Policy&& policy, double gamma,
                                             int step_limit) {
  auto flat = detail::flatten(model);
  if (!flat) return make_error(flat.error());
  const std::vector<typename M::State> states = model.states();
  std::vector<const std::vector<detail::FlatModel::Outcome>*> chosen(states.size(), nullptr);
  for (std::size_t i = 0; i < states.size(); ++i) {
    const Move move = policy(states[i]);
    for (const auto& [m, outcomes] : flat->moves[i])
      if (m == move) chosen[i] = &outcomes;
    if (chosen[i] == nullptr) return make_error("the policy chose an illegal move");
  }
  PolicyEvaluation result;
  result.value.assign(states.size(), 0.0);
  result.steps.assign(states.size(), 0.0);
  std::vector<double> value(states.size()), steps(states.size());
  constexpr double kSettled = 1e-10;
  const int max_sweeps = 100 * step_limit + 100'000;
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    bool settled = true;
    for (std::size_t i = 0; i < states.size(); ++i) {
      value[i] = detail::backup(*chosen[i], gamma, result.value);
      double n = 1.0;  // this action, then the expected rest
      for (const auto& o : *chosen[i])
        if (o.next != detail::FlatModel::kEnd) n += o.probability * result.steps[o.next];
      steps[i] = n;
      settled = settled && std::abs(value[i] - result.value[i]) < kSettled &&
                (n > step_limit || std::abs(n - result.steps[i]) < kSettled);
    }
    result.value.swap(value);
    result.steps.swap(steps);
    if (settled) break;
  }
  for (double& n : result.steps)
    if (n > step_limit) n = INFINITY;
  return result;
}

}  // namespace tabula
