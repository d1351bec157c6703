// Iterative-deepening alpha-beta search with a transposition table, for any
// two-player Game that also provides a static evaluation (HasEvaluation). It is
// the baseline opponent `alphabeta` (engine/agent.h) that learned agents must beat.
//
// Negamax form of alpha-beta (Knuth & Moore, "An Analysis of Alpha-Beta
// Pruning", 1975) deepened one ply at a time so a time limit always leaves the
// best move of the last finished depth, the best move of the previous depth
// tried first (Slate & Atkin, "Chess 4.5", 1977). The table is keyed by the
// game's Zobrist hash(), which for games with draw rules includes the history
// that can still matter, so a table hit never imports a wrong repetition verdict.
//
// Values are from the view of the player to move. A move's value is its reward
// from apply() (the final result when it ends the game) scaled to kWinScore minus
// the ply, so faster wins score higher, plus the successor's value (negated when
// the other player moves next); at the depth limit evaluate() stands in.
//
// An oracle (engine/oracle.h, e.g. an endgame database) is asked at every node
// below the root before the table: its plies to the end become the score of a
// win found by search at that distance, so the root plays the fastest win and
// the slowest loss it knows. Its values are taken as exact even where the
// game's own draw rules (a 40-move count the state carries) would end the game
// sooner.
#pragma once

#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "engine/game.h"
#include "engine/oracle.h"

namespace tabula {

// A game whose positions have a heuristic value for the player to move, well
// inside (-kWinScore / 2, kWinScore / 2).
template <class G>
concept HasEvaluation = Game<G> && requires(const G& game, const typename G::State& state) {
  { game.evaluate(state) } -> std::convertible_to<double>;
};

struct SearchLimits {
  int depth = 0;         // maximum depth in plies; 0: no depth limit (up to kMaxDepth)
  double seconds = 0.0;  // time limit; 0: none (then depth must be given)
};

struct SearchResult {
  Move best = kNoMove;  // kNoMove iff the root is terminal
  double score = 0.0;   // value of the root for the player to move
  int depth = 0;        // deepest finished iteration
  std::uint64_t nodes = 0;
  // The oracle knew the root's exact value (probed once, for the caller: the
  // search itself asks it below the root only). An oracle closed under moves,
  // as an endgame database is, then valued every successor, so `best` is the
  // oracle's move.
  bool from_oracle = false;
};

// Scores shared by this search and engine/pvs.h: a win at ply p scores
// kSearchWinScore - p. Win scores are stored in a table relative to the node,
// so they stay right at any ply.
inline constexpr double kSearchWinScore = 1e6;
inline double score_to_table(double v, int ply) {
  return v > kSearchWinScore / 2 ? v + ply : v < -kSearchWinScore / 2 ? v - ply : v;
}
inline double score_from_table(double v, int ply) {
  return v > kSearchWinScore / 2 ? v - ply : v < -kSearchWinScore / 2 ? v + ply : v;
}
// The oracle's signed plies to the end at `ply`, scored like the search's own
// result: the game's last move is made at ply + |plies| - 1.
inline double oracle_score(int plies, int ply) {
  if (plies == 0) return 0.0;
  const double win = kSearchWinScore - (ply + std::abs(plies) - 1);
  return plies > 0 ? win : -win;
}

// The leaf evaluation by default: the game's own evaluate().
template <class G>
struct StaticEvaluation {
  const G* game;
  double operator()(const typename G::State& s) const { return game->evaluate(s); }
};

// `Evaluation` is any callable giving a position's value for the player to move
// within (-kWinScore / 2, kWinScore / 2): the game's evaluate() by default, or a
// learned value function (engine/value_search.h).
template <Game G, class Evaluation = StaticEvaluation<G>>
class AlphaBeta {
 public:
  using State = typename G::State;
  static constexpr double kWinScore = kSearchWinScore;
  static constexpr int kMaxDepth = 64;

  // The table has 2^table_bits entries of 24 bytes (6 MiB by default: the
  // server may hold one per game in progress).
  explicit AlphaBeta(const G& game, int table_bits = 18) requires
      HasEvaluation<G> && std::same_as<Evaluation, StaticEvaluation<G>>
      : AlphaBeta(game, Evaluation{&game}, table_bits) {}
  AlphaBeta(const G& game, Evaluation evaluation, int table_bits = 18)
      : game_(game),
        evaluation_(std::move(evaluation)),
        table_(std::size_t{1} << table_bits),
        mask_(table_.size() - 1) {}

