// Trainings as they run (schema step 7, table training_live): a trainer writes
// its run's progress here about twice a second, a server reads the recent
// rows for its training page (server/training_feed.h). A row is the run's
// newest state only; the history is training_runs and value_checkpoints.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/model_source.h"
#include "store/backend.h"

namespace tabula::store {

// Who trains: one process that plays and learns, or a distributed run's
// learner (its workers play, engine/distributed_training.h).
enum class TrainingRole { kSingle, kLearner };
std::string_view training_role_name(TrainingRole role);  // "single", "learner"
std::optional<TrainingRole> parse_training_role(std::string_view name);

// What a trainer says of its run.
struct LiveReport {
  std::int64_t run_id = 0;
  TrainingRole role = TrainingRole::kSingle;
  std::int64_t games = 0;   // the model's total so far
  std::int64_t target = 0;  // the total the run ends at
  double games_per_second = 0;
  std::int64_t weights_version = 0;  // the games of the weights the games are played with
  std::int64_t workers = 0;          // a learner's workers seen in the last seconds
  // The checkpoint matches that have ended in this run: when it changes, the
  // model's learning curve has a new point (a reader need not read it before).
  std::int64_t evaluations = 0;
};

// A run as a server reads it: the report, its model and run, and its age.
struct LiveTraining {
  LiveReport report;
  std::int64_t model_id = 0;
  std::string model, game;
  RunStatus status = RunStatus::kRunning;  // the run's row (saved at checkpoints)
  std::int64_t started_at = 0;             // unix seconds
  std::int64_t age_ms = 0;                 // since the report, by the database's clock
};

class TrainingLiveRepository {
 public:
  explicit TrainingLiveRepository(Connection& connection) : db_(connection) {}

  // The newest run of model `model` (the one its trainer is running), if any.
  Result<std::optional<std::int64_t>> newest_run(std::string_view model);
  // Writes `report` as its run's row, stamped with the database's clock.
  Result<Unit> report(const LiveReport& report);
  // Every run reported within the last `within_ms`, oldest run first.
  Result<std::vector<LiveTraining>> recent(std::int64_t within_ms);

 private:
  Connection& db_;
};

}  // namespace tabula::store
