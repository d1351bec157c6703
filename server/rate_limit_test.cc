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

TEST(AddressLimiter, EachAddressHasItsOwnBucketAndARefusalSaysWhenToRetry) {
  AddressLimiter limits(2);  // 2 requests a second, burst 2
  const auto start = Clock::now();
  EXPECT_EQ(limits.check("10.0.0.1", start).action, RateDecision::kServe);
  EXPECT_EQ(limits.check("10.0.0.1", start).action, RateDecision::kServe);
  const auto refused = limits.check("10.0.0.1", start);
  EXPECT_EQ(refused.action, RateDecision::kRefuse);
  EXPECT_EQ(refused.retry_after, 1);  // half a second to the next token, rounded up
  EXPECT_EQ(limits.check("10.0.0.2", start).action, RateDecision::kServe);  // another client
  EXPECT_EQ(limits.check("10.0.0.1", start).action, RateDecision::kRefuse);
  // Two refused within the burst: the next is a flood, and its connection is closed.
  EXPECT_EQ(limits.check("10.0.0.1", start).action, RateDecision::kClose);
  // The bucket refills at the rate.
  EXPECT_EQ(limits.check("10.0.0.1", start + std::chrono::seconds(1)).action, RateDecision::kServe);
}

TEST(AddressLimiter, ASlowRateAsksForALongerWait) {
  AddressLimiter limits(0.1);  // one request per 10 s
  const auto start = Clock::now();
  EXPECT_EQ(limits.check("a", start).action, RateDecision::kServe);
  const auto refused = limits.check("a", start + std::chrono::milliseconds(1500));
  EXPECT_EQ(refused.action, RateDecision::kRefuse);
  EXPECT_EQ(refused.retry_after, 9);
}

TEST(AddressLimiter, TheTableOfAddressesIsBounded) {
  AddressLimiter limits(10, /*max_addresses=*/100);
  auto now = Clock::now();
  for (int i = 0; i < 10'000; ++i) {
    limits.check("addr" + std::to_string(i), now);
    ASSERT_LE(limits.addresses(), 100u);
    now += std::chrono::milliseconds(1);
  }
  // Idle addresses (their buckets refilled) go first, busy ones stay limited.
  AddressLimiter kept(1, /*max_addresses=*/2);
  const auto t0 = Clock::now();
  EXPECT_EQ(kept.check("busy", t0).action, RateDecision::kServe);
  EXPECT_EQ(kept.check("idle", t0).action, RateDecision::kServe);
  const auto later = t0 + std::chrono::milliseconds(1500);
  EXPECT_EQ(kept.check("busy", later).action, RateDecision::kServe);
  EXPECT_EQ(kept.check("new", later).action, RateDecision::kServe);  // drops "idle"
  EXPECT_EQ(kept.addresses(), 2u);
  EXPECT_EQ(kept.check("busy", later).action, RateDecision::kRefuse);  // still counted
}

TEST(AddressLimiter, RateZeroLimitsNothing) {
  AddressLimiter limits(0);
  const auto now = Clock::now();
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(limits.check("a", now).action, RateDecision::kServe);
  EXPECT_EQ(limits.addresses(), 0u);
}

}  // namespace
}  // namespace tabula::server
