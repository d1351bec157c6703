// The server's per-move JSON work (Google Benchmark): parsing a `move` request
// and writing the `state` reply, as every client move does once or twice.
// Figures: docs/benchmarks.md, "Server".
#include <benchmark/benchmark.h>

#include <string>
#include <variant>

#include "server/protocol.h"

namespace {

using namespace tabula::server::protocol;

void BM_ParseMoveRequest(benchmark::State& state) {
  const std::string frame = R"({"type":"move","game_id":"g0001951d2e3f4a5b","move":"4","id":17})";
  for (auto _ : state) {
    auto parsed = parse_request(frame);
    benchmark::DoNotOptimize(std::get_if<Request>(&parsed));
  }
}
BENCHMARK(BM_ParseMoveRequest);

void BM_WriteStateReply(benchmark::State& state) {
  StateView view;
  view.game_id = "g0001951d2e3f4a5b";
  view.game = "tictactoe";
  view.position = "X../.O./...";
  view.to_move = 0;
  view.legal_moves = {"1", "2", "3", "5", "6", "7", "8"};
  view.moves = {"0", "4"};
  view.players = {SeatView{"load"}, SeatView{"AI"}};
  view.ai = AiInfo{"q_table", "tictactoe"};
  for (auto _ : state) benchmark::DoNotOptimize(::tabula::server::protocol::state(view, "17"));
}
BENCHMARK(BM_WriteStateReply);

}  // namespace

BENCHMARK_MAIN();
