// The learned models' search: principal-variation search (Marsland &
// Campbell, "Parallel search of strongly ordered game trees", 1982) in
// iterative deepening with aspiration windows, for any two-player Game, with
// any leaf evaluation (the n-tuple network by default, engine/value_search.h).
// It plays what engine/search.h's baseline alpha-beta plays, better and deeper:
//  - moves ordered by the table's move, two killer moves per ply and the
//    history heuristic (Schaeffer, "The history heuristic and alpha-beta search
//    enhancements in practice", 1989);
//  - no horizon inside a forced sequence: a game that says which positions are
//    not quiet (HasQuietness; checkers: a capture is pending, and captures are
//    forced) has them searched on at the depth limit until one is quiet;
//  - late quiet moves reduced by a ply (re-searched at full depth when they
//    turn out better than the best so far);
//  - an evaluation that keeps state along the path (PathEvaluation: the
//    n-tuple network's indices, updated by the cells each move changes,
//    engine/accumulator.h) is given each move as the search makes it;
//  - a transposition table sized in MiB (engine/transposition.h), shared by
//    `threads` searching the same root at once (Lazy SMP: the helpers start at
//    staggered depths and fill the table the main thread reads; its result is
//    the search's).
//
// SearchLimits and SearchResult are those of engine/search.h: the deadline is
// checked inside the search every 256 nodes, and the result is always that of
// the last iteration that finished (depth 1 always finishes). Scores, win
// scores and the oracle are as in engine/search.h.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "engine/game.h"
#include "engine/oracle.h"
#include "engine/search.h"
#include "engine/transposition.h"

namespace tabula {

// An evaluation with state along the search path: path(plies) makes one for a
// worker; the search sets ply 0 to the root, pushes each position it enters
// at ply + 1 (the positions stay alive while the search is below them), and
// reads a leaf's value at its ply. The values are those of the evaluation's
// operator() (engine/accumulator.h).
template <class E, class State>
concept PathEvaluation = requires(const E& e) {
  e.path(1);
}
&&requires(decltype(std::declval<const E&>().path(1)) path, const State& s, int ply) {
  path.set(s);
  path.push(ply, s);
  { path.value(ply) } -> std::convertible_to<double>;
};

// The type of E's path, or an empty one without.
template <class E, class State>
struct EvaluationPath {
  struct type {};
};
template <class E, class State>
requires PathEvaluation<E, State>
struct EvaluationPath<E, State> {
  using type = decltype(std::declval<const E&>().path(1));
};

struct SearchConfig {
  int hash_mb = 16;        // the transposition table
  int threads = 1;         // searching the root at once (1: no helpers)
  bool reductions = true;  // late move reductions
};

template <Game G, class Evaluation>
class PvsSearch {
 public:
  using State = typename G::State;
  static constexpr double kWinScore = kSearchWinScore;
  static constexpr int kMaxDepth = 64;
  static constexpr int kMaxPly = 128;  // depth plus the quiescence's forced lines
  static constexpr bool kIncremental = PathEvaluation<Evaluation, State>;

  PvsSearch(const G& game, Evaluation evaluation, SearchConfig config = {})
      : game_(game), evaluation_(std::move(evaluation)), config_(config), table_(config.hash_mb) {}

  void set_oracle(const Oracle<State>* oracle) { oracle_ = oracle; }
  const SearchConfig& config() const { return config_; }

  SearchResult search(const State& root, SearchLimits limits) {
    SearchResult result;
    if (game_.is_terminal(root)) return result;
    result.from_oracle = oracle_ && oracle_->probe(root).has_value();
    const int max_depth = limits.depth > 0 ? std::min(limits.depth, kMaxDepth) : kMaxDepth;
    Shared shared;
    shared.has_deadline = limits.seconds > 0;
    shared.deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(limits.seconds));
    table_.new_search();
    const int helpers = std::max(0, config_.threads - 1);
    workers_.resize(helpers + 1);
    for (auto& worker : workers_) {
      if (!worker) {
        worker = std::make_unique<Worker>();
        if constexpr (kIncremental) worker->path.emplace(evaluation_.path(kMaxPly));
      }
      worker->reset();
    }
    std::vector<std::thread> threads;
    for (int h = 1; h <= helpers; ++h) {
      threads.emplace_back([&, h] {
        Worker& w = *workers_[h];
        // Staggered depths: half the helpers a ply ahead of the main thread.
        for (int depth = 1 + h % 2; depth <= kMaxDepth && !shared.done.load(); ++depth) {
          iterate(w, shared, root, depth, nullptr);
          if (w.stopped) break;
        }
      });
    }
    Worker& main = *workers_[0];
    double previous = 0;
    for (int depth = 1; depth <= max_depth; ++depth) {
      main.may_stop = depth > 1;  // depth 1 always finishes, so there is a move to play
      RootResult iteration;
      iterate(main, shared, root, depth, &iteration, depth >= 4 ? &previous : nullptr);
      if (main.stopped) break;  // an unfinished iteration is not trusted
      result.best = iteration.best;
      result.score = previous = iteration.score;
      result.depth = depth;
      if (std::abs(iteration.score) > kWinScore / 2) break;  // a forced result is found
      if (shared.has_deadline && Clock::now() >= shared.deadline) break;
    }
    shared.done = true;
    for (auto& thread : threads) thread.join();
    for (const auto& worker : workers_) result.nodes += worker->nodes;
    return result;
  }

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr double kInfinity = std::numeric_limits<double>::infinity();
  static constexpr int kHistoryBits = 12;

