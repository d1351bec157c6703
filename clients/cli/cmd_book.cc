// `tabula book build`: a value model's opening book, built by the model's own
// search from the openings file's positions (engine/opening_book.h), stored
// beside its weights (value_books); `tabula book show` prints its size.
#include <fstream>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "clients/cli/progress.h"
#include "engine/agent.h"
#include "engine/model.h"
#include "engine/opening_book.h"
#include "engine/opening_match.h"
#include "store/models.h"

namespace tabula::cli {
namespace {

// The model's row and the games of the checkpoint a spec names (newest by default).
struct Checkpointed {
  ModelInfo model;
  std::int64_t games = 0;
};
Checkpointed find_checkpoint(const ModelSource& models, const std::string& spec_text) {
  const std::string db = models.where();
  auto spec = parse_model_spec(spec_text);
  if (!spec) throw UsageError(spec.error());
  auto model = require_model(models, spec->name);
  if (!model) throw RunError(model.error());
  if (!is_value_model(*model)) throw UsageError(db + ": '" + spec->name + "' is not a value model");
  auto checkpoint = models.load_value_checkpoint(model->id, spec->games);
  if (!checkpoint) throw RunError(checkpoint.error());
  if (!*checkpoint) throw RunError(db + ": model '" + spec_text + "' has no such checkpoint");
  return {*model, (*checkpoint)->games};
}

}  // namespace

void add_book_command(CLI::App& app) {
  struct Options {
    std::string game = "checkers";
    std::vector<std::string> params;
    std::string model;
    std::string openings = "data/three-move-openings.txt";
    BookBuildOptions build;
    AgentOptions agent;
    std::string db;
    std::string out;
    bool json = false;
  };
  auto options = std::make_shared<Options>();
  options->agent.movetime = 1.0;
  options->build.threads = 2;
  auto* book = app.add_subcommand("book", "A value model's opening book");
  book->require_subcommand(1);

  auto* build = book->add_subcommand("build", "Build the book by the model's own deep searches");
  add_game_options(*build, options->game, options->params);
  build->add_option("--model", options->model, "The value model (NAME or NAME@GAMES)")->required();
  add_db_option(*build, options->db, "Database with the model (the book is stored there)");
  build->add_option("--openings", options->openings, "The roots (one position a line)")
      ->capture_default_str();
  build->add_option("--searches", options->build.searches, "Positions searched in all")
      ->check(CLI::Range(1, 10'000'000))
      ->capture_default_str();
  build->add_option("--max-plies", options->build.max_plies, "Deepest book ply from a root")
      ->check(CLI::Range(0, 200))
      ->capture_default_str();
  build
      ->add_option("--deviation-cost", options->build.deviation_cost,
                   "Plies a move other than the searched best counts for")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  build->add_option("--movetime", options->agent.movetime, "Seconds per position searched")
      ->capture_default_str();
  build->add_option("--depth", options->agent.depth, "Depth per position (0: by time)")
      ->capture_default_str();
  build->add_option("--hash-mb", options->agent.hash_mb, "Transposition table of each search");
  build->add_option("--threads", options->build.threads, "Positions searched at once")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  build->add_option("--endgame", options->agent.oracle_dir, "Endgame databases for the searches");
  build->add_option("--out", options->out,
                    "Also write the book to this file (as data/checkers-ntuple.book)");
  build->add_flag("--json", options->json, "Print one JSON object");
  build->callback([options] {
    auto game = require_game(options->game, options->params);
    auto roots = load_openings(*game, options->openings);
    if (!roots) throw UsageError(roots.error());
    options->agent.models = model_library(options->db);
    auto model = load_model(*options->agent.models, options->model, *game, &options->agent);
    if (!model) throw RunError(model.error());
    if (roots->empty()) throw UsageError(options->openings + ": no positions");
    if (!(*model)->searches()) {
      throw UsageError("model '" + options->model + "' does not search (a Q-table)");
    }
    const SearchLimits limits{options->agent.depth,
                              options->agent.depth > 0 ? 0.0 : options->agent.movetime};
    std::optional<Progress> progress;
    progress.emplace(ProgressOptions{.unit = "positions",
                                     .total = options->build.searches,
                                     .label = "book",
                                     .quiet = options->json});
    const OpeningBook book = build_opening_book(
        *game, *roots, options->build,
        [&](const DynState& s, int) { return *(*model)->search(s, limits); },
        [&](int searched) { progress->update(searched); });
    progress->finish();
    progress.reset();
    auto sink = store::TrainingStore::open(options->db);
    if (!sink) throw RunError(sink.error());
    const Checkpointed at = find_checkpoint(*(*sink)->models(), options->model);
    const std::string bytes = book.serialize();
    if (auto saved = (*sink)->save_value_book(at.model.id, at.games, bytes,
                                              static_cast<std::int64_t>(book.size()));
        !saved) {
      throw RunError(saved.error());
    }
    if (!options->out.empty()) {
      std::ofstream file(options->out, std::ios::binary | std::ios::trunc);
      file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      if (!file.flush()) throw RunError(options->out + ": cannot write the book");
    }
    if (options->json) {
      std::cout << nlohmann::json{{"model", at.model.name},
                                  {"games", at.games},
                                  {"positions", book.size()},
                                  {"bytes", bytes.size()}}
                       .dump()
                << "\n";
      return;
    }
    std::cout << "Opening book of '" << at.model.name << "@" << at.games << "': " << book.size()
              << " positions (" << bytes.size() << " bytes) in " << (*sink)->where() << "\n";
  });
}

TABULA_COMMAND(62, add_book_command);

}  // namespace tabula::cli
