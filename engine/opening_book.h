// An opening book that Tabula builds itself: positions (by the game's Zobrist
// hash) with the move a deep search chose there and its score. Pure code, no
// SQL: the store keeps serialize()'s bytes beside the model's weights
// (value_books: store/models.h, ModelSource::load_value_book).
//
// Building (build_opening_book): a best-first expansion in the manner of
// drop-out expansion (T. Lincke, "Strategies for the automatic construction of
// opening books", CG 2000), from the given roots (checkers: the 174 three-move
// ballots). Every position taken from the queue is searched deeply; its best
// move's successor joins the queue one ply further, and every other move's
// successor joins with the cost of a deviation added. So the book follows
// the lines the search itself would play deepest, and the first deviations
// from them as far as the budget of searches allows. Nothing but the rules and
// the model's own search go in: no human games.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/dyn_game.h"
#include "engine/result.h"
#include "engine/search.h"

namespace tabula {

struct BookEntry {
  std::uint64_t hash = 0;
  Move move = kNoMove;
  float score = 0;  // the search's score for the player to move
  std::int16_t depth = 0;
  friend bool operator==(const BookEntry&, const BookEntry&) = default;
};

class OpeningBook {
 public:
  // Adds or replaces the entry of `entry.hash`.
  void add(const BookEntry& entry);
  std::optional<BookEntry> probe(std::uint64_t hash) const;
  std::size_t size() const { return entries_.size(); }
  const std::vector<BookEntry>& entries() const { return entries_; }

  // "TBBK1", the count, then the entries by hash (little-endian: 8 bytes
  // hash, 4 move, 4 score bits, 2 depth); deserialize names damaged bytes.
  std::string serialize() const;
  static Result<OpeningBook> deserialize(std::string_view bytes);

 private:
  std::vector<BookEntry> entries_;  // sorted by hash
};

struct BookBuildOptions {
  int searches = 1000;     // positions searched in all
  int max_plies = 12;      // from a root
  int deviation_cost = 3;  // plies a move other than the best counts for in the queue
  int threads = 1;         // positions searched at once (each with its own search)
};

// One position's deep search; called from `threads` threads at once, each
// with its own worker number 0 .. threads - 1.
using BookSearch = std::function<SearchResult(const DynState& state, int worker)>;

OpeningBook build_opening_book(const DynGame& game,
                               const std::vector<std::unique_ptr<DynState>>& roots,
                               const BookBuildOptions& options, const BookSearch& search,
                               const std::function<void(int searched)>& progress = {});

}  // namespace tabula
