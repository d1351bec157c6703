#include "server/models_api.h"

#include <nlohmann/json.hpp>

#include "engine/unix_time.h"

namespace tabula::server {

namespace {

nlohmann::json parse_or_null(std::string_view text) {
  return nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
}

}  // namespace

Result<std::string> models_json(const store::ModelLibrary* library) {
  nlohmann::json models = nlohmann::json::array();
  if (!library) return nlohmann::json{{"models", models}}.dump();
  auto infos = library->list_models();
  if (!infos) return infos.failure();
  for (const ModelInfo& info : *infos) {
    nlohmann::json model = {{"name", info.name},
                            {"game", info.game},
                            {"episodes", info.episodes},
                            {"states", info.states},
                            {"entries", info.entries},
                            {"created_at", iso_utc(info.created_at)},
                            {"updated_at", iso_utc(info.updated_at)},
                            {"runs", nlohmann::json::array()}};
    // A value model keeps every checkpoint, each playable as NAME@GAMES, with
    // its matches against the fixed opponents (engine/value_training.h).
    model["learner"] = is_value_model(info) ? "ntuple" : "table";
    if (is_value_model(info)) {
      auto kept = library->list_value_checkpoints(info.id);
      if (!kept) return kept.failure();
      model["checkpoints"] = nlohmann::json::array();
      for (const ValueCheckpoint& c : *kept) {
        model["checkpoints"].push_back({{"games", c.games},
                                        {"seconds", c.seconds},
                                        {"created_at", iso_utc(c.created_at)},
                                        {"evaluation", parse_or_null(c.evaluation)}});
      }
      // A ladder measured when the model was shipped (its checkpoints rated in
      // one tournament: scripts/ship_model), kept with how it was made.
      const auto made = nlohmann::json::parse(info.hyperparams, nullptr, false);
      if (made.is_object() && made.contains("ladder")) model["ladder"] = made["ladder"];
    }
    auto runs = library->list_runs(info.id);
    if (!runs) return runs.failure();
    for (const store::TrainingRun& run : *runs) {
      model["runs"].push_back(
          {{"started_at", iso_utc(run.started_at)},
           {"ended_at", run.ended_at ? nlohmann::json(iso_utc(*run.ended_at)) : nlohmann::json()},
           {"episodes_start", run.episodes_start},
           {"episodes", run.episodes},
           {"opponent", run.opponent},
           {"status", std::string(run_status_name(run.status))},
           {"metrics", parse_or_null(run.metrics)}});
    }
    models.push_back(std::move(model));
  }
  return nlohmann::json{{"models", models}}.dump();
}

}  // namespace tabula::server
