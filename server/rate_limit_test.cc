// The rate limiter serves a burst, refuses beyond the rate, and closes on a flood.
#include "server/rate_limit.h"

#include <gtest/gtest.h>

namespace tabula::server {
namespace {

using Clock = TokenBucket::Clock;

TEST(RateLimiter, ServesTheBurstThenTheRate) {
  RateLimiter limiter(10);  // 10 per second, burst 10
  const auto start = Clock::now();
  for (int i = 0; i < 10; ++i) EXPECT_EQ(limiter.check(start), RateDecision::kServe) << i;
  EXPECT_EQ(limiter.check(start), RateDecision::kRefuse);
  // 100 ms later one more token has arrived.
  EXPECT_EQ(limiter.check(start + std::chrono::milliseconds(100)), RateDecision::kServe);
  EXPECT_EQ(limiter.check(start + std::chrono::milliseconds(100)), RateDecision::kRefuse);
}

TEST(RateLimiter, AFloodIsClosedAfterABurstOfRefusals) {
  RateLimiter limiter(10);
  const auto start = Clock::now();
  int served = 0, refused = 0;
  RateDecision decision = RateDecision::kServe;
  while ((decision = limiter.check(start)) != RateDecision::kClose) {
    (decision == RateDecision::kServe ? served : refused)++;
    ASSERT_LT(served + refused, 100);
  }
  EXPECT_EQ(served, 10);
  EXPECT_EQ(refused, 10);
}

TEST(RateLimiter, SteadyTrafficAtTheRateIsNeverRefused) {
  auto now = Clock::now();
  RateLimiter limiter(50);
  for (int i = 0; i < 1000; ++i) {
    now += std::chrono::milliseconds(20);
    ASSERT_EQ(limiter.check(now), RateDecision::kServe) << i;
  }
}

}  // namespace
}  // namespace tabula::server
