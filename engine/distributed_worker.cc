// A worker of distributed training (engine/distributed_training.h): waits for
// the learner's run, plays self-play games with the newest weights it has and
// the run's exploration, and uploads each one; looks for newer weights every
// `refresh_games` games (the learner's published weights, else its newest
// version); waits while the learner is that far behind that new
// games would be too stale; rides out a lost database.
#include <algorithm>
#include <thread>
#include <utility>

#include <nlohmann/json.hpp>

#include "engine/distributed_training.h"
#include "engine/registry.h"
#include "engine/trainer.h"

namespace tabula {
namespace {

using Clock = std::chrono::steady_clock;

Result<GameParams> params_of(const std::string& json) {
  const auto j = nlohmann::json::parse(json, nullptr, false);
  if (!j.is_object()) return make_error("the run's game parameters are not a JSON object: " + json);
  GameParams params;
  for (const auto& [key, value] : j.items()) {
    params[key] = value.is_string() ? value.get<std::string>() : value.dump();
  }
  return params;
}

class Worker {
 public:
  Worker(const DistributedWorkerOptions& options, const ModelSource& models,
         TrainingExchange& exchange, const WorkerProgressFn& progress)
      : options_(options), models_(models), exchange_(exchange), progress_(progress) {
    report_.model = options.model;
    report_.db = exchange.where();
  }

  Result<DistributedWorkerReport> run() {
    const auto start = Clock::now();
    auto done = play_all();
    report_.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    if (!done) return done.failure();
    if (report_.worker_id != 0) {
      (void)retrying<Unit>([&] { return exchange_.heartbeat(report_.worker_id, version_, true); });
    }
    return report_;
  }

 private:
  bool stopped() const { return options_.stop && options_.stop->load(); }

  // `call` until it succeeds, fails otherwise than by a lost connection, or
  // the worker is stopped; reconnecting in between (100 ms, doubling to 1 s).
  template <class T, class F>
  Result<T> retrying(F call) {
    auto backoff = std::chrono::milliseconds(100);
    bool lost = false;
    for (;;) {
      Result<T> result = call();
      if (result || !exchange_.connection_lost(result.failure()) || stopped()) {
        if (lost && result) ++report_.reconnects;
        return result;
      }
      if (!lost) note("database lost (" + result.error() + "): reconnecting");
      lost = true;
      std::this_thread::sleep_for(backoff);
      backoff = std::min(backoff * 2, std::chrono::milliseconds(1000));
      (void)exchange_.reconnect();
    }
  }

  void note(const std::string& line) {
    if (progress_) progress_(report_, line);
  }

  // The run of the model, once its learner has registered it.
  Result<std::optional<DistributedRun>> wait_for_run() {
    bool said = false;
    for (;;) {
      auto run = retrying<std::optional<DistributedRun>>(
          [&] { return exchange_.find_run(options_.model); });
      if (!run || *run || stopped()) return run;
      if (!said) note("waiting for the learner of model '" + options_.model + "'");
      said = true;
      std::this_thread::sleep_for(options_.poll);
    }
  }

  // `bytes` as the weights to play with, `games` their version.
  Result<Unit> load(const DistributedRun& run, const DynValueTrainer& trainer,
                    const std::string& bytes, std::int64_t games) {
    auto loaded = NTupleNetwork::deserialize(bytes);
    if (!loaded) {
      return make_error(report_.db + ": model '" + run.model + "' version " +
                        std::to_string(games) + ": " + loaded.error());
    }
    if (!(loaded->layout() == trainer.layout())) {
      return make_error(report_.db + ": model '" + run.model +
                        "': its n-tuple layout is not the game's");
    }
    net_.emplace(std::move(loaded).value());
    version_ = games;
    ++report_.versions;
    return Unit{};
  }

  // Loads the newest weights when they are not the ones played with: the
  // weights the learner published for the workers when there are any (they
  // are at least as new as its newest version), else the newest version.
  Result<Unit> refresh(const DistributedRun& run, const DynValueTrainer& trainer) {
    for (;;) {
      auto published = retrying<std::optional<PublishedWeights>>(
          [&] { return exchange_.published_weights(run.id, /*with_weights=*/false); });
      if (!published) return published.failure();
      if (*published) {
        const std::pair name((*published)->learner_epoch, (*published)->games);
        if (net_ && playing_published_ == name) return Unit{};
        auto full = retrying<std::optional<PublishedWeights>>(
            [&] { return exchange_.published_weights(run.id, /*with_weights=*/true); });
        if (!full) return full.failure();
        if (*full) {  // else taken down in between: the versions below
          if (auto done = load(run, trainer, (*full)->weights, (*full)->games); !done) return done;
          playing_published_ = std::pair((*full)->learner_epoch, (*full)->games);
          return Unit{};
        }
      }
      auto newest = retrying<std::optional<std::int64_t>>(
          [&] { return exchange_.newest_version(run.model_id); });
      if (!newest) return newest.failure();
      // Weights published by a learner since taken over hold games its
      // successor learns again: back to the newest version.
      if (*newest && (!net_ || playing_published_ || **newest > version_)) {
        auto checkpoint = retrying<std::optional<ValueCheckpoint>>(
            [&] { return models_.load_value_checkpoint(run.model_id, **newest); });
        if (!checkpoint) return checkpoint.failure();
        if (*checkpoint) {
          if (auto done = load(run, trainer, (*checkpoint)->weights, **newest); !done) return done;
          playing_published_.reset();
        }
      }
      if (net_) return Unit{};
      if (stopped()) return Unit{};
      std::this_thread::sleep_for(options_.poll);  // the learner has published nothing yet
    }
  }