  struct Shared {
    std::atomic<bool> done{false};
    bool has_deadline = false;
    Clock::time_point deadline{};
  };
  using Path = typename EvaluationPath<Evaluation, State>::type;

  struct RootResult {
    Move best = kNoMove;
    double score = 0;
  };
  struct Worker {
    std::uint64_t nodes = 0;
    bool stopped = false;
    bool may_stop = true;
    Move killers[kMaxPly][2];
    std::int32_t history[2][1 << kHistoryBits];
    Rng rng{0};                // deterministic games ignore it
    std::optional<Path> path;  // kIncremental: the evaluation's, ply by ply
    void reset() {
      nodes = 0;
      stopped = false;
      may_stop = true;
      for (auto& k : killers) k[0] = k[1] = kNoMove;
      for (auto& side : history)
        for (auto& h : side) h /= 8;  // keep a little of the last search's ordering
    }
  };

  static std::uint32_t history_slot(Move move) {
    return (static_cast<std::uint32_t>(move) * 2654435761u) >> (32 - kHistoryBits);
  }

  // One iteration at `depth`; with `around`, an aspiration window about the
  // last iteration's score, widened until the score falls inside it.
  void iterate(Worker& w, Shared& shared, const State& root, int depth, RootResult* out,
               const double* around = nullptr) {
    double delta = 0.05;
    double alpha = -kInfinity, beta = kInfinity;
    if (around && std::abs(*around) < kWinScore / 2) {
      alpha = *around - delta;
      beta = *around + delta;
    }
    if constexpr (kIncremental) w.path->set(root);
    for (;;) {
      Move best = kNoMove;
      const double score = negamax(w, shared, root, depth, alpha, beta, 0, true, &best);
      if (w.stopped) return;
      if (score <= alpha && alpha > -kInfinity) {
        delta *= 4;
        alpha = delta > 1 ? -kInfinity : score - delta;
        continue;
      }
      if (score >= beta && beta < kInfinity) {
        delta *= 4;
        beta = delta > 1 ? kInfinity : score + delta;
        continue;
      }
      if (out) *out = {best, score};
      return;
    }
  }

  bool should_stop(Worker& w, Shared& shared) {
    if (w.stopped) return true;
    if ((++w.nodes & 255) == 0) {
      if (shared.done.load(std::memory_order_relaxed) && &w != workers_[0].get()) w.stopped = true;
      if (shared.has_deadline && w.may_stop && Clock::now() >= shared.deadline) w.stopped = true;
    }
    return w.stopped;
  }

