// TrainerOf<G>: DynTrainer for a concrete game, built by DynGameOf<G>::make_trainer.
//
// Parallel self-play is MERGED, not sharded: for one round each of N worker
// threads runs its share of the episodes with its own QLearner on a private copy
// of the table (no shared mutable state, so no data race and no locks in the hot
// loop), then the main thread merges the copies into the table in worker order:
// each (s,a) a worker updated takes the visit-weighted mean of the workers' Q
// values (weights: the visits each added this round) and the summed visits; rows a
// worker discovered are added. With one thread the learner works on the table
// directly. Both are deterministic for a given seed and thread count; a sharded
// table with locks would not be (the interleaving of updates would depend on
// timing). The cost is staleness within a round, which kRoundEpisodes bounds.
#pragma once

#include <barrier>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "engine/game.h"
#include "engine/qlearner.h"
#include "engine/solver.h"
#include "engine/trainer.h"

namespace tabula {

template <Game G>
class TrainerOf final : public DynTrainer {
 public:
  using State = typename G::State;

  TrainerOf(std::shared_ptr<const G> game, TrainerConfig config)
      : game_(std::move(game)),
        config_(std::move(config)),
        start_(config_.threads),
        finish_(config_.threads),
        stats_(config_.threads) {
    for (int w = 0; w < config_.threads; ++w) {
      workers_.push_back(std::make_unique<Worker>(*game_, config_));
    }
    // Threads 1..N-1 live as long as the trainer and meet the caller's thread at
    // two barriers per round (starting a thread per round costs as much as a
    // round of tic-tac-toe).
    for (int w = 1; w < config_.threads; ++w) {
      pool_.emplace_back([this, w] {
        for (;;) {
          start_.arrive_and_wait();
          if (quit_) return;
          stats_[w] = run_worker(w, workers_[w]->copy, round_first_, round_count_);
          finish_.arrive_and_wait();
        }
      });
    }
  }

  ~TrainerOf() override {
    quit_ = true;
    if (!pool_.empty()) start_.arrive_and_wait();
    for (auto& thread : pool_) thread.join();
  }

  RoundStats run_round(QTable& table, std::int64_t first_episode, std::int64_t count) override {
    const int threads = config_.threads;
    if (threads == 1) return run_worker(0, table, first_episode, count);
    for (auto& worker : workers_) {
      worker->copy = table;  // reuses the copy's capacity: no allocation once warm
      worker->copy.clear_dirty();
    }
    base_rows_ = table.num_rows();
    base_visits_.clear();
    entry_offsets_.clear();
    for (int r = 0; r < base_rows_; ++r) {
      entry_offsets_.push_back(base_visits_.size());
      for (const QEntry& e : table.row(r)) base_visits_.push_back(e.visits);
    }
    round_first_ = first_episode;
    round_count_ = count;
    start_.arrive_and_wait();  // the barrier orders these writes before the workers' reads
    stats_[0] = run_worker(0, workers_[0]->copy, first_episode, count);
    finish_.arrive_and_wait();
    RoundStats total;
    for (int w = 0; w < threads; ++w) {
      merge(table, workers_[w]->copy);
      total.episodes += stats_[w].episodes;
      total.plies += stats_[w].plies;
      total.outcome += stats_[w].outcome;
    }
    return total;
  }

 private:
  struct Worker {
    Worker(const G& game, const TrainerConfig& config) : learner(game, copy, config.params) {
      switch (config.opponent) {
        case OpponentKind::kSelf:
          break;
        case OpponentKind::kRandom:
          learner.set_opponent([&game](const State& s, Rng& rng) {
            typename G::Moves moves;
            game.legal_moves(s, moves);
            return moves[static_cast<int>(rng.below(static_cast<std::uint32_t>(moves.size())))];
          });
          break;
        case OpponentKind::kMinimax:
          // A uniformly random optimal move, like the `minimax` agent. Each worker
          // owns its solver (the solver's cache is not shared between threads).
          solver.emplace(game);
          learner.set_opponent([this](const State& s, Rng& rng) {
            auto best = solver->optimal_moves(s);
            assert(best.ok());  // training.cc checked the game is solvable
            return (*best)[static_cast<int>(rng.below(static_cast<std::uint32_t>(best->size())))];
          });
          break;
        case OpponentKind::kModel: {
          const QTable* opponent = config.opponent_table.get();
          learner.set_opponent(
              [&game, opponent](const State& s, Rng&) { return greedy_move(game, *opponent, s); });
          break;
        }
      }
    }
    QTable copy;
    QLearner<G> learner;
    std::optional<Solver<G>> solver;
  };

