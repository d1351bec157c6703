// The checkers endgame database as the search reads it: probes per second and
// the search's speed with the database as its oracle, for the packed file
// (format 1: every value in place) against the compressed one (format 2: zstd
// blocks behind a cache). Figures and the command: docs/benchmarks.md,
// "Checkers endgame databases".
//
// TABULA_ENDGAME_DIRS=PACKED_DIR:COMPRESSED_DIR names two directories holding
// the same database in the two formats (e.g. the 6-piece file and its packed
// image); without it the 4-piece database is built (about 5 s) and written in
// both formats under /tmp/tabula-endgame-bench.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/pvs.h"
#include "engine/rng.h"
#include "games/checkers/checkers.h"
#include "games/checkers/endgame_db.h"

namespace {

using namespace tabula::checkers;

// [packed dir, compressed dir]
const std::vector<std::string>& database_dirs() {
  static const std::vector<std::string> dirs = [] {
    if (const char* given = std::getenv("TABULA_ENDGAME_DIRS")) {
      const std::string text(given);
      const auto colon = text.find(':');
      if (colon == std::string::npos)
        throw std::runtime_error("TABULA_ENDGAME_DIRS=PACKED:COMPRESSED");
      return std::vector<std::string>{text.substr(0, colon), text.substr(colon + 1)};
    }
    const std::string root = "/tmp/tabula-endgame-bench";
    EndgameBuildOptions build;
    build.max_pieces = 4;
    build.threads = 2;
    auto solved = build_endgame(build);
    if (!solved) throw std::runtime_error(solved.error());
    std::vector<std::string> out;
    for (const auto format : {EndgameFormat::kPacked, EndgameFormat::kCompressed}) {
      const std::string dir = root + (format == EndgameFormat::kPacked ? "/packed" : "/compressed");
      std::filesystem::create_directories(dir);
      auto written =
          write_endgame_file(dir + "/" + endgame_file_name(4), *solved, 4, {.format = format});
      if (!written) throw std::runtime_error(written.error());
      out.push_back(dir);
    }
    return out;
  }();
  return dirs;
}

std::shared_ptr<const EndgameDb> open_database(int format) {
  auto db = EndgameDb::open_in(database_dirs()[static_cast<std::size_t>(format)]);
  if (!db || !*db) throw std::runtime_error("no endgame database in " + database_dirs()[format]);
  return *db;
}

// Positions reached by random games from the start until `pieces` remain (a
// search's endgames, not uniform placements), seeded.
std::vector<State> positions_with(int pieces, int count) {
  const Checkers game;
  tabula::Rng rng(27);
  std::vector<State> out;
  while (static_cast<int>(out.size()) < count) {
    State s = game.initial_state();
    while (!game.is_terminal(s) && signature_of(s.board).pieces() > pieces) {
      Checkers::Moves moves;
      game.legal_moves(s, moves);
      game.apply(s, moves[rng.below(static_cast<std::uint32_t>(moves.size()))], rng);
    }
    if (!game.is_terminal(s) && signature_of(s.board).pieces() == pieces) out.push_back(s);
  }
  return out;
}

// Arg: 0 packed, 1 compressed. Random placements of the database's largest
// signatures: the worst case for a cache (no two probes alike).
void BM_EndgameProbeRandom(benchmark::State& state) {
  const auto db = open_database(static_cast<int>(state.range(0)));
  std::vector<SignatureIndex> indices;
  for (const Signature& s : signatures_up_to(db->max_pieces()))
    if (s.pieces() == db->max_pieces()) indices.emplace_back(s);
  tabula::Rng rng(1);
  for (auto _ : state) {
    const SignatureIndex& index = indices[rng.below(static_cast<std::uint32_t>(indices.size()))];
    const Board board = index.board(rng.next() % index.size());
    benchmark::DoNotOptimize(db->probe(board));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EndgameProbeRandom)->Arg(0)->Arg(1);

// Arg: 0 packed, 1 compressed. The principal-variation search with the
// database as its oracle, 100 ms on each of 40 positions of two pieces more
// than the database holds: nodes per second and mean depth.
void BM_EndgameSearch(benchmark::State& state) {
  const Checkers game;
  auto oracle = game.open_oracle(database_dirs()[static_cast<std::size_t>(state.range(0))]);
  if (!oracle || !*oracle) throw std::runtime_error("no oracle");
  const int pieces = open_database(0)->max_pieces() + 2;
  const auto positions = positions_with(pieces, 40);
  // The game's hand-written evaluation: the oracle's cost, not a network's, is measured.
  const auto material = [&game](const State& s) { return game.evaluate(s); };
  std::uint64_t nodes = 0, depths = 0, searches = 0;
  double seconds = 0;
  for (auto _ : state) {
    for (const State& position : positions) {
      tabula::PvsSearch<Checkers, decltype(material)> search(game, material, {});
      search.set_oracle(oracle->get());
      const auto start = std::chrono::steady_clock::now();
      const auto result = search.search(position, {0, 0.1});
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      nodes += result.nodes;
      depths += static_cast<std::uint64_t>(result.depth);
      ++searches;
    }
  }
  state.counters["nps"] = static_cast<double>(nodes) / seconds;
  state.counters["depth"] = static_cast<double>(depths) / static_cast<double>(searches);
}
BENCHMARK(BM_EndgameSearch)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
