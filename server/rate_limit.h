// Rate limits. Per WebSocket connection: a token bucket (rate r per second,
// burst b) says whether a message may be served now; a second bucket of the
// same size counts the refused ones, and when it runs dry the client is
// flooding (sending at more than twice the allowed rate for a burst's worth of
// messages) and the connection is closed. Plain HTTP requests get the same
// pair of buckets per client address (AddressLimiter), answered 429 with
// Retry-After, and a flood's connection is closed after its answer.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <string>
#include <unordered_map>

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
  // Seconds until the next token, as of the last take().
  double seconds_to_token() const { return tokens_ >= 1.0 ? 0.0 : (1.0 - tokens_) / rate_; }
  // Refilled by `now`: such a bucket is the same as a new one.
  bool full(Clock::time_point now) const {
    return tokens_ + std::chrono::duration<double>(now - last_).count() * rate_ >= burst_;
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
  // After a refusal: whole seconds until a request would be served (at least 1,
  // the unit of HTTP's Retry-After).
  int retry_after_seconds() const {
    return std::max(1, static_cast<int>(std::ceil(allowed_.seconds_to_token())));
  }
  bool idle(TokenBucket::Clock::time_point now) const {
    return allowed_.full(now) && refused_.full(now);
  }

 private:
  TokenBucket allowed_, refused_;
};

// A RateLimiter per client address, for plain HTTP. The table is bounded: past
// `max_addresses` the limiters that have refilled (the same as new ones) are
// dropped, and if that is not enough the table starts afresh, so a sweep of
// addresses costs memory for at most `max_addresses` of them. rate <= 0: no limit.
class AddressLimiter {
 public:
  struct Decision {
    RateDecision action = RateDecision::kServe;
    int retry_after = 0;  // seconds, when refused or closed
  };

  explicit AddressLimiter(double rate, std::size_t max_addresses = 65536)
      : rate_(rate), max_addresses_(max_addresses) {}

  Decision check(const std::string& address,
                 TokenBucket::Clock::time_point now = TokenBucket::Clock::now()) {
    if (rate_ <= 0) return {};
    std::lock_guard lock(mutex_);
    auto it = limiters_.find(address);
    if (it == limiters_.end()) {
      if (limiters_.size() >= max_addresses_) {
        std::erase_if(limiters_, [&](const auto& entry) { return entry.second.idle(now); });
        if (limiters_.size() >= max_addresses_) limiters_.clear();
      }
      it = limiters_.emplace(address, RateLimiter(rate_)).first;
    }
    Decision decision{it->second.check(now), 0};
    if (decision.action != RateDecision::kServe) {
      decision.retry_after = it->second.retry_after_seconds();
    }
    return decision;
  }

  std::size_t addresses() const {
    std::lock_guard lock(mutex_);
    return limiters_.size();
  }

 private:
  const double rate_;
  const std::size_t max_addresses_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, RateLimiter> limiters_;
};

}  // namespace tabula::server
