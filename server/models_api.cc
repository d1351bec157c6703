#include "server/models_api.h"

#include <filesystem>

#include <nlohmann/json.hpp>

#include "engine/store.h"
#include "engine/value_store.h"

namespace tabula::server {

namespace {

nlohmann::json parse_or_null(std::string_view text) {
  return nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
}

// A text column; SQL NULL (and "") as null.
nlohmann::json text_or_null(std::string_view text) {
  return text.empty() ? nlohmann::json() : nlohmann::json(std::string(text));
}

}  // namespace

Result<std::string> models_json(const std::string& db_path) {
  nlohmann::json models = nlohmann::json::array();
  if (db_path.empty() || !std::filesystem::exists(db_path))
    return nlohmann::json{{"models", models}}.dump();
  auto store = Store::open(db_path, sql::Database::Access::kRead);
  if (!store) return make_error(store.error());
  auto infos = (*store)->list_models();
  if (!infos) return make_error(infos.error());
  auto runs = sql::Statement::prepare(
      (*store)->database(),
      "SELECT started_at, ended_at, episodes_start, episodes, opponent, status, metrics "
      "FROM training_runs WHERE model_id = ? ORDER BY id");
  if (!runs) return make_error(runs.error());
  for (const ModelInfo& info : *infos) {
    nlohmann::json model = {{"name", info.name},
                            {"game", info.game},
                            {"episodes", info.episodes},
                            {"states", info.states},
                            {"entries", info.entries},
                            {"created_at", info.created_at},
                            {"updated_at", info.updated_at},
                            {"runs", nlohmann::json::array()}};
    // A value model keeps every checkpoint, each playable as NAME@GAMES, with
    // its matches against the fixed opponents (engine/value_training.h).
    model["learner"] = is_value_model(info) ? "ntuple" : "table";
    if (is_value_model(info)) {
      auto kept = list_value_checkpoints(**store, info.id);
      if (!kept) return make_error(kept.error());
      model["checkpoints"] = nlohmann::json::array();
      for (const ValueCheckpoint& c : *kept) {
        model["checkpoints"].push_back({{"games", c.games},
                                        {"seconds", c.seconds},
                                        {"created_at", c.created_at},
                                        {"evaluation", parse_or_null(c.evaluation)}});
      }
      // A ladder measured when the model was shipped (its checkpoints rated in
      // one tournament: scripts/ship_model), kept with how it was made.
      const auto made = nlohmann::json::parse(info.hyperparams, nullptr, false);
      if (made.is_object() && made.contains("ladder")) model["ladder"] = made["ladder"];
    }
    (*runs)->reset();
    (*runs)->bind(1, info.id);
    for (;;) {
      auto row = (*runs)->step();
      if (!row) return make_error(row.error());
      if (!*row) break;
      const auto& r = **runs;
      model["runs"].push_back({{"started_at", std::string(r.column_text(0))},
                               {"ended_at", text_or_null(r.column_text(1))},
                               {"episodes_start", r.column_int(2)},
                               {"episodes", r.column_int(3)},
                               {"opponent", std::string(r.column_text(4))},
                               {"status", std::string(r.column_text(5))},
                               {"metrics", parse_or_null(r.column_text(6))}});
    }
    models.push_back(std::move(model));
  }
  return nlohmann::json{{"models", models}}.dump();
}

}  // namespace tabula::server