  // Exact values to use below the root; nullptr: none. Not owned.
  void set_oracle(const Oracle<State>* oracle) { oracle_ = oracle; }

  SearchResult search(const State& root, SearchLimits limits) {
    SearchResult result;
    if (game_.is_terminal(root)) return result;
    result.from_oracle = oracle_ && oracle_->probe(root).has_value();
    const int max_depth = limits.depth > 0 ? std::min(limits.depth, kMaxDepth) : kMaxDepth;
    has_deadline_ = limits.seconds > 0;
    deadline_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(limits.seconds));
    nodes_ = 0;
    stopped_ = false;
    for (int depth = 1; depth <= max_depth; ++depth) {
      may_stop_ = depth > 1;  // depth 1 always finishes, so there is a move to play
      Move best = kNoMove;
      const double score = negamax(root, depth, -kInfinity, kInfinity, 0, &best);
      if (stopped_) break;  // an unfinished iteration is not trusted
      result.best = best;
      result.score = score;
      result.depth = depth;
      if (std::abs(score) > kWinScore / 2) break;  // a forced result is found
      if (has_deadline_ && Clock::now() >= deadline_) break;
    }
    result.nodes = nodes_;
    return result;
  }

 private:
  using Clock = std::chrono::steady_clock;
  static constexpr double kInfinity = std::numeric_limits<double>::infinity();
  enum Bound : std::uint8_t { kExact, kLower, kUpper };
  struct Entry {
    std::uint64_t hash = 0;
    double value = 0;
    Move move = kNoMove;
    std::int8_t depth = -1;
    Bound bound = kExact;
  };

  double negamax(const State& s, int depth, double alpha, double beta, int ply, Move* best_out) {
    if ((++nodes_ & 255) == 0 && has_deadline_ && may_stop_ && Clock::now() >= deadline_) {
      stopped_ = true;
    }
    if (stopped_) return 0.0;
    if (oracle_ && ply > 0) {
      if (const auto plies = oracle_->probe(s)) return oracle_score(*plies, ply);
    }
    if (depth == 0) return evaluation_(s);

    const std::uint64_t hash = game_.hash(s);
    Entry& entry = table_[hash & mask_];
    Move table_move = kNoMove;
    if (entry.hash == hash && entry.depth >= 0) {
      table_move = entry.move;
      if (entry.depth >= depth && ply > 0) {
        const double v = score_from_table(entry.value, ply);
        if (entry.bound == kExact || (entry.bound == kLower && v >= beta) ||
            (entry.bound == kUpper && v <= alpha)) {
          return v;
        }
      }
    }

    typename G::Moves moves;
    game_.legal_moves(s, moves);
    // The table's move first, the rest in the game's order.
    for (int i = 1; i < moves.size(); ++i) {
      if (moves[i] == table_move) std::swap(moves[0], moves[i]);
    }
    const double alpha_in = alpha;
    const int mover = game_.current_player(s);
    double best = -kInfinity;
    Move best_move = kNoMove;
    for (Move move : moves) {
      State next = s;
      const double reward = game_.apply(next, move, rng_) * (kWinScore - ply);
      double value = reward;
      if (!game_.is_terminal(next)) {
        if (game_.current_player(next) == mover) {
          value += negamax(next, depth - 1, alpha - reward, beta - reward, ply + 1, nullptr);
        } else {
          value -= negamax(next, depth - 1, reward - beta, reward - alpha, ply + 1, nullptr);
        }
      }
      if (stopped_) return 0.0;
      if (value > best) {
        best = value;
        best_move = move;
      }
      alpha = std::max(alpha, value);
      if (alpha >= beta) break;
    }
    if (best_out) *best_out = best_move;
    entry = {hash, score_to_table(best, ply), best_move, static_cast<std::int8_t>(depth),
             best <= alpha_in ? kUpper
             : best >= beta   ? kLower
                              : kExact};
    return best;
  }

  const G& game_;
  Evaluation evaluation_;
  const Oracle<State>* oracle_ = nullptr;
  std::vector<Entry> table_;
  std::size_t mask_;
  Rng rng_{0};  // deterministic games ignore it
  bool has_deadline_ = false;
  bool may_stop_ = false;
  Clock::time_point deadline_{};
  std::uint64_t nodes_ = 0;
  bool stopped_ = false;
};

}  // namespace tabula
