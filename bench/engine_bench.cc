// Engine micro-benchmarks (Google Benchmark). Figures: docs/benchmarks.md.
#include <benchmark/benchmark.h>

#include "engine/solver.h"
#include "games/tictactoe/tictactoe.h"

namespace {

using tabula::tictactoe::TicTacToe;

void BM_TicTacToeSolve(benchmark::State& state) {
  TicTacToe game;
  for (auto _ : state) {
    tabula::Solver<TicTacToe> solver(game);
    benchmark::DoNotOptimize(solver.value(game.initial_state()));
  }
}
BENCHMARK(BM_TicTacToeSolve)->Unit(benchmark::kMillisecond);

void BM_TicTacToeCanonical(benchmark::State& state) {
  TicTacToe game;
  auto s = *game.parse_state("XO./.X./..O");
  for (auto _ : state) benchmark::DoNotOptimize(game.canonical(s));
}
BENCHMARK(BM_TicTacToeCanonical);

}  // namespace

BENCHMARK_MAIN();
