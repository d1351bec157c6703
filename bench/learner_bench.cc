// Q-learner benchmarks (Google Benchmark). Figures: docs/benchmarks.md, "Q-learner".
//   build-*/bench/learner_bench --benchmark_min_time=2
// Self-play: tic-tac-toe episodes per second (items_per_second) with the default
// hyper-parameters, through the same TrainerOf<G> rounds `tabula train` runs, on
// one thread and merged over two. Store: saving a 1,000,000-entry table to a
// fresh database and loading it back; a lazy per-state query for comparison;
// one training checkpoint of that table once saved, with 100%, 10% or 1% of its
// states changed since the previous checkpoint (ModelRepository::save_checkpoint
// writes those rows only). The database is a SQLite file in the temporary
// folder, or TABULA_BENCH_DB (a --db URL: postgresql://... to measure
// PostgreSQL; its models are deleted first).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "engine/training_impl.h"
#include "games/tictactoe/tictactoe.h"
#include "store/database.h"
#include "store/models.h"

namespace {

using tabula::tictactoe::TicTacToe;
namespace fs = std::filesystem;

void BM_TicTacToeSelfPlay(benchmark::State& state) {
  tabula::TrainerConfig config;
  config.threads = static_cast<int>(state.range(0));
  config.horizon = 50'000'000;  // epsilon decays slowly: exploration as in a long run
  tabula::TrainerOf<TicTacToe> trainer(std::make_shared<const TicTacToe>(), config);
  tabula::QTable table;
  const std::int64_t round = tabula::DynTrainer::kRoundEpisodes * config.threads;
  std::int64_t first = 0;
  for (auto _ : state) {
    const auto stats = trainer.run_round(table, first, round);
    first += round;
    benchmark::DoNotOptimize(stats.plies);
  }
  state.SetItemsProcessed(first);
  state.counters["states"] = table.num_rows();
}
BENCHMARK(BM_TicTacToeSelfPlay)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// A table of 1,000,000 entries: 111,112 states of 9 moves (tic-tac-toe-like
// keys of 4 bytes plus a counter), random values.
tabula::QTable million_entries() {
  tabula::QTable table;
  tabula::Rng rng(1);
  std::vector<tabula::QEntry> row(9);
  for (int r = 0; table.num_entries() < 1'000'000; ++r) {
    std::string key(reinterpret_cast<const char*>(&r), sizeof r);
    for (int m = 0; m < 9; ++m)
      row[m] = {m, static_cast<std::int64_t>(rng.below(1000)), rng.uniform()};
    const std::size_t n = std::min<std::size_t>(9, 1'000'000 - table.num_entries());
    table.insert_entries(key, rng.next(), std::span(row).first(n));
  }
  return table;
}

const std::string kDbPath = (fs::temp_directory_path() / "tabula_learner_bench.db").string();

std::string bench_url() {
  const char* url = std::getenv("TABULA_BENCH_DB");
  return url && *url ? url : kDbPath;
}

// A database with no models but "bench" (model_id), open for writing.
std::unique_ptr<tabula::store::Connection> fresh_store(std::int64_t& model_id) {
  const std::string url = bench_url();
  if (url == kDbPath) {
    for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(url + suffix);
  }
  auto db = tabula::store::open_database(url, tabula::store::Access::kWrite);
  if (!db) {
    std::fprintf(stderr, "%s\n", db.error().c_str());
    std::exit(1);
  }
  (void)(*db)->exec(
      "DELETE FROM value_checkpoints; DELETE FROM training_runs; "
      "DELETE FROM q_values; DELETE FROM models");
  auto model = tabula::store::ModelRepository(**db).create("bench", "tictactoe", "{}", "{}");
  model_id = model->id;
  return std::move(db).value();
}

void BM_StoreSave1M(benchmark::State& state) {
  tabula::QTable table = million_entries();
  for (auto _ : state) {
    state.PauseTiming();
    std::int64_t id = 0;
    auto db = fresh_store(id);
    tabula::store::ModelRepository store(*db);
    table.mark_all_dirty();
    tabula::Checkpoint checkpoint;
    checkpoint.model_id = id;
    state.ResumeTiming();
    auto saved = store.save_checkpoint(checkpoint, table);
    if (!saved) state.SkipWithError(saved.error().c_str());
  }
  state.SetItemsProcessed(state.iterations() * table.num_entries());
}
BENCHMARK(BM_StoreSave1M)->Unit(benchmark::kMillisecond)->Iterations(3);

// A fresh database holding `table` as its model, saved whole; `checkpoint` says so.
std::unique_ptr<tabula::store::Connection> saved_store(tabula::QTable& table,
                                                       tabula::Checkpoint& checkpoint) {
  auto db = fresh_store(checkpoint.model_id);
  table.mark_all_dirty();
  (void)tabula::store::ModelRepository(*db).save_checkpoint(checkpoint, table);
  return db;
}

void BM_Checkpoint1M(benchmark::State& state) {
  tabula::QTable table = million_entries();
  tabula::Checkpoint checkpoint;
  auto db = saved_store(table, checkpoint);
  tabula::store::ModelRepository store(*db);
  // Every stride-th state learned something since the last checkpoint.
  const int stride = static_cast<int>(100 / state.range(0));
  std::int64_t written = 0;
  int offset = 0;  // other states each time
  for (auto _ : state) {
    state.PauseTiming();
    for (int r = offset++ % stride; r < table.num_rows(); r += stride) {
      table.row(r)[0].q += 0.125;
      ++table.row(r)[0].visits;
      table.mark_dirty(r);
      written += static_cast<std::int64_t>(table.row(r).size());
    }
    ++checkpoint.episodes;
    state.ResumeTiming();
    auto saved = store.save_checkpoint(checkpoint, table);
    if (!saved) state.SkipWithError(saved.error().c_str());
  }
  state.SetItemsProcessed(written);  // entries written per second
  state.counters["entries_written"] =
      static_cast<double>(written) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Checkpoint1M)->Arg(100)->Arg(10)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_StoreLoad1M(benchmark::State& state) {
  std::int64_t model_id = 0;
  {
    tabula::QTable table = million_entries();
    tabula::Checkpoint checkpoint;
    saved_store(table, checkpoint);
    model_id = checkpoint.model_id;
  }
  auto db = tabula::store::open_database(bench_url(), tabula::store::Access::kRead);
  tabula::store::ModelRepository store(**db);
  tabula::QTable loaded;
  for (auto _ : state) {
    auto done = store.load_table(model_id, loaded);
    if (!done) state.SkipWithError(done.error().c_str());
  }
  state.SetItemsProcessed(state.iterations() * loaded.num_entries());
  // The lazy alternative: one query per position.
  const auto start = std::chrono::steady_clock::now();
  constexpr int kQueries = 10'000;
  for (int r = 0; r < kQueries; ++r) {
    benchmark::DoNotOptimize(store.load_state(model_id, loaded.key_of(r * 11)));
  }
  state.counters["lazy_query_us"] =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() /
      kQueries;
}
BENCHMARK(BM_StoreLoad1M)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
