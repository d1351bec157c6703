// `tabula train`: self-play (or fixed-opponent) Q-learning into a model in the
// SQLite store, with the shared progress display (progress.h) on stderr.
// SIGINT/SIGTERM stop the run at the end of the current round with a checkpoint,
// so the same command later continues where it stopped.
#include <csignal>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "clients/cli/cmd_train_distributed.h"
#include "clients/cli/cmd_train_learned.h"
#include "clients/cli/commands.h"
#include "clients/cli/common.h"
#include "clients/cli/live_report.h"
#include "clients/cli/progress.h"
#include "engine/training.h"

namespace tabula::cli {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void request_stop(int) {
  g_stop.store(true);
}

// Installs the stop handlers for the lifetime of a run, then restores the defaults.
class StopOnSignal {
 public:
  StopOnSignal() {
    g_stop.store(false);
    std::signal(SIGINT, request_stop);
    std::signal(SIGTERM, request_stop);
  }
  ~StopOnSignal() {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
  }
};

std::string human_rate(double per_second) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(per_second >= 1e6 ? 2 : 0)
      << (per_second >= 1e6 ? per_second / 1e6 : per_second) << (per_second >= 1e6 ? "M" : "");
  return out.str();
}

// The progress line's free text: where the schedule and the table are.
std::string progress_detail(const TrainProgress& p) {
  std::ostringstream out;
  out << "epsilon " << std::fixed << std::setprecision(2) << p.epsilon << ", " << p.states
      << " states";
  return out.str();
}

}  // namespace

