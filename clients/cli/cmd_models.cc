// `tabula models`: the learned models in a database.
#include <iomanip>
#include <iostream>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "clients/cli/data_paths.h"
#include "engine/unix_time.h"

namespace tabula::cli {

// cmd_models_checkpoints.cc
void print_checkpoints(const std::string& db, const std::string& name, bool json);
// Plays the checkpoint matches of training (engine/value_training.h) for the
// listed checkpoints now, and keeps their results: the curve of a model
// trained with --eval-pairs 0, or measured again with other settings.
void evaluate_checkpoints(const std::string& db, const std::string& name,
                          const std::vector<std::int64_t>& games, int pairs, int depth,
                          const std::string& openings, int threads);

void add_models_command(CLI::App& app) {
  struct Options {
    std::string db;
    bool json = false;
    std::string checkpoints;
    std::vector<std::int64_t> evaluate;
    int eval_pairs = 10, eval_depth = 4, threads = 1;
    std::string openings = shipped_file("three-move-openings.txt");
  };
  auto options = std::make_shared<Options>();
  auto* command = app.add_subcommand("models", "List the learned models in a database");
  add_db_option(*command, options->db, "Database");
  command->add_flag("--json", options->json, "Print one JSON array");
  command->add_option("--checkpoints", options->checkpoints,
                      "List a value model's checkpoints (NAME@GAMES) with their strength");
  command
      ->add_option("--evaluate", options->evaluate,
                   "With --checkpoints: play these checkpoints' matches now (GAMES,...)")
      ->delimiter(',');
  command->add_option("--eval-pairs", options->eval_pairs, "--evaluate: opening pairs per opponent")
      ->check(CLI::Range(1, 100'000))
      ->capture_default_str();
  command->add_option("--eval-depth", options->eval_depth, "--evaluate: the checkpoint's depth")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command->add_option("--openings", options->openings, "--evaluate: openings file")
      ->capture_default_str();
  command->add_option("--threads", options->threads, "--evaluate: games at once")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  command->callback([options] {
    if (!options->evaluate.empty()) {
      if (options->checkpoints.empty()) throw UsageError("--evaluate needs --checkpoints NAME");
      evaluate_checkpoints(options->db, options->checkpoints, options->evaluate,
                           options->eval_pairs, options->eval_depth, options->openings,
                           options->threads);
    }
    if (!options->checkpoints.empty()) {
      print_checkpoints(options->db, options->checkpoints, options->json);
      return;
    }
    auto library = store::ModelLibrary::open(options->db);
    if (!library) throw RunError(library.error());
    auto models = (*library)->list_models();
    if (!models) throw RunError(models.error());
    if (options->json) {
      nlohmann::json out = nlohmann::json::array();
      for (const ModelInfo& m : *models) {
        out.push_back({{"name", m.name},
                       {"game", m.game},
                       {"game_params", nlohmann::json::parse(m.game_params, nullptr, false)},
                       {"episodes", m.episodes},
                       {"states", m.states},
                       {"entries", m.entries},
                       {"updated_at", iso_utc(m.updated_at)}});
      }
      std::cout << out.dump() << "\n";
      return;
    }
    if (models->empty()) {
      std::cout << "no models in " << options->db << " (train one: tabula train --game ...)\n";
      return;
    }
    std::cout << std::left << std::setw(20) << "model" << std::setw(14) << "game" << std::right
              << std::setw(12) << "episodes" << std::setw(10) << "states" << std::setw(10)
              << "entries"
              << "  updated\n";
    for (const ModelInfo& m : *models) {
      std::cout << std::left << std::setw(20) << m.name << std::setw(14) << m.game << std::right
                << std::setw(12) << m.episodes << std::setw(10) << m.states << std::setw(10)
                << m.entries << "  " << iso_utc(m.updated_at) << "\n";
    }
  });
}

TABULA_COMMAND(60, add_models_command);

}  // namespace tabula::cli