  double negamax(Worker& w, Shared& shared, const State& s, int depth, double alpha, double beta,
                 int ply, bool pv, Move* best_out) {
    if (should_stop(w, shared)) return 0.0;
    if (oracle_ && ply > 0) {
      if (const auto plies = oracle_->probe(s)) return oracle_score(*plies, ply);
    }
    bool quiet = true;
    if constexpr (HasQuietness<G>) quiet = game_.is_quiet(s);
    if ((depth <= 0 && quiet) || ply >= kMaxPly - 1) return evaluate(w, s, ply);
    depth = std::max(depth, 0);

    const std::uint64_t hash = game_.hash(s);
    TableHit hit;
    Move table_move = kNoMove;
    if (table_.probe(hash, hit)) {
      table_move = hit.move;
      if (hit.depth >= depth && ply > 0 && !pv) {
        const double v = score_from_table(hit.value, ply);
        if (hit.bound == Bound::kExact || (hit.bound == Bound::kLower && v >= beta) ||
            (hit.bound == Bound::kUpper && v <= alpha)) {
          return v;
        }
      }
    }

    typename G::Moves moves;
    game_.legal_moves(s, moves);
    const int mover = game_.current_player(s);
    order(w, moves, table_move, ply, mover);

    const double alpha_in = alpha;
    double best = -kInfinity;
    Move best_move = kNoMove;
    for (int i = 0; i < moves.size(); ++i) {
      const Move move = moves[i];
      State next = s;
      const double reward = game_.apply(next, move, w.rng) * (kWinScore - ply);
      double value = reward;
      if (!game_.is_terminal(next)) {
        if constexpr (kIncremental) w.path->push(ply, next);
        const bool same = game_.current_player(next) == mover;
        // The child's value for this node's mover in the window (a, b).
        const auto child = [&](int child_depth, double a, double b, bool child_pv) {
          return same ? reward + negamax(w, shared, next, child_depth, a - reward, b - reward,
                                         ply + 1, child_pv, nullptr)
                      : reward - negamax(w, shared, next, child_depth, reward - b, reward - a,
                                         ply + 1, child_pv, nullptr);
        };
        const bool first = i == 0;
        if (first) {
          value = child(depth - 1, alpha, beta, pv);
        } else {
          int reduction = 0;
          if (config_.reductions && quiet && depth >= 3 && i >= 3 && move != w.killers[ply][0] &&
              move != w.killers[ply][1]) {
            bool child_quiet = true;
            if constexpr (HasQuietness<G>) child_quiet = game_.is_quiet(next);
            if (child_quiet) reduction = i >= 8 && depth >= 6 ? 2 : 1;
          }
          // A null window: is the move better than the best so far?
          const double null_beta = std::nextafter(alpha, kInfinity);
          value = child(depth - 1 - reduction, alpha, null_beta, false);
          if (value > alpha && reduction > 0) value = child(depth - 1, alpha, null_beta, false);
          if (value > alpha && value < beta && pv) value = child(depth - 1, alpha, beta, true);
        }
      }
      if (w.stopped) return 0.0;
      if (value > best) {
        best = value;
        best_move = move;
      }
      if (value > alpha) {
        alpha = value;
        if (alpha >= beta) {
          if (quiet) {  // a quiet move that refutes: remember it for the siblings
            if (w.killers[ply][0] != move) {
              w.killers[ply][1] = w.killers[ply][0];
              w.killers[ply][0] = move;
            }
            auto& h = w.history[mover & 1][history_slot(move)];
            h += depth * depth;
            if (h > (1 << 24)) {
              for (auto& side : w.history)
                for (auto& x : side) x /= 2;
            }
          }
          break;
        }
      }
    }
    if (best_out) *best_out = best_move;
    table_.store(hash, best_move, score_to_table(best, ply), depth,
                 best <= alpha_in ? Bound::kUpper
                 : best >= beta   ? Bound::kLower
                                  : Bound::kExact);
    return best;
  }

  double evaluate(Worker& w, const State& s, int ply) {
    if constexpr (kIncremental) {
      return w.path->value(ply);
    } else {
      return evaluation_(s);
    }
  }

  // The table's move, then the killers, then the rest by history score.
  void order(const Worker& w, typename G::Moves& moves, Move table_move, int ply, int mover) const {
    const int n = moves.size();
    if (n < 2) return;
    std::int64_t score[G::Moves::kCapacity];
    for (int i = 0; i < n; ++i) {
      const Move m = moves[i];
      score[i] = m == table_move          ? std::int64_t{1} << 40
                 : m == w.killers[ply][0] ? std::int64_t{1} << 34
                 : m == w.killers[ply][1] ? std::int64_t{1} << 33
                                          : w.history[mover & 1][history_slot(m)];
    }
    for (int i = 1; i < n; ++i) {  // insertion sort, stable: ties keep the game's order
      const Move m = moves[i];
      const std::int64_t sc = score[i];
      int j = i - 1;
      while (j >= 0 && score[j] < sc) {
        moves[j + 1] = moves[j];
        score[j + 1] = score[j];
        --j;
      }
      moves[j + 1] = m;
      score[j + 1] = sc;
    }
  }

  const G& game_;
  Evaluation evaluation_;
  SearchConfig config_;
  const Oracle<State>* oracle_ = nullptr;
  TranspositionTable table_;
  std::vector<std::unique_ptr<Worker>> workers_;
};

}  // namespace tabula
