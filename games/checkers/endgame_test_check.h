// Shared by the endgame tests: the database built once per test binary, and
// the check of random positions against the forward search.
#pragma once

#include <gtest/gtest.h>

#include <map>
#include <memory>

#include "engine/rng.h"
#include "games/checkers/endgame_build.h"
#include "games/checkers/endgame_db.h"
#include "games/checkers/endgame_test_solver.h"
#include "games/checkers/notation.h"

namespace tabula::checkers::testing {

// The database of up to `pieces` pieces, built in memory on first use.
inline const EndgameDb& database(int pieces) {
  static std::map<int, std::shared_ptr<const EndgameDb>> built;
  auto& db = built[pieces];
  if (!db) {
    EndgameBuildOptions options;
    options.max_pieces = pieces;
    options.threads = 2;
    auto solved = build_endgame(options);
    EXPECT_TRUE(solved.ok()) << solved.error();
    db = EndgameDb::from_solved(*solved, pieces);
  }
  return *db;
}

// `samples` random positions of every signature of min_pieces..max_pieces
// pieces (all of a smaller one), half with Black and half with White to move: a win in p plies
// must be forced within p and not within p - 1, a loss in p likewise, and a
// draw must have no forced result within `draw_depth` plies.
inline void check_against_forward_search(const EndgameDb& db, int min_pieces, int max_pieces,
                                         int samples, int draw_depth) {
  Rng rng(2007);
  ForwardSolver solver;
  for (const Signature& s : signatures_up_to(max_pieces)) {
    if (s.pieces() < min_pieces) continue;
    const SignatureIndex index(s);
    const bool all = index.size() <= static_cast<std::uint64_t>(samples);
    const std::uint64_t count = all ? index.size() : static_cast<std::uint64_t>(samples);
    std::map<EndgameOutcome, int> seen;
    for (std::uint64_t n = 0; n < count; ++n) {
      const std::uint64_t i = all ? n : rng.next() % index.size();
      const Board b = n % 2 == 0 ? index.board(i) : flip(index.board(i));
      const auto v = db.probe(b);
      ASSERT_TRUE(v.has_value()) << board_to_fen(b);
      ++seen[v->outcome];
      const std::string where = to_string(s) + " " + board_to_fen(b) +
                                " (database: " + outcome_name(v->outcome) + " " +
                                std::to_string(v->plies) + ")";
      switch (v->outcome) {
        case EndgameOutcome::kWin:
          ASSERT_TRUE(solver.wins_within(b, v->plies)) << where;
          ASSERT_FALSE(solver.wins_within(b, v->plies - 1)) << where;
          break;
        case EndgameOutcome::kLoss:
          ASSERT_TRUE(solver.loses_within(b, v->plies)) << where;
          if (v->plies > 0) {
            ASSERT_FALSE(solver.loses_within(b, v->plies - 1)) << where;
          }
          break;
        case EndgameOutcome::kDraw:
          ASSERT_FALSE(solver.wins_within(b, draw_depth)) << where;
          ASSERT_FALSE(solver.loses_within(b, draw_depth)) << where;
          break;
      }
    }
    // Later signatures reach into earlier ones: keep the cache up to ~200 MB.
    if (solver.cached() > (std::size_t{1} << 23)) solver.clear();
  }
}

}  // namespace tabula::checkers::testing
