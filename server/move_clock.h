// The clock of a timed game (docs/protocol.md, `state` and "Tournaments"): a
// limit per move and/or a Fischer clock per seat. The server's clock decides:
// a turn is timed from the moment the server sends the position to the moment
// it reads the move, and a move later than the mover's allowance loses.
//
// The turn clock runs only while the mover is connected: a bot that drops out
// has the disconnect grace period instead (server/lobby.cc), and when it comes
// back its turn resumes with the time it had left. Pure logic, no threads: the
// lobby keeps one per game under the game's mutex and arms a timer at
// deadline().
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <vector>

#include "store/records.h"

namespace tabula::server {

using store::StoredClock;

class MoveClock {
 public:
  using Clock = std::chrono::steady_clock;

  MoveClock() = default;  // untimed: every call is a no-op, nothing runs out
  explicit MoveClock(StoredClock spec);

  bool timed() const { return spec_.move_ms > 0 || spec_.base_ms > 0; }
  const StoredClock& spec() const { return spec_; }

  // Brings the seats' clocks to where `move_ms` (each move's time, the first
  // by `first_mover`, then alternating) left them: a game restored after a
  // restart goes on with the time its players had.
  void replay(const std::vector<std::int64_t>& move_ms, int first_mover);

  // `seat` is to move: its turn starts, or resumes after a pause, at `now`.
  void start(int seat, Clock::time_point now);
  // The mover went away: the time it used so far is kept for when it resumes.
  void pause(Clock::time_point now);
  bool running() const { return running_; }
  int seat() const { return seat_; }

  // What the mover may still use for this move at `now` (negative once overdue).
  std::int64_t remaining_ms(Clock::time_point now) const;
  // When the running turn runs out.
  Clock::time_point deadline() const;

  // The mover's move arrived at `now`: the turn ends. `ms` is the time the move
  // took (its paused parts included); out of time when it is past the
  // allowance, and then the seat's clock is left as it was.
  struct MoveTime {
    std::int64_t ms = 0;
    bool in_time = true;
  };
  MoveTime finish_turn(Clock::time_point now);

  // Each seat's clock (with a base time), or none.
  std::optional<std::array<std::int64_t, 2>> left_ms() const;

  // Changes whenever a turn starts, pauses or ends: a timer armed for a
  // deadline is stale when the generation has moved on.
  std::uint64_t generation() const { return generation_; }

 private:
  std::int64_t allowance_ms() const;  // the mover's whole allowance for this move
  std::int64_t used_ms(Clock::time_point now) const;

  StoredClock spec_;
  std::array<std::int64_t, 2> left_{};
  int seat_ = 0;
  bool running_ = false;
  Clock::time_point started_{};
  std::int64_t used_before_ = 0;  // ms of this turn before its last pause
  std::uint64_t generation_ = 0;
};

}  // namespace tabula::server
