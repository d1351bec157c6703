#include "server/move_clock.h"

#include <gtest/gtest.h>

namespace tabula::server {
namespace {

using namespace std::chrono_literals;
const MoveClock::Clock::time_point t0{};

TEST(MoveClock, APerMoveLimitCountsFromTheStartOfTheTurn) {
  MoveClock clock({100, 0, 0});
  ASSERT_TRUE(clock.timed());
  clock.start(0, t0);
  EXPECT_EQ(clock.remaining_ms(t0 + 30ms), 70);
  EXPECT_EQ(clock.deadline(), t0 + 100ms);
  const auto move = clock.finish_turn(t0 + 50ms);
  EXPECT_TRUE(move.in_time);
  EXPECT_EQ(move.ms, 50);
  EXPECT_FALSE(clock.left_ms().has_value());  // no base time, no clocks to show

  clock.start(1, t0 + 50ms);
  EXPECT_EQ(clock.remaining_ms(t0 + 50ms), 100);       // the limit is per move
  EXPECT_TRUE(clock.finish_turn(t0 + 150ms).in_time);  // exactly the limit is in time
  clock.start(0, t0 + 150ms);
  const auto late = clock.finish_turn(t0 + 251ms);
  EXPECT_FALSE(late.in_time);
  EXPECT_EQ(late.ms, 101);
}

TEST(MoveClock, APausedTurnKeepsTheTimeUsedAndResumesWithTheRest) {
  MoveClock clock({100, 0, 0});
  clock.start(0, t0);
  const auto before = clock.generation();
  clock.pause(t0 + 40ms);
  EXPECT_FALSE(clock.running());
  EXPECT_NE(clock.generation(), before);       // a timer armed before the pause is stale
  EXPECT_EQ(clock.remaining_ms(t0 + 5s), 60);  // away time is not counted
  clock.start(0, t0 + 1000ms);
  EXPECT_EQ(clock.deadline(), t0 + 1060ms);
  const auto move = clock.finish_turn(t0 + 1050ms);
  EXPECT_TRUE(move.in_time);
  EXPECT_EQ(move.ms, 90);
}

TEST(MoveClock, AFischerClockAddsTheIncrementAndLimitsTheMoveToWhatIsLeft) {
  MoveClock clock({0, 1000, 100});
  clock.start(0, t0);
  EXPECT_EQ(clock.finish_turn(t0 + 300ms).ms, 300);
  clock.start(1, t0 + 300ms);
  EXPECT_EQ(clock.finish_turn(t0 + 500ms).ms, 200);
  ASSERT_TRUE(clock.left_ms().has_value());
  EXPECT_EQ((*clock.left_ms())[0], 800);
  EXPECT_EQ((*clock.left_ms())[1], 900);
  clock.start(0, t0 + 500ms);
  EXPECT_EQ(clock.deadline(), t0 + 1300ms);  // all of seat 0's 800 ms
  EXPECT_FALSE(clock.finish_turn(t0 + 1301ms).in_time);
  EXPECT_EQ((*clock.left_ms())[0], 800);  // a move out of time changes no clock

  // A per-move limit below what is left wins.
  MoveClock both({250, 1000, 0});
  both.start(0, t0);
  EXPECT_EQ(both.deadline(), t0 + 250ms);
}

TEST(MoveClock, ReplayRestoresTheClocksOfARestoredGame) {
  MoveClock played({0, 1000, 100});
  played.start(0, t0);
  played.finish_turn(t0 + 300ms);
  played.start(1, t0 + 300ms);
  played.finish_turn(t0 + 500ms);
  played.start(0, t0 + 500ms);
  played.finish_turn(t0 + 550ms);

  MoveClock restored({0, 1000, 100});
  restored.replay({300, 200, 50}, 0);
  EXPECT_EQ(restored.left_ms(), played.left_ms());
  MoveClock second_first({0, 1000, 100});
  second_first.replay({300}, 1);
  EXPECT_EQ((*second_first.left_ms())[1], 800);
}

TEST(MoveClock, AnUntimedClockNeverRunsOut) {
  MoveClock clock;
  EXPECT_FALSE(clock.timed());
  clock.start(0, t0);
  EXPECT_FALSE(clock.running());
  EXPECT_TRUE(clock.finish_turn(t0 + 1h).in_time);
}

}  // namespace
}  // namespace tabula::server
