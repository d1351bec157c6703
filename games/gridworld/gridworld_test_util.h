// Helpers shared by the grid-world tests, including the independent oracle they
// check against: shortest paths by breadth-first search.
#pragma once

#include <gtest/gtest.h>

#include <deque>
#include <vector>

#include "games/gridworld/gridworld.h"

namespace tabula::gridworld::test_util {

inline GridWorld make(const GameParams& params = {}) {
  auto game = GridWorld::create(params);
  EXPECT_TRUE(game.ok()) << game.error();
  return std::move(game).value();
}

inline State at(const GridWorld& game, const char* text) {
  auto state = game.parse_state(text);
  EXPECT_TRUE(state.ok()) << state.error();
  return *state;
}

// Shortest-path distance (in steps) from every field to the ball, avoiding
// cliffs; -1 where the ball cannot be reached.
inline std::vector<int> distances_to_ball(const GridWorld& game) {
  std::vector<int> distance(game.num_cells(), -1);
  std::deque<int> queue{game.ball()};
  distance[game.ball()] = 0;
  while (!queue.empty()) {
    const int cell = queue.front();
    queue.pop_front();
    for (Move m : {kUp, kDown, kLeft, kRight}) {
      const int next = game.neighbour(cell, m);
      if (distance[next] < 0 && !game.is_cliff(next)) {
        distance[next] = distance[cell] + 1;
        queue.push_back(next);
      }
    }
  }
  return distance;
}

}  // namespace tabula::gridworld::test_util