void add_train_command(CLI::App& app) {
  struct Options {
    std::string game;
    std::vector<std::string> params;
    TrainOptions train;
    std::string db;
    std::string schedule = "linear";
    bool json = false;
    std::string learner = "table";
  };
  auto options = std::make_shared<Options>();
  TrainOptions& t = options->train;
  auto* command = app.add_subcommand("train", "Train a model by Q-learning (self-play by default)");
  add_game_options(*command, options->game, options->params);
  command->add_option("--model", t.model, "Model name (created, or resumed if it exists)")
      ->required();
  command->add_option("--episodes", t.episodes, "The model's total episodes after this run")
      ->capture_default_str();
  add_db_option(*command, options->db, "Database of the model");
  command->add_option("--opponent", t.opponent, "self, random, minimax, or a model name")
      ->capture_default_str();
  command
      ->add_option("--alpha", t.learner.alpha,
                   "Constant step size (ntuple: the first game's, with --alpha-min)")
      ->capture_default_str();
  command
      ->add_option("--omega", t.learner.omega,
                   "Step size 1/n(s,a)^omega instead of --alpha (0: off)")
      ->capture_default_str();
  command->add_option("--gamma", t.learner.gamma, "Discount")->capture_default_str();
  command->add_option("--epsilon", t.learner.epsilon, "Exploration at the start")
      ->capture_default_str();
  command->add_option("--epsilon-min", t.learner.epsilon_min, "Exploration at the end")
      ->capture_default_str();
  command->add_option("--epsilon-schedule", options->schedule, "constant, linear or exponential")
      ->check(CLI::IsMember({"constant", "linear", "exponential"}))
      ->capture_default_str();
  command->add_option("--lambda", t.learner.lambda, "Q(lambda) backup at episode end (0: off)")
      ->capture_default_str();
  command->add_option("--max-steps", t.learner.max_steps, "Learner moves per episode at most")
      ->capture_default_str();
  command
      ->add_option("--loss-weight", t.learner.loss_weight,
                   "Negative rewards count this many times (risk aversion)")
      ->capture_default_str();
  command->add_option("--seed", t.seed, "Random seed (fixes the run bit for bit)")
      ->capture_default_str();
  command->add_option("--threads", t.threads, "Worker threads (merged each round)")
      ->capture_default_str();
  command
      ->add_option("--checkpoint-seconds", t.checkpoint_seconds,
                   "Save every S seconds of wall time (0: not by time)")
      ->capture_default_str();
  // Given alone, --checkpoint-every replaces the time interval (callback).
  command->add_option("--checkpoint-every", t.checkpoint_every,
                      "Save every N episodes instead (0: not by episodes)");
  command->add_flag("--json", options->json, "Print the summary as one JSON object");
  command
      ->add_option("--learner", options->learner,
                   "table (a Q-table), ntuple (a learned value function, cmd_train_learned.h), "
                   "or mlp (the same learner with a small neural network, engine/mlp.h)")
      ->check(CLI::IsMember({"table", "ntuple", "mlp"}))
      ->capture_default_str();
  auto value_flags = add_value_train_flags(*command);
  auto distributed = add_distributed_flags(*command);
  // A worker plays the learner's game: --game is required of the others.
  command->get_option("--game")->required(false);
  command->callback([options, command, value_flags, distributed] {
    if (distributed->role == "worker") {
      StopOnSignal stop_on_signal;
      run_distributed_worker(*command, *distributed, options->train.model, options->db,
                             options->json, &g_stop);
      return;
    }
    if (options->game.empty()) throw UsageError("--game is required");
    for (const char* flag : {"--max-staleness", "--refresh-games", "--publish-every",
                             "--workers-learn", "--worker-name"}) {
      if (distributed->role.empty() && command->get_option(flag)->count() > 0) {
        throw UsageError(std::string(flag) + " is a flag of --role learner or worker");
      }
    }
    if (distributed->role == "learner") {
      if (command->get_option("--learner")->count() > 0 && options->learner != "ntuple") {
        throw UsageError(
            "--role learner: distributed training learns value models "
            "(--learner ntuple)");
      }
      StopOnSignal stop_on_signal;
      run_distributed_learner(*command, *distributed, *value_flags, options->game, options->params,
                              options->train, options->db, options->json, &g_stop);
      return;
    }
    if (options->learner == "ntuple" || options->learner == "mlp") {
      value_flags->network = options->learner;
      StopOnSignal stop_on_signal;
      run_value_training(*command, *value_flags, options->game, options->params, options->train,
                         options->db, options->json, &g_stop);
      return;
    }
    TrainOptions train = options->train;
    if (command->count("--checkpoint-every") > 0 && command->count("--checkpoint-seconds") == 0) {
      train.checkpoint_seconds = 0;
    }
    train.learner.schedule = options->schedule == "constant"      ? EpsilonSchedule::kConstant
                             : options->schedule == "exponential" ? EpsilonSchedule::kExponential
                                                                  : EpsilonSchedule::kLinear;
    if (auto problem = check_train_options(train)) throw UsageError(*problem);
    auto game = require_game(options->game, options->params);
    if (train.opponent == "minimax") require_enumerable(*game);
    StopOnSignal stop_on_signal;
    train.stop = &g_stop;
    auto sink = open_training_store(options->db);
    // Made at the first tick, which says where a resumed model starts.
    std::optional<Progress> progress;
    TrainProgress last;
    LiveReporter live(options->db, train.model, store::TrainingRole::kSingle);
    store::LiveReport state;  // weights_version: the episodes of the table last saved
    auto report = train_model(*game, train, *sink, [&](const TrainProgress& p) {
      // The weights it plays with: those it starts from (the first tick), then each saved.
      if (!progress || p.checkpoint) state.weights_version = p.episodes;
      state.games = p.episodes;
      state.target = p.target;
      live.update(state, p.checkpoint);
      if (!progress) {
        progress.emplace(ProgressOptions{.unit = "episodes",
                                         .total = p.target,
                                         .initial = p.episodes - p.run_episodes,
                                         .label = "train",
                                         .quiet = options->json});
        // Where the model is kept, when the user did not say (the data folder).
        if (command->count("--db") == 0) {
          progress->note("train: model '" + train.model + "' in " + options->db);
        }
      }
      progress->update(p.episodes, [&] { return progress_detail(p); });
      last = p;
    });
    if (progress && report) {
      progress->set_detail(progress_detail(last));
      progress->finish();
    }
    progress.reset();  // ends the line before an error message
    if (!report) throw RunError(report.error());
    live.finish(report->episodes);
    if (options->json) {
      std::cout << nlohmann::json{{"model", report->model},
                                  {"db", report->db_path},
                                  {"resumed", report->resumed},
                                  {"interrupted", report->interrupted},
                                  {"episodes_before", report->episodes_before},
                                  {"episodes", report->episodes},
                                  {"states", report->states},
                                  {"entries", report->entries},
                                  {"seconds", report->seconds},
                                  {"episodes_per_second", report->episodes_per_second}}
                       .dump()
                << "\n";
    } else {
      std::cout << (report->interrupted ? "interrupted: " : "trained ") << "model '"
                << report->model << "' (" << game->name()
                << "): " << report->episodes - report->episodes_before << " episodes this run"
                << (report->resumed
                        ? " (resumed at " + std::to_string(report->episodes_before) + ")"
                        : "")
                << ", " << report->episodes << " in all; " << report->states << " states, "
                << report->entries << " entries; " << std::fixed << std::setprecision(2)
                << report->seconds << " s, " << human_rate(report->episodes_per_second)
                << " episodes/s; saved in " << report->db_path << "\n";
    }
    if (report->interrupted) throw RunError("training interrupted; the same command resumes it");
  });
}

TABULA_COMMAND(40, add_train_command);

}  // namespace tabula::cli
