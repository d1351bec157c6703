// PDN game files as users bring them. Invariant: what reads is written back as
// PDN that reads to the same games (moves, result, the tags' values).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "games/checkers/pdn.h"
#include "tests/fuzz/fuzz_check.h"

using tabula::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const tabula::checkers::Checkers game;
  auto read =
      tabula::checkers::read_pdn(game, std::string_view(reinterpret_cast<const char*>(data), size));
  if (!read.ok()) return 0;
  for (const auto& pdn : *read) {
    const std::string written = tabula::checkers::write_pdn(game, pdn);
    auto again = tabula::checkers::read_pdn(game, written);
    check(again.ok() && again->size() == 1, "written PDN does not read back as one game");
    check((*again)[0].moves == pdn.moves, "written PDN has other moves");
    check((*again)[0].result == pdn.result, "written PDN has another result");
    for (const auto& [name, value] : pdn.tags) {
      if (name == "Result" || name == "SetUp" || name == "FEN") continue;  // written from fields
      const std::string* back = (*again)[0].tag(name);
      check(back && *back == *pdn.tag(name), "written PDN has another value of a tag");
    }
  }
  return 0;
}
