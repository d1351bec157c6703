// Per-connection message rate limit: a token bucket (rate r per second, burst b)
// says whether a message may be served now; a second bucket of the same size
// counts the refused ones, and when it runs dry the client is flooding (sending
// at more than twice the allowed rate for a burst's worth of messages) and the
// connection is closed.
#pragma once

#include <algorithm>
#include <chrono>

namespace tabula::server {

class TokenBucket {
 public:
  using Clock = std::chrono::steady_clock;
  TokenBucket(double rate, double burst)
      : rate_(rate), burst_(std::max(1.0, burst)), tokens_(burst_), last_(Clock::now()) {}
  bool take(Clock::time_point now = Clock::now()) {
    if (now <= last_) now = last_;  // the clock given may lag the constructor's
    const double elapsed = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    tokens_ = std::min(burst_, tokens_ + elapsed * rate_);
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }

 private:
  double rate_, burst_, tokens_;
  Clock::time_point last_;
};

enum class RateDecision { kServe, kRefuse, kClose };

class RateLimiter {
 public:
  explicit RateLimiter(double rate) : allowed_(rate, rate), refused_(rate, rate) {}
  RateDecision check(TokenBucket::Clock::time_point now = TokenBucket::Clock::now()) {
    if (allowed_.take(now)) return RateDecision::kServe;
    return refused_.take(now) ? RateDecision::kRefuse : RateDecision::kClose;
  }

 private:
  TokenBucket allowed_, refused_;
};

}  // namespace tabula::server
