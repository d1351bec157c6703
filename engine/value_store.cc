#include "engine/value_store.h"

#include <charconv>

#include <nlohmann/json.hpp>

namespace tabula {

using sql::Unit;

Result<Unit> save_value_checkpoint(Store& store, const Checkpoint& progress,
                                   const ValueCheckpoint& checkpoint, std::int64_t num_weights) {
  sql::Database& db = store.database();
  auto transaction = sql::Transaction::begin(db);
  if (!transaction) return make_error(transaction.error());
  auto insert = sql::Statement::prepare(
      db,
      "INSERT OR REPLACE INTO value_checkpoints (model_id, games, seconds, weights, evaluation, "
      "created_at) VALUES (?, ?, ?, ?, ?, strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))");
  if (!insert) return make_error(insert.error());
  (*insert)->bind(1, progress.model_id);
  (*insert)->bind(2, checkpoint.games);
  (*insert)->bind(3, checkpoint.seconds);
  (*insert)->bind_blob(4, checkpoint.weights, sql::Statement::Lifetime::kStatic);
  (*insert)->bind_text(5, checkpoint.evaluation);
  if (auto ran = (*insert)->run(); !ran) return make_error(ran.error());
  auto model =
      sql::Statement::prepare(db,
                              "UPDATE models SET episodes = ?, states = 0, entries = ?, "
                              "hyperparams = coalesce(nullif(?, ''), hyperparams), "
                              "updated_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') WHERE id = ?");
  if (!model) return make_error(model.error());
  (*model)->bind(1, checkpoint.games);
  (*model)->bind(2, num_weights);
  (*model)->bind_text(3, progress.hyperparams);
  (*model)->bind(4, progress.model_id);
  if (auto ran = (*model)->run(); !ran) return make_error(ran.error());
  if (progress.run_id != 0) {
    auto run =
        sql::Statement::prepare(db,
                                "UPDATE training_runs SET episodes = ?, metrics = ?, status = ?, "
                                "ended_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') WHERE id = ?");
    if (!run) return make_error(run.error());
    (*run)->bind(1, progress.run_episodes);
    (*run)->bind_text(2, progress.metrics.empty() ? "[]" : progress.metrics);
    (*run)->bind_text(3, progress.status);
    (*run)->bind(4, progress.run_id);
    if (auto ran = (*run)->run(); !ran) return make_error(ran.error());
  }
  if (auto committed = (*transaction)->commit(); !committed) return make_error(committed.error());
  return Unit{};
}

Result<std::optional<ValueCheckpoint>> load_value_checkpoint(Store& store, std::int64_t model_id,
                                                             std::optional<std::int64_t> games) {
  auto statement = sql::Statement::prepare(
      store.database(), games ? "SELECT games, seconds, evaluation, weights, created_at FROM "
                                "value_checkpoints WHERE model_id = ? AND games = ?"
                              : "SELECT games, seconds, evaluation, weights, created_at FROM "
                                "value_checkpoints WHERE model_id = ? ORDER BY games DESC LIMIT 1");
  if (!statement) return make_error(statement.error());
  (*statement)->bind(1, model_id);
  if (games) (*statement)->bind(2, *games);
  auto row = (*statement)->step();
  if (!row) return make_error(row.error());
  if (!*row) return std::optional<ValueCheckpoint>();
  const sql::Statement& s = **statement;
  return std::optional<ValueCheckpoint>(
      ValueCheckpoint{s.column_int(0), s.column_double(1), std::string(s.column_text(2)),
                      std::string(s.column_blob(3)), std::string(s.column_text(4))});
}

Result<std::vector<ValueCheckpoint>> list_value_checkpoints(Store& store, std::int64_t model_id) {
  auto statement = sql::Statement::prepare(store.database(),
                                           "SELECT games, seconds, evaluation, created_at FROM "
                                           "value_checkpoints WHERE model_id = ? ORDER BY games");
  if (!statement) return make_error(statement.error());
  (*statement)->bind(1, model_id);
  std::vector<ValueCheckpoint> out;
  for (;;) {
    auto row = (*statement)->step();
    if (!row) return make_error(row.error());
    if (!*row) break;
    const sql::Statement& s = **statement;
    out.push_back({s.column_int(0),
                   s.column_double(1),
                   std::string(s.column_text(2)),
                   {},
                   std::string(s.column_text(3))});
  }
  return out;
}

Result<Unit> set_checkpoint_evaluation(Store& store, std::int64_t model_id, std::int64_t games,
                                       const std::string& evaluation) {
  auto statement = sql::Statement::prepare(
      store.database(),
      "UPDATE value_checkpoints SET evaluation = ? WHERE model_id = ? AND games = ?");
  if (!statement) return make_error(statement.error());
  (*statement)->bind_text(1, evaluation);
  (*statement)->bind(2, model_id);
  (*statement)->bind(3, games);
  return (*statement)->run();
}

Result<Unit> save_value_book(Store& store, std::int64_t model_id, std::int64_t games,
                             const std::string& book, std::int64_t positions) {
  auto statement = sql::Statement::prepare(
      store.database(),
      "INSERT OR REPLACE INTO value_books (model_id, games, positions, book, created_at) "
      "VALUES (?, ?, ?, ?, strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))");
  if (!statement) return make_error(statement.error());
  (*statement)->bind(1, model_id);
  (*statement)->bind(2, games);
  (*statement)->bind(3, positions);
  (*statement)->bind_blob(4, book, sql::Statement::Lifetime::kStatic);
  return (*statement)->run();
}

Result<std::optional<std::string>> load_value_book(Store& store, std::int64_t model_id,
                                                   std::int64_t games) {
  auto statement = sql::Statement::prepare(
      store.database(), "SELECT book FROM value_books WHERE model_id = ? AND games = ?");
  if (!statement) return make_error(statement.error());
  (*statement)->bind(1, model_id);
  (*statement)->bind(2, games);
  auto row = (*statement)->step();
  if (!row) return make_error(row.error());
  if (!*row) return std::optional<std::string>();
  return std::optional<std::string>(std::string((*statement)->column_blob(0)));
}

Result<ModelSpec> parse_model_spec(const std::string& spec) {
  const auto at = spec.rfind('@');
  if (at == std::string::npos) return ModelSpec{spec, std::nullopt};
  const std::string count = spec.substr(at + 1);
  std::int64_t games = 0;
  const auto [end, ec] = std::from_chars(count.data(), count.data() + count.size(), games);
  if (at == 0 || count.empty() || ec != std::errc() || end != count.data() + count.size() ||
      games < 0) {
    return make_error("model '" + spec +
                      "': a checkpoint is NAME@GAMES, GAMES the self-play games it had learned "
                      "(tabula models --checkpoints NAME lists them)");
  }
  return ModelSpec{spec.substr(0, at), games};
}

bool is_value_model(const ModelInfo& model) {
  const auto json = nlohmann::json::parse(model.hyperparams, nullptr, false);
  return json.is_object() && json.value("learner", "") == "ntuple";
}

}  // namespace tabula
