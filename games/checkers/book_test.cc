// The committed opening book (data/checkers-ntuple.book, built by `tabula book
// build` from the three-move ballots): every entry is reached from a ballot
// through the book's own positions, and every move it holds is legal there.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <string>
#include <unordered_set>
#include <vector>

#include "engine/opening_book.h"
#include "games/checkers/checkers.h"

namespace tabula::checkers {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(CheckersBook, EveryEntryIsReachedAndItsMoveIsLegal) {
  auto book = OpeningBook::deserialize(read_file(TABULA_DATA_DIR "/checkers-ntuple.book"));
  ASSERT_TRUE(book.ok()) << book.error();
  ASSERT_GT(book->size(), 100u);
  const Checkers game;
  std::vector<State> frontier;
  std::ifstream openings(TABULA_DATA_DIR "/three-move-openings.txt");
  for (std::string line; std::getline(openings, line);) {
    if (line.empty() || line[0] == '#') continue;
    frontier.push_back(*game.parse_state(line.substr(line.rfind(' ') + 1)));
  }
  ASSERT_EQ(frontier.size(), 174u);
  std::unordered_set<std::uint64_t> found;
  Rng rng(0);
  while (!frontier.empty()) {
    std::vector<State> next;
    for (const State& s : frontier) {
      const auto entry = book->probe(game.hash(s));
      if (!entry || !found.insert(entry->hash).second) continue;
      Checkers::Moves moves;
      game.legal_moves(s, moves);
      EXPECT_NE(std::find(moves.begin(), moves.end(), entry->move), moves.end()) << game.to_text(s);
      for (Move m : moves) {
        State child = s;
        game.apply(child, m, rng);
        if (!game.is_terminal(child)) next.push_back(child);
      }
    }
    frontier = std::move(next);
  }
  EXPECT_EQ(found.size(), book->size());
}

}  // namespace
}  // namespace tabula::checkers
