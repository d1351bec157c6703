#include <chrono>
#include <iostream>
#include <memory>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"

namespace tabula::cli {

void add_perft_command(CLI::App& app) {
  struct Options {
    std::string game;
    std::vector<std::string> params;
    int depth = 1;
    std::string fen;
    bool divide = false;
    bool no_bulk = false;
  };
  auto options = std::make_shared<Options>();
  auto* command =
      app.add_subcommand("perft", "Count the leaves of the move tree (move generator check)");
  add_game_options(*command, options->game, options->params);
  command->add_option("--depth", options->depth, "Depth in plies")
      ->required()
      ->check(CLI::Range(0, 64));
  command->add_option("--fen", options->fen,
                      "Start position in the game's notation (default: the start)");
  command->add_flag("--divide", options->divide, "Print the count under each first move");
  command->add_flag("--no-bulk", options->no_bulk,
                    "Make every last-ply move instead of counting them");
  command->callback([options] {
    auto game = require_game(options->game, options->params);
    std::unique_ptr<DynState> root = game->initial_state();
    if (!options->fen.empty()) {
      auto parsed = game->parse_state(options->fen);
      if (!parsed) throw UsageError(parsed.error());
      root = std::move(parsed).value();
    }
    const bool bulk = !options->no_bulk;
    const auto start = std::chrono::steady_clock::now();
    std::uint64_t total = 0;
    if (options->divide && options->depth > 0) {
      Rng rng(0);
      for (Move move : game->legal_moves(*root)) {
        auto child = root->clone();
        game->apply(*child, move, rng);
        const std::uint64_t count = game->perft(*child, options->depth - 1, bulk);
        std::cout << game->move_to_text(*root, move) << ": " << count << "\n";
        total += count;
      }
    } else {
      total = game->perft(*root, options->depth, bulk);
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cerr << "depth " << options->depth << " in " << seconds << " s ("
              << static_cast<double>(total) / std::max(seconds, 1e-9) << " leaves/s)\n";
    std::cout << total << "\n";
  });
}

TABULA_COMMAND(40, add_perft_command);

}  // namespace tabula::cli
