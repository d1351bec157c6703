// QLearner<G>: tabular Q-learning (Watkins 1989; Sutton & Barto, "Reinforcement
// Learning", 2nd ed. 2018, section 6.5) over any Game, with the rules inlined.
//
// One table, from the point of view of the player to move. After the move a in s
// with immediate reward r (to the mover) leading to s':
//   target = r                          if s' is terminal
//          = r + gamma * max_a' Q(s',a') if the same player moves in s' (one-player
//                                        games, extra turns)
//          = r - gamma * max_a' Q(s',a') if the opponent moves in s' (negamax: the
//                                        opponent's best is the mover's worst)
//   Q(s,a) <- Q(s,a) + alpha * (target - Q(s,a))
// with alpha constant or 1/n(s,a)^omega (n counts the updates of (s,a); omega in
// (0.5, 1] satisfies the Robbins-Monro conditions, Even-Dar & Mansour 2003).
//
// Against a fixed opponent the learner acts in one seat and updates only its own
// moves: the opponent's replies are part of the environment, their rewards count
// against the learner (zero-sum) and s' is the learner's next decision point.
//
// With lambda > 0 the updates are made at the end of the episode, backwards, to
// Watkins's Q(lambda) return (Sutton & Barto 2018, section 12.10): the
// lambda-mix of the one-step target and the return of the rest of the episode, the
// trace cut after an exploratory move. lambda = 1 with greedy play is the
// Monte-Carlo return. Walking backwards carries a final result to the first move
// in one episode, which is what the temporal-credit-assignment problem needs.
//
// Exploration is epsilon-greedy with uniform random tie-breaking among equal Q;
// every random choice draws from the caller's Rng, so a seed fixes the table bit
// for bit. The learner is single-threaded; engine/training_impl.h runs several on
// copies of a table and merges them.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "engine/game.h"
#include "engine/qtable.h"
#include "engine/rng.h"
#include "engine/trainer.h"

namespace tabula {

struct EpisodeStats {
  int plies = 0;       // moves made by everyone
  double outcome = 0;  // undiscounted rewards of player 0 (self-play) or the learner
};

// The greedy move of `table` in s (not terminal): the highest Q, the lowest move
// in the canonical frame on ties, and for a state the table has never seen the
// lowest canonical move (every Q is 0 there).
template <Game G>
Move greedy_move(const G& game, const QTable& table, const typename G::State& s) {
  const Canonical c = game.canonical(s);
  const int r = table.find(c.bytes, c.hash);
  if (r != QTable::kNotFound) {
    return game.from_canonical(table.row(r)[greedy_index(table.row(r))].move, c.transform);
  }
  typename G::Moves moves;
  game.legal_moves(s, moves);
  Move best = kNoMove, best_canonical = kNoMove;
  for (Move m : moves) {
    const Move cm = game.to_canonical(m, c.transform);
    if (best == kNoMove || cm < best_canonical) best = m, best_canonical = cm;
  }
  return best;
}

template <Game G>
class QLearner {
 public:
  using State = typename G::State;
  // A fixed opponent: a legal move in a non-terminal state where it is to move.
  using Policy = std::function<Move(const State&, Rng&)>;

  QLearner(const G& game, QTable& table, LearnerParams params)
      : game_(game), table_(&table), params_(params) {
    // A game with its own episode step limit (the grid world's max_steps) caps it.
    if constexpr (requires {
                    { game.default_max_steps() } -> std::convertible_to<int>;
                  })
      params_.max_steps = std::min(params_.max_steps, game.default_max_steps());
    for (std::size_t n = 1; n < step_sizes_.size(); ++n)
      step_sizes_[n] =
          params_.omega > 0 ? std::pow(static_cast<double>(n), -params_.omega) : params_.alpha;
  }

  // Learn against `opponent` instead of by self-play (empty: self-play again).
  void set_opponent(Policy opponent) { opponent_ = std::move(opponent); }
  // Learn into another table (the worker copies of training_impl.h).
  void set_table(QTable& table) { table_ = &table; }
  const QTable& table() const { return *table_; }
  const LearnerParams& params() const { return params_; }

