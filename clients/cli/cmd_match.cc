// `tabula match`: two agents over opening pairs (each opening played twice,
// colours swapped), with the same search limits, reported as W/D/L with the
// Elo difference and its 95% error (engine/ratings.h, as cutechess-cli does).
// How docs/benchmarks.md measures a learned evaluation against the material one.
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "clients/cli/data_paths.h"
#include "clients/cli/progress.h"
#include "clients/cli/shipped_models.h"
#include "engine/agent.h"
#include "engine/opening_match.h"

namespace tabula::cli {

void add_match_command(CLI::App& app) {
  struct Options {
    std::string game;
    std::vector<std::string> params;
    std::string a, b = "alphabeta";
    std::string openings;
    OpeningMatchOptions match;
    AgentOptions agent;
    bool json = false;
  };
  auto options = std::make_shared<Options>();
  auto* command =
      app.add_subcommand("match", "Play two agents over opening pairs (colours swapped)");
  add_game_options(*command, options->game, options->params);
  command->add_option("--a", options->a, "First agent: a model (NAME, NAME@GAMES) or an agent")
      ->required();
  command->add_option("--b", options->b, "Second agent")->capture_default_str();
  command->add_option("--depth", options->agent.depth, "Search depth of both (0: by time)")
      ->capture_default_str();
  command->add_option("--movetime", options->agent.movetime, "Seconds per move of both")
      ->capture_default_str();
  command
      ->add_option("--openings", options->openings,
                   "Openings file (" + shipped_file("three-move-openings.txt") +
                       "); none: the start position")
      ->capture_default_str();
  command->add_option("--pairs", options->match.pairs, "Opening pairs (2 games each)")
      ->check(CLI::Range(1, 1'000'000))
      ->capture_default_str();
  command->add_option("--threads", options->match.threads, "Games at once")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command->add_option("--max-plies", options->match.max_plies, "A longer game is a draw")
      ->capture_default_str();
  command->add_option("--seed", options->match.seed, "Seed of random agents")
      ->capture_default_str();
  command
      ->add_option("--endgame-dir,--endgame", options->agent.oracle_dir,
                   "Endgame databases for the searches")
      ->capture_default_str();
  add_db_option(*command, options->agent.db_path, "SQLite database file");
  command->add_flag("--json", options->json, "Print one JSON object");
  command->callback([options] {
    auto game = require_game(options->game, options->params);
    std::vector<std::unique_ptr<DynState>> openings;
    if (!options->openings.empty()) {
      auto loaded = load_openings(*game, options->openings);
      if (!loaded) throw UsageError(loaded.error());
      openings = std::move(loaded).value();
    }
    const AgentOptions agent = options->agent;
    const auto factory = [&](const std::string& spec) -> AgentFactory {
      return [&game, spec, agent] { return make_agent(*game, spec, agent); };
    };
    for (const std::string& spec : {options->a, options->b}) {
      ensure_shipped_model(agent.db_path, game->name(), spec);
      if (auto check = make_agent(*game, spec, agent); !check) throw UsageError(check.error());
    }
    std::optional<Progress> progress;
    progress.emplace(ProgressOptions{.unit = "games",
                                     .total = 2 * options->match.pairs,
                                     .label = "match",
                                     .quiet = options->json});
    auto result = play_opening_match(*game, factory(options->a), factory(options->b), openings,
                                     options->match, [&](int done) { progress->update(done); });
    if (result) progress->finish();
    progress.reset();
    if (!result) throw RunError(result.error());
    const MatchStats s = result->stats();
    if (options->json) {
      nlohmann::ordered_json out = {{"a", options->a},
                                    {"b", options->b},
                                    {"depth", agent.depth},
                                    {"movetime", agent.movetime},
                                    {"pairs", options->match.pairs},
                                    {"win", result->wins},
                                    {"draw", result->draws},
                                    {"loss", result->losses},
                                    {"score", s.score}};
      out["elo"] = s.elo ? nlohmann::ordered_json(*s.elo) : nlohmann::ordered_json();
      out["elo_error"] =
          s.elo_error ? nlohmann::ordered_json(*s.elo_error) : nlohmann::ordered_json();
      out["los"] = s.los;
      std::cout << out.dump() << "\n";
      return;
    }
    std::cout << options->a << " vs " << options->b << ", " << 2 * options->match.pairs
              << " games: +" << result->wins << " =" << result->draws << " -" << result->losses
              << ", score " << std::fixed << std::setprecision(1) << 100 * s.score << "%";
    if (s.elo) {
      std::cout << ", Elo " << std::showpos << *s.elo << std::noshowpos;
      if (s.elo_error) std::cout << " +- " << *s.elo_error;
    }
    std::cout << ", LOS " << 100 * s.los << "%\n";
  });
}

TABULA_COMMAND(55, add_match_command);

}  // namespace tabula::cli
