// For tests that open the checkers endgame database by directory, as the
// agents, value models and the server do (AgentOptions::oracle_dir, `tabula
// serve --endgame DIR`): the database of up to N pieces, built and written where
// `tabula endgame build` would put it in that directory.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "games/checkers/endgame_build.h"
#include "games/checkers/endgame_db.h"

namespace tabula::checkers::testing {

// Writes dir/checkers-N.edb (N = `pieces`; 3 pieces build in well under a
// second), making `dir` if it is not there.
inline void write_endgame_dir(const std::string& dir, int pieces) {
  std::filesystem::create_directories(dir);
  EndgameBuildOptions options;
  options.max_pieces = pieces;
  auto solved = build_endgame(options);
  ASSERT_TRUE(solved.ok()) << solved.error();
  auto written = write_endgame_file(dir + "/" + endgame_file_name(pieces), *solved, pieces);
  ASSERT_TRUE(written.ok()) << written.error();
}

}  // namespace tabula::checkers::testing
