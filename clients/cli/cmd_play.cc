// `tabula play`: a game in the terminal against an agent, or (--server) against
// the AI or a person on a running `tabula serve`. Bad input gets a message and a
// new prompt; end of input ends the game quietly.
#include <iostream>
#include <memory>
#include <string>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "clients/cli/data_paths.h"
#include "clients/cli/remote_play.h"
#include "clients/cli/shipped_models.h"
#include "engine/agent.h"
#include "games/checkers/checkers.h"
#include "games/checkers/endgame_db.h"

namespace tabula::cli {
namespace {

// Checkers' alphabeta plays endgames perfectly with the database; say how to
// get it when there is none.
// `dir` "": none found in the default folders (or none asked for, `chosen`).
void note_missing_endgame(const DynGame& game, const std::string& dir, bool chosen) {
  if (game.name() != checkers::Checkers::kName || (dir.empty() && chosen)) return;
  bool missing = dir.empty();
  if (!missing) {
    auto db = checkers::EndgameDb::open_in(dir);
    missing = db && !*db;
  }
  if (missing) {
    std::cerr << "note: no endgame database in " << (dir.empty() ? endgame_search_dirs_text() : dir)
              << "; `tabula endgame build --pieces 4` (seconds) lets alphabeta play endgames "
                 "of up to 4 pieces perfectly\n";
  }
}

}  // namespace

void add_play_command(CLI::App& app) {
  struct Options {
    std::string game;
    std::vector<std::string> params;
    std::string vs = "minimax";
    std::string side = "first";
    std::uint64_t seed = 0;
    AgentOptions agent;
    std::string db;
    RemotePlayOptions remote;
  };
  auto options = std::make_shared<Options>();
  auto* command = app.add_subcommand("play", "Play a game in the terminal against an AI");
  add_game_options(*command, options->game, options->params);
  command->add_option("--vs", options->vs, "Opponent: random, minimax, or a game's own (see docs)");
  command->add_option("--side", options->side, "Your seat: first, second or random")
      ->check(CLI::IsMember({"first", "second", "random"}));
  command->add_option("--seed", options->seed, "Seed for the opponent's random choices");
  add_db_option(*command, options->db, "Database with learned models");
  command->add_option("--depth", options->agent.depth, "Search depth limit of a search opponent");
  command->add_option("--movetime", options->agent.movetime, "Search time limit (seconds)");
  add_search_options(*command, options->agent.hash_mb, options->agent.search_threads,
                     options->agent.book);
  auto* endgame = add_endgame_option(*command, options->agent.oracle_dir,
                                     "Endgame databases for the alphabeta opponent (checkers)");
  command->add_option("--server", options->remote.server,
                      "Play on a running server instead: ws://HOST:PORT/ws");
  command
      ->add_option("--opponent", options->remote.opponent,
                   "With --server: ai, or human (leaves the seat for someone to --join)")
      ->check(CLI::IsMember({"ai", "human"}));
  command->add_option("--join", options->remote.join,
                      "With --server: take the open seat of this game id");
  command->add_option("--model", options->remote.model, "With --server: the AI's model");
  command->add_option("--name", options->remote.name, "With --server: your name there");
  command->callback([options, endgame] {
    auto game = require_game(options->game, options->params);
    if (!options->remote.server.empty()) {
      options->remote.side = options->side;
      play_remote(*game, options->remote);
      return;
    }
    if (options->vs == "minimax") require_enumerable(*game);
    options->agent.models = model_library(options->db);
    ensure_shipped_model(options->db, game->name(), options->vs);
    auto agent = make_agent(*game, options->vs, options->agent);
    if (!agent) throw UsageError(agent.error());
    if (options->vs == "alphabeta")
      note_missing_endgame(*game, options->agent.oracle_dir, endgame->count() > 0);
    Rng rng(options->seed);
    const int human = options->side == "first"    ? 0
                      : options->side == "second" ? 1
                                                  : int(rng.below(2));
    auto state = game->initial_state();
    std::cout << "You play " << (human == 0 ? "first" : "second") << " against " << (*agent)->name()
              << ". Type a move, or 'quit'.\n";
    while (!game->is_terminal(*state)) {
      std::cout << "\n" << game->render(*state);
      const int mover = game->current_player(*state);
      Move move = kNoMove;
      if (mover == human || game->num_players() == 1) {
        std::cout << "your move> " << std::flush;
        std::string line;
        if (!std::getline(std::cin, line)) {
          std::cout << "\n";
          return;
        }
        line = trim(line);
        if (line.empty()) continue;
        if (line == "quit" || line == "exit") return;
        auto parsed = game->parse_move(*state, line);
        if (!parsed) {
          std::cout << parsed.error() << "\n";
          continue;
        }
        move = *parsed;
      } else {
        move = (*agent)->choose_move(*state, rng);
        std::cout << (*agent)->name() << " plays " << game->move_to_text(*state, move) << "\n";
      }
      game->apply(*state, move, rng);
    }
    std::cout << "\n" << game->render(*state);
    const double outcome = game->result(*state, human);
    const std::string reason = reason_in_words(game->end_reason(*state));
    std::cout << (outcome > 0   ? "You win"
                  : outcome < 0 ? "You lose"
                                : "Draw")
              << (reason.empty() ? "" : " " + reason) << ".\n";
  });
}

TABULA_COMMAND(30, add_play_command);

}  // namespace tabula::cli
