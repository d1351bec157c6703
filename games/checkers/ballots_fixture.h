// For the evaluation tests (incremental_eval_test.cc, mlp_eval_test.cc): the
// 174 three-move ballots of data/three-move-openings.txt as positions. The
// test defines TABULA_DATA_DIR (games/checkers/CMakeLists.txt).
#pragma once

#include <fstream>
#include <string>
#include <vector>

#include "games/checkers/checkers.h"

namespace tabula::checkers::testing {

inline std::vector<State> ballots(const Checkers& game) {
  std::vector<State> out;
  std::ifstream in(TABULA_DATA_DIR "/three-move-openings.txt");
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    out.push_back(*game.parse_state(line.substr(line.rfind(' ') + 1)));
  }
  return out;
}

}  // namespace tabula::checkers::testing
