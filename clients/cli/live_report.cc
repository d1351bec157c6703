#include "clients/cli/live_report.h"

#include <iostream>

#include "store/database.h"

namespace tabula::cli {

namespace {
// Twice a second: the page's numbers move smoothly, the database sees two
// small writes a second per training.
constexpr auto kInterval = std::chrono::milliseconds(500);
}  // namespace

void RateWindow::add(Clock::time_point at, std::int64_t games) {
  samples_.emplace_back(at, games);
  while (samples_.size() > 2 && at - samples_[1].first >= window_) samples_.pop_front();
}

double RateWindow::per_second() const {
  if (samples_.size() < 2) return 0;
  const auto& [from, from_games] = samples_.front();
  const auto& [to, to_games] = samples_.back();
  const double seconds = std::chrono::duration<double>(to - from).count();
  return seconds > 0 ? static_cast<double>(to_games - from_games) / seconds : 0.0;
}

LiveReporter::LiveReporter(std::string db_url, std::string model, store::TrainingRole role)
    : db_url_(std::move(db_url)), model_(std::move(model)), role_(role) {}

LiveReporter::~LiveReporter() = default;

void LiveReporter::update(const store::LiveReport& state, bool now) {
  last_ = state;
  const auto at = RateWindow::Clock::now();
  if (!now && at < next_write_) return;
  next_write_ = at + kInterval;
  rate_.add(at, state.games);
  store::LiveReport report = state;
  report.role = role_;
  report.games_per_second = rate_.per_second();
  write(std::move(report));
}

void LiveReporter::finish(std::int64_t games) {
  store::LiveReport state = last_;
  state.games = state.weights_version = games;
  update(state, true);
}

void LiveReporter::write(store::LiveReport report) {
  const auto failed = [&](const std::string& error) {
    if (!warned_) std::cerr << "train: the live progress is not written: " << error << "\n";
    warned_ = true;
    connection_.reset();  // opened again at the next interval
  };
  if (!connection_) {
    auto opened = store::open_database(db_url_, store::Access::kWrite);
    if (!opened) return failed(opened.error());
    connection_ = std::move(opened).value();
  }
  store::TrainingLiveRepository live(*connection_);
  if (run_id_ == 0) {
    auto run = live.newest_run(model_);
    if (!run) return failed(run.error());
    if (!*run) return;  // the run's row is not written yet
    run_id_ = **run;
  }
  report.run_id = run_id_;
  if (auto written = live.report(report); !written) return failed(written.error());
}

}  // namespace tabula::cli