  // Plays one episode from start_state(game, rng) with exploration `epsilon`,
  // updating the table. `learner_seat` is the learner's seat against an opponent.
  EpisodeStats run_episode(Rng& rng, double epsilon, int learner_seat = 0) {
    return opponent_ ? episode_vs_opponent(rng, epsilon, learner_seat)
                     : self_play_episode(rng, epsilon);
  }

  // Q(s, m) for a move m of s in s's own frame; 0 for a state never seen.
  double q(const State& s, Move m) const {
    const Canonical c = game_.canonical(s);
    const int r = table_->find(c.bytes, c.hash);
    if (r == QTable::kNotFound) return 0.0;
    const Move cm = game_.to_canonical(m, c.transform);
    for (const QEntry& e : table_->row(r))
      if (e.move == cm) return e.q;
    return 0.0;
  }

  // The greedy move in s (not terminal), lowest canonical move on ties.
  Move greedy_move(const State& s) const { return tabula::greedy_move(game_, *table_, s); }

 private:
  struct Step {
    int row, index;
    double reward;
    int next_row;  // QTable::kNotFound when the episode ended in a terminal state
    double sign;   // +1 the same player decides in the next state, -1 the opponent
    bool greedy;
  };

  // The row of non-terminal s, created (moves in the canonical frame) if new.
  int row_for(const State& s, const Canonical& c) {
    const int r = table_->find(c.bytes, c.hash);
    if (r != QTable::kNotFound) return r;
    typename G::Moves moves;
    game_.legal_moves(s, moves);
    // Insertion sort: move lists are short, and std::sort on a small fixed array
    // trips GCC 12's -Warray-bounds.
    for (int i = 0; i < moves.size(); ++i) {
      const Move m = game_.to_canonical(moves[i], c.transform);
      int j = i;
      for (; j > 0 && moves[j - 1] > m; --j) moves[j] = moves[j - 1];
      moves[j] = m;
    }
    return table_->insert(c.bytes, c.hash, {moves.begin(), moves.end()});
  }

  double max_q(int r) const {
    const auto row = table_->row(r);
    double best = row[0].q;
    for (const QEntry& e : row.subspan(1)) best = std::max(best, e.q);
    return best;
  }

  // Epsilon-greedy choice of an entry of row r; `greedy` says whether it has the
  // highest Q (Q(lambda) cuts its trace after a non-greedy move).
  int choose(int r, double epsilon, Rng& rng, bool& greedy) const {
    const auto row = table_->row(r);
    const int n = static_cast<int>(row.size());
    if (epsilon > 0 && rng.uniform() < epsilon) {
      const int i = static_cast<int>(rng.below(static_cast<std::uint32_t>(n)));
      greedy = row[i].q >= max_q(r);
      return i;
    }
    greedy = true;
    double best = row[0].q;
    int ties = 1, pick = 0;
    for (int i = 1; i < n; ++i) {
      if (row[i].q > best) {
        best = row[i].q;
        ties = 1;
        pick = i;
      } else if (row[i].q == best) {
        ++ties;
      }
    }
    if (ties == 1) return pick;
    int k = static_cast<int>(rng.below(static_cast<std::uint32_t>(ties)));
    for (int i = pick;; ++i)
      if (row[i].q == best && k-- == 0) return i;
  }

  double weigh(double reward) const { return reward < 0 ? reward * params_.loss_weight : reward; }

  void update(int r, int i, double target) {
    QEntry& e = table_->row(r)[i];
    ++e.visits;
    const double step =
        e.visits < static_cast<std::int64_t>(step_sizes_.size())
            ? step_sizes_[e.visits]
            : (params_.omega > 0 ? std::pow(static_cast<double>(e.visits), -params_.omega)
                                 : params_.alpha);
    e.q += step * (target - e.q);
    table_->mark_dirty(r);
  }

