// `tabula eval`: the greedy policy of a learned model against an opponent in both
// seats, against every reply sequence (--vs exhaustive), or measured against the
// solver (--optimality).
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "clients/cli/progress.h"
#include "clients/cli/shipped_models.h"
#include "engine/agent.h"
#include "engine/evaluate.h"
#include "games/checkers/endgame_eval.h"
#include "games/gridworld/report.h"

namespace tabula::cli {
namespace {

nlohmann::ordered_json seat_json(const SeatRecord& seat) {
  return {{"win", seat.win}, {"draw", seat.draw}, {"loss", seat.loss}};
}

void print_seat(const char* label, const SeatRecord& seat) {
  const auto percent = [&](std::int64_t n) {
    std::ostringstream out;
    out << std::fixed << std::setprecision(1)
        << (seat.total() ? 100.0 * static_cast<double>(n) / static_cast<double>(seat.total()) : 0.0)
        << "%";
    return out.str();
  };
  std::cout << "  " << label << ": win " << seat.win << " (" << percent(seat.win) << "), draw "
            << seat.draw << " (" << percent(seat.draw) << "), loss " << seat.loss << " ("
            << percent(seat.loss) << ")\n";
}

// The progress line's free text: the policy's results so far, both seats.
std::string match_detail(const MatchResult& so_far) {
  const SeatRecord& a = so_far.first;
  const SeatRecord& b = so_far.second;
  const double games = static_cast<double>(a.total() + b.total());
  if (games == 0) return "";
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << "win " << 100.0 * double(a.win + b.win) / games
      << "%, draw " << 100.0 * double(a.draw + b.draw) / games << "%, loss "
      << 100.0 * double(a.loss + b.loss) / games << "%";
  return out.str();
}

}  // namespace

void add_eval_command(CLI::App& app) {
  struct Options {
    std::string game;
    std::vector<std::string> params;
    std::string model;
    std::string vs = "random";
    std::int64_t games = 10'000;
    std::uint64_t seed = 1;
    bool json = false;
    bool optimality = false;
    AgentOptions agent;
    std::string db;
    std::string endgame;
  };
  auto options = std::make_shared<Options>();
  auto* command = app.add_subcommand("eval", "Evaluate a learned model's greedy policy");
  add_game_options(*command, options->game, options->params);
  command->add_option("--model", options->model, "Model name")->required();
  command
      ->add_option("--vs", options->vs,
                   "random, minimax, exhaustive, value-iteration (gridworld), endgame-db "
                   "(checkers endgame models), or a model name")
      ->capture_default_str();
  command->add_option("--games", options->games, "Games per seat")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{100'000'000}))
      ->capture_default_str();
  command->add_option("--seed", options->seed, "Seed of the opponent's random choices")
      ->capture_default_str();
  add_db_option(*command, options->db, "Database with the model");
  command->add_flag("--optimality", options->optimality,
                    "Fraction of reachable positions where the greedy move is optimal (solver)");
  command->add_flag("--json", options->json, "Print one JSON object");
  add_endgame_option(*command, options->endgame, "Endgame databases for --vs endgame-db");
  command->callback([options] {
    options->agent.models = model_library(options->db);
    auto game = require_game(options->game, options->params);
    if (options->vs == "value-iteration") {  // the optimum planned with the model (issue 6)
      if (game->name() != gridworld::GridWorld::kName)
        throw UsageError("--vs value-iteration needs a game that exposes its model (gridworld)");
      auto report = gridworld::eval_vs_value_iteration(*game, *options->agent.models,
                                                       options->model, options->json);
      if (!report) throw RunError(report.error());
      std::cout << *report;
      return;
    }
    for (const std::string& spec : {options->model, options->vs}) {
      ensure_shipped_model(options->db, game->name(), spec);
    }
    if (options->vs == "endgame-db") {  // exact endgame values (issue 13)
      const auto params =
          options->params.empty() ? stored_params(options->db, options->model) : options->params;
      auto report =
          checkers::eval_vs_endgame_db(*require_game(options->game, params), *options->agent.models,
                                       options->model, options->endgame, options->json);
      if (!report) throw RunError(report.error());
      std::cout << *report;
      return;
    }
    if (options->optimality || options->vs == "exhaustive" || options->vs == "minimax") {
      require_enumerable(*game);
    }
    auto policy = make_agent(*game, "model:" + options->model, options->agent);
    if (!policy) throw RunError(policy.error());
    if (options->optimality) {
      auto measured = measure_optimality(*game, **policy);
      if (!measured) throw RunError(measured.error());
      if (options->json) {
        std::cout << nlohmann::ordered_json{{"optimal_fraction", measured->fraction()},
                                            {"positions", measured->positions}}
                         .dump()
                  << "\n";
      } else {
        std::cout << "model '" << options->model << "': the greedy move is optimal in "
                  << measured->optimal << " of " << measured->positions
                  << " reachable non-terminal positions (" << std::fixed << std::setprecision(2)
                  << 100.0 * measured->fraction() << "%)\n";
      }
      return;
    }
    MatchResult result;
    if (options->vs == "exhaustive") {
      auto exhaustive = play_exhaustive(*game, **policy);
      if (!exhaustive) throw RunError(exhaustive.error());
      result = *exhaustive;
    } else {
      auto opponent = make_agent(*game, options->vs, options->agent);
      if (!opponent) throw UsageError(opponent.error());
      Progress progress({.unit = "games",
                         .total = options->games * (game->num_players() == 2 ? 2 : 1),
                         .label = "eval",
                         .quiet = options->json});
      result = play_match(*game, **policy, **opponent, options->games, options->seed,
                          [&](const MatchResult& so_far) {
                            progress.update(so_far.first.total() + so_far.second.total(),
                                            [&] { return match_detail(so_far); });
                          });
      progress.set_detail(match_detail(result));
      progress.finish();
      result.vs = options->vs;
    }
    if (options->json) {
      nlohmann::ordered_json out = {{"vs", result.vs}, {"first", seat_json(result.first)}};
      if (game->num_players() == 2) out["second"] = seat_json(result.second);
      std::cout << out.dump() << "\n";
      return;
    }
    std::cout << "model '" << options->model << "' vs " << result.vs
              << (options->vs == "exhaustive"
                      ? " (leaves of every reply sequence)"
                      : " (" + std::to_string(options->games) + " games per seat)")
              << ":\n";
    print_seat("first ", result.first);
    if (game->num_players() == 2) print_seat("second", result.second);
  });
}

TABULA_COMMAND(50, add_eval_command);

}  // namespace tabula::cli
