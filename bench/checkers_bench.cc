// Checkers move generator benchmarks (Google Benchmark). Figures and the
// command: docs/benchmarks.md, section "Checkers".
#include <benchmark/benchmark.h>

#include <vector>

#include "games/checkers/checkers.h"
#include "games/checkers/movegen.h"

namespace {

using namespace tabula::checkers;

// Perft from the start; counter "leaves" is leaf nodes per second.
void perft_benchmark(benchmark::State& state, bool bulk) {
  const int depth = static_cast<int>(state.range(0));
  std::uint64_t leaves = 0;
  for (auto _ : state) {
    leaves = perft(kStartBoard, depth, bulk);
    benchmark::DoNotOptimize(leaves);
  }
  state.counters["leaves"] = benchmark::Counter(static_cast<double>(leaves) * state.iterations(),
                                                benchmark::Counter::kIsRate);
}
void BM_PerftBulk(benchmark::State& state) {
  perft_benchmark(state, true);
}
void BM_PerftNoBulk(benchmark::State& state) {
  perft_benchmark(state, false);
}
BENCHMARK(BM_PerftBulk)->DenseRange(9, 11)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PerftNoBulk)->DenseRange(9, 10)->Unit(benchmark::kMillisecond);

// Positions from fixed-seed random games (openings, middle games, king endings).
std::vector<Board> sample_boards() {
  const Checkers game = *Checkers::create({{"repetition", "0"}, {"forty_move", "0"}});
  tabula::Rng rng(1);
  std::vector<Board> boards;
  while (boards.size() < 4096) {
    State s = game.initial_state();
    for (int ply = 0; ply < 200 && !game.is_terminal(s); ++ply) {
      boards.push_back(s.board);
      Checkers::Moves moves;
      game.legal_moves(s, moves);
      game.apply(s, moves[rng.below(static_cast<std::uint32_t>(moves.size()))], rng);
    }
  }
  return boards;
}

// generate_moves over sample positions; "moves" counts moves written per second.
void BM_Movegen(benchmark::State& state) {
  const std::vector<Board> boards = sample_boards();
  MoveBuffer buffer;
  std::size_t i = 0;
  std::int64_t moves = 0;
  for (auto _ : state) {
    generate_moves(boards[i++ & 4095], buffer);
    moves += buffer.size;
    benchmark::DoNotOptimize(buffer.moves[0]);
  }
  state.counters["moves"] =
      benchmark::Counter(static_cast<double>(moves), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Movegen);

// The Game interface: legal_moves as integer codes (what the learner calls).
void BM_LegalMovesCodes(benchmark::State& state) {
  const Checkers game;
  std::vector<State> states;
  for (const Board& b : sample_boards()) states.push_back(State{b, 0, kOngoing, {}});
  Checkers::Moves moves;
  std::size_t i = 0;
  for (auto _ : state) {
    game.legal_moves(states[i++ & 4095], moves);
    benchmark::DoNotOptimize(moves.size());
  }
}
BENCHMARK(BM_LegalMovesCodes);

}  // namespace

BENCHMARK_MAIN();
