#include "clients/cli/cmd_train_distributed.h"

#include <unistd.h>

#include <algorithm>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "clients/cli/common.h"
#include "clients/cli/live_report.h"
#include "clients/cli/progress.h"
#include "engine/distributed_training.h"
#include "store/distributed_training.h"
#include "store/models.h"

namespace tabula::cli {
namespace {

std::unique_ptr<store::DistributedTrainingStore> open_exchange(const std::string& url) {
  auto exchange = store::DistributedTrainingStore::open(url);
  if (!exchange) throw RunError(exchange.error());
  return std::move(exchange).value();
}

std::string default_worker_name() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  return std::string(host[0] ? host : "worker") + ":" + std::to_string(getpid());
}

}  // namespace

std::shared_ptr<DistributedFlags> add_distributed_flags(CLI::App& command) {
  auto flags = std::make_shared<DistributedFlags>();
  command
      .add_option("--role", flags->role,
                  "Distributed training: learner (learns the games the workers upload, publishes "
                  "the weights) or worker (plays them; needs only --db and --model)")
      ->check(CLI::IsMember({"learner", "worker"}));
  command
      .add_option("--max-staleness", flags->max_staleness,
                  "learner: ignore (and count) games played with weights more than this many "
                  "versions (--checkpoint-every games each) older than the newest")
      ->capture_default_str();
  command
      .add_option("--refresh-games", flags->refresh_games,
                  "learner: workers look for new weights at least every N games (a worker's own "
                  "flag overrides it for that worker)")
      ->capture_default_str();
  command
      .add_option("--publish-every", flags->publish_every,
                  "learner: publish the weights the workers play with every N games (one row "
                  "replaced each time; 0: only with the versions of --checkpoint-every)")
      ->capture_default_str();
  command
      .add_option("--workers-learn", flags->workers_learn,
                  "learner: each worker also learns its own games into its copy of the weights "
                  "until the next published ones (its policy only; the model is the learner's); 0: "
                  "they play with the published weights as they are")
      ->capture_default_str();
  command.add_option("--worker-name", flags->worker_name,
                     "worker: its name in the database (default host:pid)");
  return flags;
}

void run_distributed_learner(const CLI::App& command, const DistributedFlags& distributed,
                             const ValueTrainFlags& flags, const std::string& game_name,
                             const std::vector<std::string>& params, const TrainOptions& train,
                             const std::string& db, bool json, const std::atomic<bool>* stop) {
  const auto given = [&](const char* flag) { return command.get_option(flag)->count() > 0; };
  for (const char* flag : {"--threads", "--worker-name"}) {
    if (given(flag)) throw UsageError(std::string(flag) + " is not a learner's flag");
  }
  DistributedLearnerOptions options;
  options.train = value_train_options(command, flags, game_name, train);
  options.train.threads = 1;
  options.max_staleness = distributed.max_staleness;
  options.refresh_games = distributed.refresh_games;
  options.publish_every = distributed.publish_every;
  options.workers_learn = distributed.workers_learn;
  if (auto problem = check_distributed_learner_options(options)) throw UsageError(*problem);
  auto game = require_game(game_name, params);
  options.train.stop = stop;
  auto sink = open_training_store(db);
  auto exchange = open_exchange(db);
  std::optional<Progress> progress;
  const std::int64_t target = options.train.games;
  LiveReporter live(db, train.model, store::TrainingRole::kLearner);
  store::LiveReport state;
  auto report = tabula::run_distributed_learner(
      *game, options, *sink, *exchange, [&](const DistributedProgress& p) {
        if (p.note.empty()) {
          if (!p.evaluation.empty()) ++state.evaluations;
          state.games = p.games;
          state.target = target;
          // The weights the workers play with: the newest publication
          // (--publish-every) or, before one, the newest version.
          state.weights_version = std::max(p.version, p.published);
          state.workers = p.workers;
          live.update(state, p.checkpoint || !p.evaluation.empty());
        }
        if (!progress) {
          progress.emplace(ProgressOptions{.unit = "games",
                                           .total = target,
                                           .initial = p.games,
                                           .label = "learn",
                                           .quiet = json});
          if (!given("--db")) progress->note("train: model '" + train.model + "' in " + db);
        }
        if (!p.note.empty()) {
          progress->note("learner: " + p.note);
          return;
        }
        progress->update(p.games, [&] {
          std::ostringstream out;
          out << "version " << p.version << ", " << p.workers << " worker"
              << (p.workers == 1 ? "" : "s");
          if (p.stale_games > 0) out << ", " << p.stale_games << " stale";
          if (p.rejected_games > 0) out << ", " << p.rejected_games << " rejected";
          return out.str();
        });
        if (!p.evaluation.empty() && !json) {
          progress->note("version " + std::to_string(p.version) + ": " + p.evaluation);
        }
      });
  if (progress && report) progress->finish();
  progress.reset();
  if (!report) throw RunError(report.error());
  live.finish(report->games);
  const std::int64_t learned = report->games - report->games_before;
  const double rate = report->seconds > 0 ? learned / report->seconds : 0.0;
  if (json) {
    std::cout << nlohmann::json{{"model", report->model},
                                {"db", report->db},
                                {"role", "learner"},
                                {"learner", "ntuple"},
                                {"resumed", report->resumed},
                                {"interrupted", report->interrupted},
                                {"episodes_before", report->games_before},
                                {"episodes", report->games},
                                {"stale_games", report->stale_games},
                                {"rejected_games", report->rejected_games},
                                {"versions", report->versions},
                                {"publications", report->publications},
                                {"reconnects", report->reconnects},
                                {"seconds", report->seconds},
                                {"games_per_second", rate},
                                {"eval_seconds", report->eval_seconds}}
                     .dump()
              << "\n";
  } else {
    std::cout << (report->interrupted ? "interrupted: " : "learned ") << "model '" << report->model
              << "' (" << game->name() << ", ntuple, distributed): " << learned << " games this run"
              << (report->resumed ? " (resumed at " + std::to_string(report->games_before) + ")"
                                  : "")
              << ", " << report->games << " in all; " << report->versions << " versions published, "
              << report->stale_games << " stale and " << report->rejected_games
              << " rejected games ignored; " << std::fixed << std::setprecision(1)
              << report->seconds << " s, " << std::setprecision(0) << rate << " games/s; saved in "
              << report->db << "\n";
  }
  if (report->interrupted) throw RunError("training interrupted; the same command resumes it");
}

