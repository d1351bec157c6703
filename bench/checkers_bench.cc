// Checkers move generator benchmarks (Google Benchmark). Figures and the
// command: docs/benchmarks.md, section "Checkers".
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/mlp.h"
#include "engine/pvs.h"
#include "engine/search.h"
#include "engine/value_search.h"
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

// --- the learned model's search over the 174 three-move ballots ---
//
// Each ballot position (data/three-move-openings.txt, White to move) searched
// once with the committed default weights (data/checkers-ntuple.weights, or
// TABULA_WEIGHTS), a fresh search per position: "nps" is nodes per second of
// the whole run (wall time: the search runs on one thread, and the deadline is
// wall time too), "depth" the mean depth of the last finished iteration.
// Arguments: the search (0 the baseline alpha-beta of engine/search.h, 1 the
// principal-variation search of engine/pvs.h, 2 the same on two threads, Lazy
// SMP, 3 the same on one thread with the network encoded and summed from
// scratch at every leaf, as before the incremental evaluation of
// engine/accumulator.h: 1 against 3 is its gain in one binary), then the
// limit: a depth, or 0 for 100 ms per position.

std::string data_file(const char* name) {
  return std::string(TABULA_DATA_DIR) + "/" + name;
}

const std::vector<State>& ballots() {
  static const std::vector<State> states = [] {
    const Checkers game;
    std::ifstream in(data_file("three-move-openings.txt"));
    std::vector<State> out;
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      auto state = game.parse_state(line.substr(line.rfind(' ') + 1));
      if (!state) throw std::runtime_error(state.error());
      out.push_back(*state);
    }
    return out;
  }();
  return states;
}

// A network of type Net from the file the environment variable `variable`
// names, else data/`file`.
template <class Net>
Net load_network(const char* variable, const char* file) {
  const char* path = std::getenv(variable);
  std::ifstream in(path ? std::string(path) : data_file(file), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto loaded = Net::deserialize(bytes);
  if (!loaded) throw std::runtime_error(loaded.error());
  return *std::move(loaded);
}

const tabula::NTupleNetwork& default_network() {
  static const auto net =
      load_network<tabula::NTupleNetwork>("TABULA_WEIGHTS", "checkers-ntuple.weights");
  return net;
}

template <class Search>
void search_ballots(benchmark::State& state, const Checkers& game, Search make) {
  const tabula::SearchLimits limits{static_cast<int>(state.range(1)),
                                    state.range(1) == 0 ? 0.1 : 0.0};
  std::uint64_t nodes = 0, depths = 0, searches = 0;
  double seconds = 0;
  for (auto _ : state) {
    for (const State& position : ballots()) {
      auto search = make();
      const auto start = std::chrono::steady_clock::now();
      const tabula::SearchResult result = search->search(position, limits);
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      nodes += result.nodes;
      depths += static_cast<std::uint64_t>(result.depth);
      ++searches;
      benchmark::DoNotOptimize(result.best);
    }
  }
  (void)game;
  state.counters["nps"] = static_cast<double>(nodes) / seconds;
  state.counters["depth"] = static_cast<double>(depths) / static_cast<double>(searches);
  state.counters["nodes"] = static_cast<double>(nodes) / static_cast<double>(searches);
}

// The network's value without a path: PvsSearch encodes every leaf.
struct FromScratch {
  const Checkers* game;
  const tabula::NTupleNetwork* net;
  double operator()(const State& s) const { return tabula::network_value(*game, *net, s); }
};

void BM_SearchBallots(benchmark::State& state) {
  const Checkers game;
  const tabula::NetworkEvaluation<Checkers> evaluation{&game, &default_network()};
  if (state.range(0) == 3) {
    search_ballots(state, game, [&] {
      return std::make_unique<tabula::PvsSearch<Checkers, FromScratch>>(
          game, FromScratch{&game, &default_network()});
    });
  } else if (state.range(0) == 0) {
    search_ballots(state, game, [&] {
      return std::make_unique<tabula::AlphaBeta<Checkers, tabula::NetworkEvaluation<Checkers>>>(
          game, evaluation, 18);
    });
  } else {
    const tabula::SearchConfig config{.threads = static_cast<int>(state.range(0))};
    search_ballots(state, game, [&] {
      return std::make_unique<tabula::PvsSearch<Checkers, tabula::NetworkEvaluation<Checkers>>>(
          game, evaluation, config);
    });
  }
}
BENCHMARK(BM_SearchBallots)
    ->ArgsProduct({{0, 1, 2, 3}, {0}})
    ->ArgsProduct({{0, 1, 3}, {10}})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

// The same for the small neural network of --learner mlp (engine/mlp.h), one
// thread, incremental: its weights from TABULA_MLP_WEIGHTS, else the committed
// data/checkers-mlp.weights (docs/benchmarks.md, "The small neural network
// against the n-tuple network"); then the limit as above.
const tabula::Mlp& mlp_network() {
  static const auto net = load_network<tabula::Mlp>("TABULA_MLP_WEIGHTS", "checkers-mlp.weights");
  return net;
}

void BM_SearchBallotsMlp(benchmark::State& state) {
  const Checkers game;
  const tabula::NetworkEvaluation<Checkers, tabula::Mlp> evaluation{&game, &mlp_network()};
  search_ballots(state, game, [&] {
    return std::make_unique<
        tabula::PvsSearch<Checkers, tabula::NetworkEvaluation<Checkers, tabula::Mlp>>>(game,
                                                                                       evaluation);
  });
}
BENCHMARK(BM_SearchBallotsMlp)
    ->Args({1, 0})
    ->Args({1, 10})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

// The incremental evaluation's gain where SearchBallots under load cannot
// resolve it: every ballot to depth 10 with the network from scratch and
// incremental, interleaved position by position (the order swapped each time)
// so that both meet the same load, each with one search throughout, so both
// search the same trees. "gain" is the incremental search's nodes per second
// of thread CPU time over the other's, minus 1.
double thread_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

void BM_IncrementalGain(benchmark::State& state) {
  const Checkers game;
  const tabula::NTupleNetwork& net = default_network();
  tabula::PvsSearch<Checkers, FromScratch> scratch(game, {&game, &net});
  tabula::PvsSearch<Checkers, tabula::NetworkEvaluation<Checkers>> incremental(game, {&game, &net});
  double seconds[2] = {0, 0};  // from scratch, incremental
  std::uint64_t nodes[2] = {0, 0};
  const auto timed = [&](int which, auto& search, const State& position) {
    const double start = thread_seconds();
    nodes[which] += search.search(position, {10, 0.0}).nodes;
    seconds[which] += thread_seconds() - start;
  };
  bool scratch_first = true;
  for (auto _ : state) {
    for (const State& position : ballots()) {
      if (scratch_first) timed(0, scratch, position);
      timed(1, incremental, position);
      if (!scratch_first) timed(0, scratch, position);
      scratch_first = !scratch_first;
    }
  }
  const double rate[2] = {static_cast<double>(nodes[0]) / seconds[0],
                          static_cast<double>(nodes[1]) / seconds[1]};
  state.counters["scratch_nps"] = rate[0];
  state.counters["incremental_nps"] = rate[1];
  state.counters["gain"] = rate[1] / rate[0] - 1;
}
BENCHMARK(BM_IncrementalGain)->Iterations(2)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
