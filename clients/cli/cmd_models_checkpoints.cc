// `tabula models --checkpoints NAME`: a value model's kept checkpoints, each
// playable as NAME@GAMES, with its measured strength (the checkpoint matches of
// engine/value_training.h): the learning curve as a table or JSON.
#include <iomanip>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "clients/cli/common.h"
#include "engine/unix_time.h"
#include "engine/value_training.h"
#include "store/models.h"

namespace tabula::cli {

void print_checkpoints(const std::string& db, const std::string& name, bool json) {
  auto library = store::ModelLibrary::open(db);
  if (!library) throw RunError(library.error());
  auto model = require_model(**library, name);
  if (!model) throw RunError(model.error());
  if (!is_value_model(*model)) {
    throw RunError(db + ": model '" + name +
                   "' is a Q-table; only value models (--learner ntuple) keep checkpoints");
  }
  auto checkpoints = (*library)->list_value_checkpoints(model->id);
  if (!checkpoints) throw RunError(checkpoints.error());
  if (json) {
    nlohmann::ordered_json out = nlohmann::ordered_json::array();
    for (const ValueCheckpoint& c : *checkpoints) {
      out.push_back({{"model", name + "@" + std::to_string(c.games)},
                     {"games", c.games},
                     {"seconds", c.seconds},
                     {"created_at", iso_utc(c.created_at)},
                     {"evaluation", nlohmann::ordered_json::parse(c.evaluation, nullptr, false)}});
    }
    std::cout << out.dump() << "\n";
    return;
  }
  std::cout << "checkpoints of '" << name << "' (play one as " << name
            << "@GAMES); score and Elo against each opponent\n";
  std::cout << std::left << std::setw(24) << "model" << std::right << std::setw(10) << "seconds"
            << "  matches\n";
  for (const ValueCheckpoint& c : *checkpoints) {
    std::ostringstream matches;
    const auto e = nlohmann::json::parse(c.evaluation, nullptr, false);
    if (e.is_object() && e.contains("vs")) {
      matches << "depth " << e.value("depth", 0) << ", " << e.value("pairs", 0) << " pairs:";
      for (const auto& [opponent, r] : e["vs"].items()) {
        matches << "  " << opponent << " " << std::fixed << std::setprecision(0)
                << 100 * r.value("score", 0.0) << "%";
        if (r["elo"].is_number()) {
          matches << " (" << std::showpos << r["elo"].get<double>() << std::noshowpos;
          if (r["elo_error"].is_number()) matches << " +-" << r["elo_error"].get<double>();
          matches << ")";
        }
      }
    } else {
      matches << "not measured";
    }
    std::cout << std::left << std::setw(24) << name + "@" + std::to_string(c.games) << std::right
              << std::setw(10) << std::fixed << std::setprecision(1) << c.seconds << "  "
              << matches.str() << "\n";
  }
}

void evaluate_checkpoints(const std::string& db, const std::string& name,
                          const std::vector<std::int64_t>& games, int pairs, int depth,
                          const std::string& openings, int threads) {
  auto sink = store::TrainingStore::open(db);
  if (!sink) throw RunError(sink.error());
  const auto models = (*sink)->models();
  auto model = require_model(*models, name);
  if (!model) throw RunError(model.error());
  if (!is_value_model(*model)) throw RunError(db + ": model '" + name + "' is a Q-table");
  const auto game = require_game(model->game, stored_params(db, name));
  ValueTrainOptions options;
  options.eval_pairs = pairs;
  options.eval_depth = depth;
  options.openings = openings;
  options.threads = threads;
  for (const std::int64_t at : games) {
    const std::string spec = name + "@" + std::to_string(at);
    auto measured = evaluate_checkpoint(*game, models, spec, options);
    if (!measured) throw RunError(measured.error());
    if (auto stored = (*sink)->set_checkpoint_evaluation(model->id, at, *measured); !stored) {
      throw RunError(stored.error());
    }
    std::cerr << spec << ": " << *measured << "\n";
  }
}

}  // namespace tabula::cli