  // Worker w plays the episodes first + w, first + w + threads, ... below first +
  // count; episode e draws from its own stream (seed, e), explores with
  // epsilon_at(e) and, against an opponent, takes seat e % 2, so both seats are
  // learned. Per-episode streams make a one-thread run independent of how it is
  // cut into rounds and checkpoints.
  RoundStats run_worker(int w, QTable& table, std::int64_t first, std::int64_t count) {
    Worker& worker = *workers_[w];
    worker.learner.set_table(table);
    const Rng base(config_.seed);
    RoundStats stats;
    for (std::int64_t e = first + w; e < first + count; e += config_.threads) {
      if (config_.stop && config_.stop->load(std::memory_order_relaxed)) break;
      Rng rng = base.fork(static_cast<std::uint64_t>(e));
      const EpisodeStats episode =
          worker.learner.run_episode(rng, epsilon_at(config_.params, e, config_.horizon),
                                     G::kNumPlayers == 2 ? int(e % 2) : 0);
      ++stats.episodes;
      stats.plies += episode.plies;
      stats.outcome += episode.outcome;
    }
    return stats;
  }

  // Folds a worker's copy into `table` (see the file comment).
  void merge(QTable& table, QTable& copy) {
    const int base_rows = base_rows_;
    for (int r : copy.dirty_rows()) {
      if (r >= base_rows) continue;
      auto mine = table.row(r);
      const auto theirs = copy.row(r);
      const std::size_t offset = entry_offsets_[r];
      for (std::size_t j = 0; j < mine.size(); ++j) {
        const std::int64_t added = theirs[j].visits - base_visits_[offset + j];
        if (added <= 0) continue;
        const std::int64_t earlier = mine[j].visits - base_visits_[offset + j];
        mine[j].q = earlier == 0 ? theirs[j].q
                                 : (static_cast<double>(earlier) * mine[j].q +
                                    static_cast<double>(added) * theirs[j].q) /
                                       static_cast<double>(earlier + added);
        mine[j].visits += added;
      }
      table.mark_dirty(r);
    }
    for (int r = base_rows; r < copy.num_rows(); ++r) {
      const int found = table.find(copy.key_of(r), copy.hash_of(r));
      if (found == QTable::kNotFound) {
        table.mark_dirty(table.insert_entries(copy.key_of(r), copy.hash_of(r), copy.row(r)));
        continue;
      }
      auto mine = table.row(found);
      const auto theirs = copy.row(r);
      for (std::size_t j = 0; j < mine.size(); ++j) {
        const std::int64_t added = theirs[j].visits, earlier = mine[j].visits;
        if (added == 0) continue;
        mine[j].q =
            (static_cast<double>(earlier) * mine[j].q + static_cast<double>(added) * theirs[j].q) /
            static_cast<double>(earlier + added);
        mine[j].visits += added;
      }
      table.mark_dirty(found);
    }
  }

  std::shared_ptr<const G> game_;
  TrainerConfig config_;
  std::vector<std::unique_ptr<Worker>> workers_;
  std::barrier<> start_, finish_;
  std::vector<RoundStats> stats_;
  std::int64_t round_first_ = 0, round_count_ = 0;
  bool quit_ = false;              // read by the workers after start_, like the round
  std::vector<std::thread> pool_;  // last: joined before the rest is destroyed
  // The table before the round: its rows, each row's first entry in base_visits_,
  // and every entry's visits.
  int base_rows_ = 0;
  std::vector<std::size_t> entry_offsets_;
  std::vector<std::int64_t> base_visits_;
};

}  // namespace tabula
