// The train commands' live row (store/training_live.h), which the servers'
// training pages show as the training runs: `LiveReport` from the progress
// callbacks, at most one write per interval, games per second over the last
// seconds, on a connection of its own. A training never fails for it: a write
// that fails is said once on stderr and tried again at the next interval.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <utility>

#include "store/backend.h"
#include "store/training_live.h"

namespace tabula::cli {

// Games per second over the samples of the last `window`.
class RateWindow {
 public:
  using Clock = std::chrono::steady_clock;
  explicit RateWindow(Clock::duration window) : window_(window) {}
  void add(Clock::time_point at, std::int64_t games);
  double per_second() const;

 private:
  Clock::duration window_;
  std::deque<std::pair<Clock::time_point, std::int64_t>> samples_;
};

class LiveReporter {
 public:
  LiveReporter(std::string db_url, std::string model, store::TrainingRole role);
  ~LiveReporter();
  // The run's state now (`state`'s games, target, weights version, workers
  // and evaluations; the rest is the reporter's); written when the interval
  // has passed since the last write, or at once with `now` (a checkpoint, a
  // checkpoint's matches ended).
  void update(const store::LiveReport& state, bool now = false);
  // The run has ended with `games`, which its last checkpoint holds: written
  // at once (the last update may have been held back by the interval).
  void finish(std::int64_t games);

 private:
  // Writes `report` as the run's row (its run id found on the first write).
  void write(store::LiveReport report);

  std::string db_url_, model_;
  store::TrainingRole role_;
  std::unique_ptr<store::Connection> connection_;
  std::int64_t run_id_ = 0;
  store::LiveReport last_;  // as last updated
  RateWindow rate_{std::chrono::seconds(5)};
  RateWindow::Clock::time_point next_write_{};
  bool warned_ = false;
};

}  // namespace tabula::cli
