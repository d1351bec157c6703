#include "server/move_clock.h"

#include <algorithm>
#include <limits>

namespace tabula::server {
namespace {

constexpr std::int64_t kUnlimited = std::numeric_limits<std::int64_t>::max() / 4;

std::int64_t milliseconds(MoveClock::Clock::duration duration) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(duration).count();
}

}  // namespace

MoveClock::MoveClock(StoredClock spec) : spec_(spec), left_{spec.base_ms, spec.base_ms} {}

void MoveClock::replay(const std::vector<std::int64_t>& move_ms, int first_mover) {
  if (spec_.base_ms <= 0) return;
  int seat = first_mover;
  for (std::int64_t ms : move_ms) {
    left_[seat] += spec_.increment_ms - ms;
    seat = 1 - seat;
  }
}

std::int64_t MoveClock::allowance_ms() const {
  std::int64_t allowance = spec_.move_ms > 0 ? spec_.move_ms : kUnlimited;
  if (spec_.base_ms > 0) allowance = std::min(allowance, left_[seat_]);
  return allowance;
}

std::int64_t MoveClock::used_ms(Clock::time_point now) const {
  return used_before_ + (running_ ? milliseconds(now - started_) : 0);
}

void MoveClock::start(int seat, Clock::time_point now) {
  if (!timed()) return;
  if (seat != seat_) used_before_ = 0;  // a new mover; a resume keeps its time
  seat_ = seat;
  running_ = true;
  started_ = now;
  ++generation_;
}

void MoveClock::pause(Clock::time_point now) {
  if (!running_) return;
  used_before_ = used_ms(now);
  running_ = false;
  ++generation_;
}

std::int64_t MoveClock::remaining_ms(Clock::time_point now) const {
  return allowance_ms() - used_ms(now);
}

MoveClock::Clock::time_point MoveClock::deadline() const {
  return started_ + std::chrono::milliseconds(allowance_ms() - used_before_);
}

MoveClock::MoveTime MoveClock::finish_turn(Clock::time_point now) {
  if (!timed()) return {};
  MoveTime time{used_ms(now), true};
  time.in_time = time.ms <= allowance_ms();
  if (time.in_time && spec_.base_ms > 0) left_[seat_] += spec_.increment_ms - time.ms;
  running_ = false;
  used_before_ = 0;
  ++generation_;
  return time;
}

std::optional<std::array<std::int64_t, 2>> MoveClock::left_ms() const {
  if (spec_.base_ms <= 0) return std::nullopt;
  return left_;
}

}  // namespace tabula::server