  // Waits while the learner is too far behind; false when the run finished.
  Result<bool> wait_for_learner(const DistributedRun& run) {
    const std::int64_t limit =
        max_pending_games(run.settings.max_staleness, run.settings.checkpoint_every);
    for (;;) {
      auto pending = retrying<std::int64_t>([&] { return exchange_.pending_games(run.id); });
      if (!pending) return pending.failure();
      if (*pending < limit || stopped()) return true;
      auto beat =
          retrying<Unit>([&] { return exchange_.heartbeat(report_.worker_id, version_, false); });
      if (!beat) return beat.failure();
      auto now = retrying<std::optional<DistributedRun>>(
          [&] { return exchange_.find_run(options_.model); });
      if (!now) return now.failure();
      if (!*now || (*now)->finished) return false;
      std::this_thread::sleep_for(options_.poll);
    }
  }

  Result<Unit> play_all() {
    auto found = wait_for_run();
    if (!found) return found.failure();
    if (!*found) return Unit{};  // stopped while waiting
    const DistributedRun run = **found;
    if (run.finished) {
      report_.finished = true;
      note("the run of model '" + run.model + "' has finished");
      return Unit{};
    }
    if (run.settings.learner != "ntuple") {
      return make_error(report_.db + ": the run of model '" + run.model + "' has learner '" +
                        run.settings.learner + "', which this worker cannot play for");
    }
    auto params = params_of(run.settings.game_params);
    if (!params) return params.failure();
    auto game = make_game(run.settings.game, *params);
    if (!game)
      return make_error(report_.db + ": the run of model '" + run.model + "': " + game.error());
    auto settings = parse_distributed_settings(run.settings.hyperparams);
    if (!settings) return make_error(report_.db + ": " + settings.error());
    ValueTrainerConfig config;
    config.params = settings->learner;
    config.seed = settings->seed;
    config.horizon = run.settings.target_games;
    auto trainer = (*game)->make_value_trainer(config);
    if (!trainer) return trainer.failure();
    LearnerParams schedule;
    schedule.epsilon = settings->learner.epsilon;
    schedule.epsilon_min = settings->learner.epsilon_min;
    const std::int64_t refresh_games =
        std::max<std::int64_t>(1, options_.refresh_games.value_or(run.settings.refresh_games));
    const bool learns = workers_learn(run.settings.hyperparams);

    auto id =
        retrying<std::int64_t>([&] { return exchange_.register_worker(run.id, options_.name); });
    if (!id) return id.failure();
    report_.worker_id = *id;
    note("worker " + std::to_string(*id) + " of model '" + run.model + "' (" + run.settings.game +
         ")");
    std::int64_t since_refresh = refresh_games;
    while (!stopped()) {
      if (since_refresh >= refresh_games) {
        auto waited = wait_for_learner(run);
        if (!waited) return waited.failure();
        if (!*waited) {
          report_.finished = true;
          return Unit{};
        }
        if (auto loaded = refresh(run, **trainer); !loaded) return loaded;
        if (!net_) return Unit{};  // stopped before the first version
        since_refresh = 0;
      }
      // The stream: this worker's own, distinct for each of its games.
      const auto stream = static_cast<std::uint64_t>(report_.worker_id) << 32 |
                          static_cast<std::uint64_t>(report_.games);
      const RecordedGame record =
          (*trainer)->play_game(*net_, stream, epsilon_at(schedule, version_, config.horizon));
      WorkerGame upload;
      upload.worker_id = report_.worker_id;
      upload.sequence = report_.games;
      upload.weights_version = version_;
      upload.start = record.start;
      upload.moves = encode_moves(record);
      upload.plies = static_cast<std::int64_t>(record.moves.size());
      auto running = retrying<bool>([&] { return exchange_.add_game(run.id, upload); });
      if (!running) return running.failure();
      ++report_.games;
      ++since_refresh;
      // The worker's own policy only: the learner learns the game for the model.
      if (learns) {
        if (auto learned = (*trainer)->learn_game(*net_, record, version_); learned)
          ++report_.learned;
      }
      if (!*running) {
        report_.finished = true;
        return Unit{};
      }
    }
    return Unit{};
  }

  const DistributedWorkerOptions& options_;
  const ModelSource& models_;
  TrainingExchange& exchange_;
  const WorkerProgressFn& progress_;
  DistributedWorkerReport report_;
  std::optional<NTupleNetwork> net_;
  std::int64_t version_ = 0;
  // The learner epoch and games of the published weights net_ holds (nullopt:
  // net_ is a version's checkpoint).
  std::optional<std::pair<std::int64_t, std::int64_t>> playing_published_;
};

}  // namespace

Result<DistributedWorkerReport> run_distributed_worker(const DistributedWorkerOptions& options,
                                                       const ModelSource& models,
                                                       TrainingExchange& exchange,
                                                       const WorkerProgressFn& progress) {
  if (options.model.empty()) return make_error("--model: a model name is required");
  if (options.refresh_games && *options.refresh_games < 1) {
    return make_error("--refresh-games must be >= 1");
  }
  return Worker(options, models, exchange, progress).run();
}

}  // namespace tabula
