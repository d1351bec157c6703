#include "engine/training.h"

#include <algorithm>
#include <chrono>
#include <memory>

#include <nlohmann/json.hpp>

namespace tabula {
namespace {

using Clock = std::chrono::steady_clock;

const char* schedule_name(EpsilonSchedule schedule) {
  switch (schedule) {
    case EpsilonSchedule::kConstant:
      return "constant";
    case EpsilonSchedule::kLinear:
      return "linear";
    case EpsilonSchedule::kExponential:
      return "exponential";
  }
  return "linear";
}

std::string strip_model_prefix(const std::string& spec) {
  return spec.rfind("model:", 0) == 0 ? spec.substr(6) : spec;
}

struct Opponent {
  OpponentKind kind = OpponentKind::kSelf;
  std::shared_ptr<const QTable> table;
};

Result<Opponent> resolve_opponent(const TrainOptions& options, const DynGame& game,
                                  const ModelSource& models) {
  if (options.opponent == "self") return Opponent{};
  if (options.opponent == "random") return Opponent{OpponentKind::kRandom, nullptr};
  if (options.opponent == "minimax") return Opponent{OpponentKind::kMinimax, nullptr};
  const std::string name = strip_model_prefix(options.opponent);
  auto found = models.find_model(name);
  if (!found) return found.failure();
  if (!*found) {
    return make_error("unknown opponent '" + options.opponent +
                      "': not self, random, minimax or a model in " + models.where());
  }
  if (auto same = check_model_game(**found, game, models.where()); !same) return same.failure();
  auto table = std::make_shared<QTable>();
  if (auto loaded = models.load_table((*found)->id, *table); !loaded) return loaded.failure();
  return Opponent{OpponentKind::kModel, std::move(table)};
}

}  // namespace

Result<bool> check_model_game(const ModelInfo& model, const DynGame& game, const std::string& db) {
  if (model.game != game.name()) {
    return make_error(db + ": model '" + model.name + "' is a " + model.game + " model, not " +
                      std::string(game.name()));
  }
  const std::string params = game_params_json(game.params());
  if (nlohmann::json::parse(model.game_params, nullptr, false) != nlohmann::json::parse(params)) {
    return make_error(db + ": model '" + model.name + "' was trained with game parameters " +
                      model.game_params + ", not " + params);
  }
  return true;
}

std::string game_params_json(const GameParams& params) {
  nlohmann::json object = nlohmann::json::object();
  for (const auto& [key, value] : params) object[key] = value;
  return object.dump();
}

std::string hyperparams_json(const TrainOptions& options) {
  const LearnerParams& p = options.learner;
  return nlohmann::json{{"alpha", p.alpha},
                        {"omega", p.omega},
                        {"gamma", p.gamma},
                        {"epsilon", p.epsilon},
                        {"epsilon_min", p.epsilon_min},
                        {"epsilon_schedule", schedule_name(p.schedule)},
                        {"lambda", p.lambda},
                        {"max_steps", p.max_steps},
                        {"loss_weight", p.loss_weight},
                        {"opponent", options.opponent},
                        {"seed", options.seed},
                        {"threads", options.threads},
                        {"checkpoint_seconds", options.checkpoint_seconds},
                        {"checkpoint_every", options.checkpoint_every},
                        {"episodes", options.episodes}}
      .dump();
}

std::optional<std::string> check_train_options(const TrainOptions& o) {
  const LearnerParams& p = o.learner;
  if (o.model.empty()) return "--model: a model name is required";
  if (o.episodes < 0) return "--episodes must be >= 0";
  if (o.threads < 1 || o.threads > 64) return "--threads must be in 1..64";
  if (o.checkpoint_every < 0) return "--checkpoint-every must be >= 0 (0: not by episodes)";
  if (!(o.checkpoint_seconds >= 0 && o.checkpoint_seconds <= 1e9)) {
    return "--checkpoint-seconds must be >= 0 (0: not by time)";
  }
  if (!(p.alpha > 0 && p.alpha <= 1)) return "--alpha must be in (0, 1]";
  if (!(p.omega >= 0 && p.omega <= 1)) return "--omega must be in [0, 1] (0: constant --alpha)";
  if (!(p.gamma >= 0 && p.gamma <= 1)) return "--gamma must be in [0, 1]";
  if (!(p.epsilon >= 0 && p.epsilon <= 1)) return "--epsilon must be in [0, 1]";
  if (!(p.epsilon_min >= 0 && p.epsilon_min <= p.epsilon)) {
    return "--epsilon-min must be in [0, --epsilon]";
  }
  if (!(p.lambda >= 0 && p.lambda <= 1)) return "--lambda must be in [0, 1]";
  if (p.max_steps < 1) return "--max-steps must be >= 1";
  if (!(p.loss_weight >= 1)) return "--loss-weight must be >= 1";
  return std::nullopt;
}

Result<TrainReport> train_model(const DynGame& game, const TrainOptions& options,
                                CheckpointSink& sink, const TrainProgressFn& progress) {
  if (auto problem = check_train_options(options)) return make_error(*problem);
  const std::shared_ptr<const ModelSource> models = sink.models();

  TrainReport report;
  report.model = options.model;
  report.db_path = sink.where();
  auto found = models->find_model(options.model);
  if (!found) return found.failure();
  QTable table;
  ModelInfo model;
  if (*found) {
    model = **found;
    if (auto same = check_model_game(model, game, sink.where()); !same) return same.failure();
    if (auto loaded = models->load_table(model.id, table); !loaded) return loaded.failure();
    report.resumed = true;
  }
  auto opponent = resolve_opponent(options, game, *models);
  if (!opponent) return make_error(opponent.error());

  TrainerConfig config;
  config.params = options.learner;
  config.seed = options.seed;
  config.threads = options.threads;
  config.horizon = options.episodes;
  config.opponent = opponent->kind;
  config.opponent_table = opponent->table;
  config.stop = options.stop;
  auto trainer = game.make_trainer(config);
  if (!trainer) return make_error(trainer.error());

  if (!*found) {
    auto made = sink.create_model(options.model, std::string(game.name()),
                                  game_params_json(game.params()), hyperparams_json(options));
    if (!made) return made.failure();
    model = *made;
  }
  auto run_id =
      sink.begin_run({model.id, model.episodes, options.seed, options.threads, options.opponent});
  if (!run_id) return run_id.failure();

  const auto start = Clock::now();
  // One thread: rounds of kRoundEpisodes (the clock is read and progress
  // reported once a round), shorter if the episode interval is; several: the
  // fixed merge rounds.
  const std::int64_t round = options.threads > 1 ? DynTrainer::kRoundEpisodes * options.threads
                             : options.checkpoint_every > 0
                                 ? std::min(DynTrainer::kRoundEpisodes, options.checkpoint_every)
                                 : DynTrainer::kRoundEpisodes;
  const auto seconds = [](double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  };
  const bool by_time = options.checkpoint_seconds > 0;
  auto next_checkpoint = start + seconds(options.checkpoint_seconds);
  std::int64_t done = model.episodes, last_checkpoint = done;
  report.episodes_before = done;
  RoundStats window;  // since the previous checkpoint
  nlohmann::json metrics = nlohmann::json::array();
  const auto stopped = [&] { return options.stop && options.stop->load(); };

  const auto snapshot = [&](bool checkpoint) {
    TrainProgress p;
    p.episodes = done;
    p.target = options.episodes;
    p.run_episodes = done - report.episodes_before;
    p.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    p.episodes_per_second = p.seconds > 0 ? static_cast<double>(p.run_episodes) / p.seconds : 0;
    p.states = table.num_rows();
    p.entries = table.num_entries();
    p.epsilon = epsilon_at(options.learner, std::max<std::int64_t>(done - 1, 0), options.episodes);
    if (window.episodes > 0) {
      p.mean_plies = static_cast<double>(window.plies) / static_cast<double>(window.episodes);
      p.mean_outcome = window.outcome / static_cast<double>(window.episodes);
    }
    p.checkpoint = checkpoint;
    return p;
  };
  const auto checkpoint = [&](RunStatus status) -> Result<bool> {
    const TrainProgress p = snapshot(true);
    if (window.episodes > 0) {
      metrics.push_back({{"episodes", p.episodes},
                         {"seconds", p.seconds},
                         {"episodes_per_second", p.episodes_per_second},
                         {"epsilon", p.epsilon},
                         {"mean_episode_length", p.mean_plies},
                         {"mean_outcome", p.mean_outcome},
                         {"states", p.states},
                         {"entries", p.entries}});
    }
    const auto saving = Clock::now();
    Checkpoint c;
    c.model_id = model.id;
    c.run_id = *run_id;
    c.episodes = done;
    c.run_episodes = done - report.episodes_before;
    c.hyperparams = hyperparams_json(options);
    c.metrics = metrics.dump();
    c.status = status;
    if (auto saved = sink.save_checkpoint(c, table); !saved) {
      return make_error(checkpoint_not_saved(done, last_checkpoint, "episodes", saved.error()));
    }
    const auto saved = Clock::now();
    next_checkpoint =
        saved + std::max(seconds(options.checkpoint_seconds),
                         seconds(kCheckpointCostRatio *
                                 std::chrono::duration<double>(saved - saving).count()));
    if (progress) progress(p);
    window = {};
    last_checkpoint = done;
    return true;
  };

  if (progress) progress(snapshot(false));  // where the run starts
  while (done < options.episodes && !stopped()) {
    // Rounds start at multiples of `round`, whatever episode the run began at.
    const std::int64_t count = std::min(round - done % round, options.episodes - done);
    const RoundStats stats = (*trainer)->run_round(table, done, count);
    done += stats.episodes;
    window.episodes += stats.episodes;
    window.plies += stats.plies;
    window.outcome += stats.outcome;
    if (stats.episodes < count) break;  // stopped mid-round
    const bool due =
        (options.checkpoint_every > 0 && done - last_checkpoint >= options.checkpoint_every) ||
        (by_time && Clock::now() >= next_checkpoint);
    if (due && done < options.episodes) {
      if (auto saved = checkpoint(RunStatus::kRunning); !saved) return saved.failure();
    } else if (progress) {
      progress(snapshot(false));
    }
  }
  report.interrupted = done < options.episodes;
  if (auto saved = checkpoint(report.interrupted ? RunStatus::kInterrupted : RunStatus::kFinished);
      !saved) {
    return saved.failure();
  }
  report.episodes = done;
  report.states = table.num_rows();
  report.entries = table.num_entries();
  report.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  report.episodes_per_second =
      report.seconds > 0 ? static_cast<double>(done - report.episodes_before) / report.seconds : 0;
  return report;
}

std::string checkpoint_not_saved(std::int64_t at, std::int64_t kept, const char* unit,
                                 const std::string& why) {
  std::string count(" ");
  count += unit;
  return "checkpoint at " + std::to_string(at) + count + " not saved: " + why +
         (kept > 0 ? "; the database keeps the checkpoint at " + std::to_string(kept) + count +
                         " (run the same command again to resume from it)"
                   : "; the database keeps the model as it was before this run");
}

}  // namespace tabula
