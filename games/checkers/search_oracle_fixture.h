// For the search tests (search_test.cc, pvs_test.cc): the 3-piece database
// written to a scratch directory and opened the way the agents open it
// (Checkers::open_oracle), with the database itself for the expected values.
#pragma once

#include <memory>

#include "games/checkers/checkers.h"
#include "games/checkers/endgame_db.h"
#include "games/checkers/endgame_test_file.h"
#include "tests/scratch_dir.h"

namespace tabula::checkers::testing {

struct OracleFixture {
  explicit OracleFixture(const char* dir_name) : dir(dir_name) {
    write_endgame_dir(dir.file(""), 3);
    db = *EndgameDb::open(dir.file(endgame_file_name(3)));
    oracle = *game.open_oracle(dir.file(""));
  }
  tabula::testing::ScratchDir dir;
  Checkers game{Rules{false, false}};
  std::shared_ptr<const EndgameDb> db;
  std::shared_ptr<const Oracle<State>> oracle;
};

// A search's score of a position the database values `v` (the game's last
// move is made at ply v.plies - 1), with the search's `win_score`.
inline double database_score(const EndgameValue& v, double win_score) {
  const double win = win_score - (v.plies - 1);
  return v.outcome == EndgameOutcome::kDraw ? 0.0 : v.outcome == EndgameOutcome::kWin ? win : -win;
}

}  // namespace tabula::checkers::testing