  // One-step target, or (lambda) the bookkeeping for the backward pass.
  void learn(const Step& step) {
    if (params_.lambda > 0) {
      trajectory_.push_back(step);
      return;
    }
    const double target = step.next_row == QTable::kNotFound
                              ? step.reward
                              : step.reward + step.sign * params_.gamma * max_q(step.next_row);
    update(step.row, step.index, target);
  }

  void backward_pass() {
    double next_return = 0.0;
    for (int t = static_cast<int>(trajectory_.size()) - 1; t >= 0; --t) {
      const Step& step = trajectory_[t];
      double target = step.reward;
      if (step.next_row != QTable::kNotFound) {
        const double bootstrap = max_q(step.next_row);
        const bool traced =
            t + 1 < static_cast<int>(trajectory_.size()) && trajectory_[t + 1].greedy;
        const double rest =
            traced ? (1 - params_.lambda) * bootstrap + params_.lambda * next_return : bootstrap;
        target += step.sign * params_.gamma * rest;
      }
      update(step.row, step.index, target);
      next_return = target;
    }
    trajectory_.clear();
  }

  EpisodeStats self_play_episode(Rng& rng, double epsilon) {
    EpisodeStats stats;
    State s = start_state(game_, rng);
    if (game_.is_terminal(s)) return stats;
    Canonical c = game_.canonical(s);
    int r = row_for(s, c);
    for (int moves = 0; moves < params_.max_steps; ++moves) {
      const int mover = game_.current_player(s);
      bool greedy = true;
      const int i = choose(r, epsilon, rng, greedy);
      const Move m = game_.from_canonical(table_->row(r)[i].move, c.transform);
      const double reward = game_.apply(s, m, rng);
      ++stats.plies;
      stats.outcome += mover == 0 ? reward : -reward;
      Step step{r, i, weigh(reward), QTable::kNotFound, 1.0, greedy};
      if (!game_.is_terminal(s)) {
        c = game_.canonical(s);
        step.next_row = row_for(s, c);
        step.sign = game_.current_player(s) == mover ? 1.0 : -1.0;
      }
      learn(step);
      if (step.next_row == QTable::kNotFound) break;
      r = step.next_row;
    }
    if (params_.lambda > 0) backward_pass();
    return stats;
  }

  // The opponent moves until the learner is to move or the game ends; returns the
  // opponent's rewards from the learner's view (zero-sum).
  double opponent_moves(State& s, int learner_seat, Rng& rng, EpisodeStats& stats) {
    double reward = 0.0;
    while (!game_.is_terminal(s) && game_.current_player(s) != learner_seat) {
      const Move m = opponent_(s, rng);
      reward -= game_.apply(s, m, rng);
      ++stats.plies;
    }
    return reward;
  }

  EpisodeStats episode_vs_opponent(Rng& rng, double epsilon, int learner_seat) {
    EpisodeStats stats;
    State s = start_state(game_, rng);
    stats.outcome += opponent_moves(s, learner_seat, rng, stats);
    if (game_.is_terminal(s)) return stats;
    Canonical c = game_.canonical(s);
    int r = row_for(s, c);
    for (int moves = 0; moves < params_.max_steps; ++moves) {
      bool greedy = true;
      const int i = choose(r, epsilon, rng, greedy);
      const Move m = game_.from_canonical(table_->row(r)[i].move, c.transform);
      double reward = game_.apply(s, m, rng);
      ++stats.plies;
      reward += opponent_moves(s, learner_seat, rng, stats);
      stats.outcome += reward;
      Step step{r, i, weigh(reward), QTable::kNotFound, 1.0, greedy};
      if (!game_.is_terminal(s)) {
        c = game_.canonical(s);
        step.next_row = row_for(s, c);
      }
      learn(step);
      if (step.next_row == QTable::kNotFound) break;
      r = step.next_row;
    }
    if (params_.lambda > 0) backward_pass();
    return stats;
  }

  const G& game_;
  QTable* table_;
  LearnerParams params_;
  Policy opponent_;
  std::array<double, 4096> step_sizes_{};  // step size by visit count (no pow per update)
  std::vector<Step> trajectory_;
};

}  // namespace tabula