void run_distributed_worker(const CLI::App& command, const DistributedFlags& distributed,
                            const std::string& model, const std::string& db, bool json,
                            const std::atomic<bool>* stop) {
  // A worker takes everything else from the learner's run.
  for (const CLI::Option* option : command.get_options()) {
    const std::string name = option->get_name(false, true);
    if (option->count() == 0) continue;
    if (name == "--role" || name == "--model" || name == "--db" || name == "--json" ||
        name == "--refresh-games" || name == "--worker-name" || name == "--help") {
      continue;
    }
    throw UsageError(name + ": a worker takes the game and the settings from the learner's run " +
                     "(give it only --db and --model)");
  }
  DistributedWorkerOptions options;
  options.model = model;
  options.name = distributed.worker_name.empty() ? default_worker_name() : distributed.worker_name;
  if (command.get_option("--refresh-games")->count() > 0) {
    if (distributed.refresh_games < 1) throw UsageError("--refresh-games must be >= 1");
    options.refresh_games = distributed.refresh_games;
  }
  options.stop = stop;
  // Opened for writing first: a worker started before its learner finds an
  // empty database, which it makes Tabula's (then waits for the run).
  auto exchange = open_exchange(db);
  auto models = store::ModelLibrary::open(db);
  if (!models) throw RunError(models.error());
  auto report = tabula::run_distributed_worker(
      options, **models, *exchange, [&](const DistributedWorkerReport&, const std::string& line) {
        if (!json) std::cerr << "worker: " << line << "\n";
      });
  if (!report) throw RunError(report.error());
  if (json) {
    std::cout << nlohmann::json{{"model", report->model},
                                {"db", report->db},
                                {"role", "worker"},
                                {"worker", report->worker_id},
                                {"games", report->games},
                                {"versions", report->versions},
                                {"learned", report->learned},
                                {"reconnects", report->reconnects},
                                {"finished", report->finished},
                                {"seconds", report->seconds}}
                     .dump()
              << "\n";
  } else {
    std::cout << "worker " << report->worker_id << " of model '" << report->model
              << "': " << report->games << " games played with " << report->versions
              << " weights versions in " << std::fixed << std::setprecision(1) << report->seconds
              << " s; " << (report->finished ? "the run has finished" : "stopped") << "\n";
  }
}

}  // namespace tabula::cli
