// `tabula export` and `tabula import`: a model's Q-table to a JSON or CSV file
// and back (engine/model_io.h), exactly.
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "engine/mlp.h"
#include "engine/model_io.h"
#include "engine/registry.h"
#include "engine/value_training.h"
#include "store/database.h"
#include "store/models.h"

namespace tabula::cli {

void add_export_command(CLI::App& app) {
  struct Options {
    std::string db;
    std::string model;
    std::string format = "json";
    std::string output;
  };
  auto options = std::make_shared<Options>();
  auto* command = app.add_subcommand("export", "Write a model's Q-table as JSON or CSV");
  command->add_option("--model", options->model, "Model name")->required();
  command->add_option("--format", options->format, "json or csv")
      ->check(CLI::IsMember({"json", "csv"}))
      ->capture_default_str();
  add_db_option(*command, options->db, "Database");
  command->add_option("--output,-o", options->output, "Output file (default: standard output)");
  command->callback([options] {
    auto library = store::ModelLibrary::open(options->db);
    if (!library) throw RunError(library.error());
    auto model = require_model(**library, options->model);
    if (!model) throw RunError(model.error());
    QTable table;
    if (auto loaded = (*library)->load_table(model->id, table); !loaded) {
      throw RunError(loaded.error());
    }
    const std::string text = export_model(
        *model, table, options->format == "csv" ? ModelFormat::kCsv : ModelFormat::kJson);
    if (options->output.empty()) {
      std::cout << text;
      return;
    }
    std::ofstream out(options->output, std::ios::binary);
    if (!(out << text) || !out.flush()) throw RunError(options->output + ": cannot write the file");
  });
}

void add_import_command(CLI::App& app) {
  struct Options {
    std::string db;
    std::string file;
    std::string model;
    std::string game = "checkers";
  };
  auto options = std::make_shared<Options>();
  auto* command = app.add_subcommand(
      "import", "Add a model from a `tabula export` file or value weights (.weights)");
  command->add_option("file", options->file, "The exported file (JSON or CSV) or weights file")
      ->required();
  command->add_option("--model", options->model, "Name for the model (default: its own)");
  command->add_option("--game", options->game, "The game of a weights file")->capture_default_str();
  add_db_option(*command, options->db, "Database");
  command->callback([options] {
    std::ifstream in(options->file, std::ios::binary);
    if (!in) throw RunError(options->file + ": cannot read the file");
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    const bool mlp = Mlp::is_mlp(text);       // Mlp::serialize(): a value model of --learner mlp
    if (text.rfind("TBNT", 0) == 0 || mlp) {  // NTupleNetwork::serialize(): a value model
      if (options->model.empty()) throw UsageError("--model: name the imported weights");
      auto game = make_game(options->game, {});
      if (!game) throw RunError(game.error());
      const std::string hyperparams = nlohmann::json{
          {"learner", mlp ? "mlp" : "ntuple"},
          {"imported_from",
           options->file}}.dump();
      auto sink = store::TrainingStore::open(options->db);
      if (!sink) throw RunError(sink.error());
      auto installed =
          install_value_model(**game, **sink, options->model, options->file, hyperparams, 0, 0);
      if (!installed) throw RunError(installed.error());
      if (!*installed)
        throw RunError(options->db + " has a model '" + options->model + "' already");
      std::cout << "imported value model '" << options->model << "' (" << options->game << ") from "
                << options->file << " into " << options->db << "\n";
      return;
    }
    auto imported = import_model_text(text, options->file);
    if (!imported) throw RunError(imported.error());
    if (!options->model.empty()) imported->model.name = options->model;
    // The game must exist here with the exported parameters.
    GameParams params;
    const auto object = nlohmann::json::parse(imported->model.game_params, nullptr, false);
    for (const auto& [key, value] : object.items()) {
      params[key] = value.is_string() ? value.get<std::string>() : value.dump();
    }
    if (auto game = make_game(imported->model.game, params); !game) {
      throw RunError(options->file + ": " + game.error());
    }
    auto db = store::open_database(options->db, store::Access::kWrite);
    if (!db) throw RunError(db.error());
    auto model = store::ModelRepository(**db).import_model(imported->model, imported->table);
    if (!model) throw RunError(model.error());
    std::cout << "imported model '" << model->name << "' (" << model->game << "): " << model->states
              << " states, " << model->entries << " entries into " << options->db << "\n";
  });
}

TABULA_COMMAND(70, add_export_command);
TABULA_COMMAND(71, add_import_command);

}  // namespace tabula::cli
