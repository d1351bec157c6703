// The cost of the shared progress display (clients/cli/progress.h) in a hot loop.
// Figures: docs/benchmarks.md, "Progress display".
//   build/bench/progress_bench
// BM_Loop is the loop alone (a counter the compiler must keep); BM_Update calls
// Progress::update() on every iteration, BM_UpdateWithDetail with a detail
// function (run only when a line is drawn). The progress draws a bar into
// /dev/null at most 10 times a second, as on a terminal.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

#include "clients/cli/progress.h"

namespace {

using tabula::cli::Progress;
using tabula::cli::ProgressOptions;

struct DevNull {
  DevNull() : file(std::fopen("/dev/null", "w")) {}
  ~DevNull() { std::fclose(file); }
  std::FILE* file;
};

ProgressOptions bar_into(std::FILE* out) {
  return {.unit = "episodes",
          .total = std::int64_t{1} << 40,
          .label = "bench",
          .out = out,
          .style = ProgressOptions::Style::kBar};
}

void BM_Loop(benchmark::State& state) {
  std::int64_t done = 0;
  for (auto _ : state) benchmark::DoNotOptimize(++done);
  state.SetItemsProcessed(done);
}
BENCHMARK(BM_Loop);

void BM_Update(benchmark::State& state) {
  DevNull null;
  Progress progress(bar_into(null.file));
  std::int64_t done = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(++done);
    progress.update(done);
  }
  state.SetItemsProcessed(done);
}
BENCHMARK(BM_Update);

void BM_UpdateWithDetail(benchmark::State& state) {
  DevNull null;
  Progress progress(bar_into(null.file));
  std::int64_t done = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(++done);
    progress.update(done, [&] { return "epsilon 0.50, " + std::to_string(done) + " states"; });
  }
  state.SetItemsProcessed(done);
}
BENCHMARK(BM_UpdateWithDetail);

}  // namespace

BENCHMARK_MAIN();
