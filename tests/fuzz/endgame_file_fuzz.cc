// Checkers endgame database files (tabula endgame build's .edb) as found on
// disk: truncated, corrupt, foreign. They open or fail with an error; one that
// opens answers probes of small positions without reading outside the file.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "games/checkers/endgame_db.h"
#include "games/checkers/notation.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = tabula::fuzz::scratch_file(
      std::string_view(reinterpret_cast<const char*>(data), size), ".edb");
  auto db = tabula::checkers::EndgameDb::open(path);
  if (!db.ok()) return 0;
  for (const char* fen :
       {"W:WK29:BK22", "B:W18:B14", "B:WK1,K2:BK32", "W:W32,K5:B1,K31", "B:W21,22:B9,K10,11"}) {
    auto board = tabula::checkers::parse_fen(fen);
    tabula::fuzz::check(board.ok(), "a fixed FEN does not parse");
    (void)(*db)->probe(*board);
    (void)(*db)->best_moves(*board);
  }
  return 0;
}
