#include "store/training_live.h"

#include <algorithm>

#include "store/database.h"

namespace tabula::store {

std::string_view training_role_name(TrainingRole role) {
  return role == TrainingRole::kLearner ? "learner" : "single";
}

std::optional<TrainingRole> parse_training_role(std::string_view name) {
  if (name == "single") return TrainingRole::kSingle;
  if (name == "learner") return TrainingRole::kLearner;
  return std::nullopt;
}

Result<std::optional<std::int64_t>> TrainingLiveRepository::newest_run(std::string_view model) {
  auto statement = db_.cached(
      "SELECT max(r.id) FROM training_runs r JOIN models m ON m.id = r.model_id "
      "WHERE m.name = ?");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind_text(1, model);
  auto row = s.step();
  if (!row) return row.failure();
  const std::optional<std::int64_t> run = *row ? s.column_optional_int(0) : std::nullopt;
  s.reset();
  return run;
}

Result<Unit> TrainingLiveRepository::report(const LiveReport& report) {
  auto now = database_now_ms(db_);
  if (!now) return now.failure();
  auto statement = db_.cached(
      "INSERT INTO training_live (run_id, role, games, target, games_per_second, "
      "weights_version, workers, evaluations, updated_ms) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?) "
      "ON CONFLICT (run_id) DO UPDATE SET role = excluded.role, games = excluded.games, "
      "target = excluded.target, games_per_second = excluded.games_per_second, "
      "weights_version = excluded.weights_version, workers = excluded.workers, "
      "evaluations = excluded.evaluations, updated_ms = excluded.updated_ms");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind(1, report.run_id);
  s.bind_text(2, training_role_name(report.role));
  s.bind(3, report.games);
  s.bind(4, report.target);
  s.bind(5, report.games_per_second);
  s.bind(6, report.weights_version);
  s.bind(7, report.workers);
  s.bind(8, report.evaluations);
  s.bind(9, *now);
  return s.run();
}

Result<std::vector<LiveTraining>> TrainingLiveRepository::recent(std::int64_t within_ms) {
  auto now = database_now_ms(db_);
  if (!now) return now.failure();
  auto statement = db_.cached(
      "SELECT l.run_id, l.role, l.games, l.target, l.games_per_second, l.weights_version, "
      "l.workers, l.evaluations, l.updated_ms, m.id, m.name, m.game, r.status, r.started_at "
      "FROM training_live l JOIN training_runs r ON r.id = l.run_id "
      "JOIN models m ON m.id = r.model_id WHERE l.updated_ms >= ? ORDER BY l.run_id");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind(1, *now - within_ms);
  return read_rows(s, [&](const Statement& r) {
    LiveTraining run;
    run.report.run_id = r.column_int(0);
    run.report.role = parse_training_role(r.column_text(1)).value_or(TrainingRole::kSingle);
    run.report.games = r.column_int(2);
    run.report.target = r.column_int(3);
    run.report.games_per_second = r.column_double(4);
    run.report.weights_version = r.column_int(5);
    run.report.workers = r.column_int(6);
    run.report.evaluations = r.column_int(7);
    run.age_ms = std::max<std::int64_t>(0, *now - r.column_int(8));
    run.model_id = r.column_int(9);
    run.model = r.column_text(10);
    run.game = r.column_text(11);
    run.status = run_status_of(r.column_text(12));
    run.started_at = r.column_int(13);
    return run;
  });
}

}  // namespace tabula::store
