#include "engine/value_training.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "engine/agent.h"
#include "engine/opening_book.h"
#include "engine/opening_match.h"
#include "engine/store.h"
#include "engine/trainer.h"
#include "engine/training.h"
#include "engine/value_store.h"

namespace tabula {
namespace {

using Clock = std::chrono::steady_clock;
using Access = sql::Database::Access;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// What fixes the learned weights: a resumed model must be trained with the same.
nlohmann::json learner_json(const ValueTrainOptions& o) {
  const ValueLearnerParams& p = o.learner;
  return {{"learner", "ntuple"},
          {"alpha", p.alpha},
          {"lambda", p.lambda},
          {"epsilon", p.epsilon},
          {"epsilon_min", p.epsilon_min},
          {"max_plies", p.max_plies},
          {"seed", o.seed},
          {"threads", o.threads},
          {"checkpoint_every", o.checkpoint_every}};
}

std::string hyperparams(const ValueTrainOptions& o) {
  nlohmann::json j = learner_json(o);
  j["episodes"] = o.games;
  j["eval_pairs"] = o.eval_pairs;
  j["eval_depth"] = o.eval_depth;
  return j.dump();
}

// The stored parameter that differs from this run's, if any.
std::optional<std::string> changed_parameter(const ModelInfo& model, const ValueTrainOptions& o) {
  const auto stored = nlohmann::json::parse(model.hyperparams, nullptr, false);
  if (!stored.is_object()) return std::nullopt;
  const nlohmann::json current = learner_json(o);
  for (const auto& [key, value] : current.items()) {
    if (stored.contains(key) && stored[key] != value) {
      return key + " " + stored[key].dump() + " (this run: " + value.dump() + ")";
    }
  }
  return std::nullopt;
}

nlohmann::ordered_json stats_json(const OpeningMatchResult& r) {
  const MatchStats s = r.stats();
  nlohmann::ordered_json j = {
      {"win", r.wins}, {"draw", r.draws}, {"loss", r.losses}, {"score", s.score}};
  j["elo"] = s.elo ? nlohmann::ordered_json(*s.elo) : nlohmann::ordered_json();
  j["elo_error"] = s.elo_error ? nlohmann::ordered_json(*s.elo_error) : nlohmann::ordered_json();
  return j;
}

}  // namespace

std::optional<std::string> check_value_train_options(const ValueTrainOptions& o) {
  const ValueLearnerParams& p = o.learner;
  if (o.model.empty()) return "--model: a model name is required";
  if (o.model.find('@') != std::string::npos) return "--model: '@' names checkpoints (NAME@GAMES)";
  if (o.games < 0) return "--episodes (games) must be >= 0";
  if (o.threads < 1 || o.threads > 64) return "--threads must be in 1..64";
  if (o.checkpoint_every < 1) return "--checkpoint-every must be >= 1";
  if (!(p.alpha > 0 && p.alpha <= 1)) return "--alpha must be in (0, 1]";
  if (!(p.lambda >= 0 && p.lambda <= 1)) return "--lambda must be in [0, 1]";
  if (!(p.epsilon >= 0 && p.epsilon <= 1)) return "--epsilon must be in [0, 1]";
  if (!(p.epsilon_min >= 0 && p.epsilon_min <= p.epsilon)) {
    return "--epsilon-min must be in [0, --epsilon]";
  }
  if (p.max_plies < 1) return "--max-steps must be >= 1";
  if (o.eval_pairs < 0) return "--eval-pairs must be >= 0";
  if (o.eval_depth < 1 || o.eval_depth > 20) return "--eval-depth must be in 1..20";
  return std::nullopt;
}

Result<std::string> evaluate_checkpoint(const DynGame& game, const std::string& db_path,
                                        const std::string& model_spec,
                                        const ValueTrainOptions& options) {
  std::vector<std::unique_ptr<DynState>> openings;
  if (!options.openings.empty()) {
    auto loaded = load_openings(game, options.openings);
    if (!loaded) return make_error(loaded.error());
    openings = std::move(loaded).value();
  }
  AgentOptions learned;
  learned.db_path = db_path;
  learned.depth = options.eval_depth;
  learned.oracle_dir = options.oracle_dir;
  const AgentFactory player = [&] { return make_agent(game, "model:" + model_spec, learned); };
  nlohmann::ordered_json vs = nlohmann::ordered_json::object();
  struct Opponent {
    const char* name;
    const char* spec;
    int depth;
  };
  for (const Opponent& o :
       {Opponent{"random", "random", 0}, Opponent{"alphabeta-2", "alphabeta", 2},
        Opponent{"alphabeta-4", "alphabeta", 4}}) {
    AgentOptions opponent_options;
    opponent_options.depth = o.depth;
    opponent_options.oracle_dir = options.oracle_dir;
    const AgentFactory opponent = [&] { return make_agent(game, o.spec, opponent_options); };
    if (o.depth > 0 && !opponent()) continue;  // a game without an evaluation: random only
    OpeningMatchOptions match;
    match.pairs = options.eval_pairs;
    match.threads = options.threads;
    match.seed = options.seed;
    auto result = play_opening_match(game, player, opponent, openings, match);
    if (!result) return make_error(result.error());
    vs[o.name] = stats_json(*result);
  }
  return nlohmann::ordered_json{
      {"depth", options.eval_depth}, {"pairs", options.eval_pairs}, {"vs", vs}}
      .dump();
}

Result<ValueTrainReport> train_value_model(const DynGame& game, const ValueTrainOptions& options,
                                           const ValueTrainProgressFn& progress) {
  if (auto problem = check_value_train_options(options)) return make_error(*problem);
  auto store_or = Store::open(options.db_path, Access::kWrite);
  if (!store_or) return make_error(store_or.error());
  Store& store = **store_or;

  ValueTrainerConfig config;
  config.params = options.learner;
  config.seed = options.seed;
  config.threads = options.threads;
  config.horizon = options.games;
  auto trainer_or = game.make_value_trainer(config);
  if (!trainer_or) return make_error(trainer_or.error());
  DynValueTrainer& trainer = **trainer_or;

  ValueTrainReport report;
  report.model = options.model;
  report.db_path = options.db_path;
  auto found = store.find_model(options.model);
  if (!found) return make_error(found.error());
  ModelInfo model;
  std::optional<NTupleNetwork> net;
  if (*found) {
    model = **found;
    if (auto same = check_model_game(model, game, options.db_path); !same)
      return make_error(same.error());
    if (!is_value_model(model)) {
      return make_error(options.db_path + ": model '" + model.name +
                        "' is a Q-table (train it with --learner table)");
    }
    if (auto changed = changed_parameter(model, options)) {
      return make_error(options.db_path + ": model '" + model.name + "' was trained with " +
                        *changed + "; resume it with the same settings or train a new model");
    }
    auto checkpoint = load_value_checkpoint(store, model.id, std::nullopt);
    if (!checkpoint) return make_error(checkpoint.error());
    if (*checkpoint) {
      auto loaded = NTupleNetwork::deserialize((*checkpoint)->weights);
      if (!loaded)
        return make_error(options.db_path + ": model '" + model.name + "': " + loaded.error());
      if (!(loaded->layout() == trainer.layout())) {
        return make_error(options.db_path + ": model '" + model.name +
                          "': its n-tuple layout is not this game's");
      }
      net.emplace(std::move(loaded).value());
      report.games_before = (*checkpoint)->games;
      report.total_seconds = (*checkpoint)->seconds;
    }
    report.resumed = true;
  } else {
    auto made = store.create_model(options.model, std::string(game.name()),
                                   game_params_json(game.params()), hyperparams(options));
    if (!made) return make_error(made.error());
    model = *made;
  }
  if (!net) {
    auto fresh = NTupleNetwork::create(trainer.layout());
    if (!fresh) return make_error(fresh.error());
    net.emplace(std::move(fresh).value());
  }

  auto run_id =
      store.begin_run(model.id, report.games_before, options.seed, options.threads, "self");
  if (!run_id) return make_error(run_id.error());
  Checkpoint progress_row;
  progress_row.model_id = model.id;
  progress_row.run_id = *run_id;
  progress_row.hyperparams = hyperparams(options);
  nlohmann::json metrics = nlohmann::json::array();

  const auto start = Clock::now();
  double eval_seconds = 0;
  std::int64_t games = report.games_before;
  std::int64_t saved_games = games;  // where the last saved checkpoint stands
  std::int64_t window_games = 0, window_plies = 0;
  const auto learning_seconds = [&] { return seconds_since(start) - eval_seconds; };
  ValueTrainProgress tick;
  tick.target = std::max(options.games, games);
  const auto send = [&](bool checkpoint, std::string evaluation) {
    tick.games = games;
    tick.run_games = games - report.games_before;
    tick.seconds = learning_seconds();
    tick.checkpoint = checkpoint;
    tick.evaluation = std::move(evaluation);
    tick.epsilon = epsilon_at(LearnerParams{.epsilon = options.learner.epsilon,
                                            .epsilon_min = options.learner.epsilon_min},
                              games, options.games);
    if (progress) progress(tick);
  };
  send(false, "");

  const auto save = [&](const char* status) -> Result<sql::Unit> {
    metrics.push_back({{"games", games},
                       {"seconds", learning_seconds()},
                       {"mean_plies", window_games ? double(window_plies) / window_games : 0.0}});
    tick.mean_plies = window_games ? double(window_plies) / window_games : 0.0;
    window_games = window_plies = 0;
    progress_row.run_episodes = games - report.games_before;
    progress_row.metrics = metrics.dump();
    progress_row.status = status;
    ValueCheckpoint checkpoint;
    checkpoint.games = games;
    checkpoint.seconds = report.total_seconds + learning_seconds();
    checkpoint.weights = net->serialize();
    auto saved = save_value_checkpoint(store, progress_row, checkpoint,
                                       static_cast<std::int64_t>(net->num_weights()));
    if (!saved) return make_error(checkpoint_not_saved(games, saved_games, "games", saved.error()));
    saved_games = games;
    return saved;
  };
  const auto measure = [&]() -> Result<sql::Unit> {
    if (options.eval_pairs == 0) return sql::Unit{};
    const auto eval_start = Clock::now();
    auto evaluation = evaluate_checkpoint(game, options.db_path,
                                          options.model + "@" + std::to_string(games), options);
    eval_seconds += seconds_since(eval_start);
    if (!evaluation) return make_error(evaluation.error());
    if (auto set = set_checkpoint_evaluation(store, model.id, games, *evaluation); !set) return set;
    send(true, *evaluation);
    return sql::Unit{};
  };

  const std::int64_t round_size = DynValueTrainer::kRoundGamesPerThread * options.threads;
  bool interrupted = false;
  if (games == 0 && options.games > 0) {  // the empty network is the curve's first point
    if (auto saved = save("running"); !saved) return make_error(saved.error());
    if (auto measured = measure(); !measured) return make_error(measured.error());
  }
  while (games < options.games) {
    if (options.stop && options.stop->load()) {
      interrupted = true;
      break;
    }
    const std::int64_t to_round = round_size - games % round_size;
    const std::int64_t to_checkpoint = options.checkpoint_every - games % options.checkpoint_every;
    const std::int64_t count = std::min({to_round, to_checkpoint, options.games - games});
    const ValueRoundStats stats = trainer.run_round(*net, games, count);
    games += stats.games;
    window_games += stats.games;
    window_plies += stats.plies;
    send(false, "");
    if (games % options.checkpoint_every == 0 || games == options.games) {
      const bool last = games == options.games;
      if (auto saved = save(last ? "finished" : "running"); !saved)
        return make_error(saved.error());
      send(true, "");
      if (auto measured = measure(); !measured) return make_error(measured.error());
    }
  }
  if (interrupted) {
    if (auto saved = save("interrupted"); !saved) return make_error(saved.error());
    send(true, "");
  }
  report.interrupted = interrupted;
  report.games = games;
  report.weights = static_cast<std::int64_t>(net->num_weights());
  report.seconds = learning_seconds();
  report.total_seconds += report.seconds;
  report.eval_seconds = eval_seconds;
  return report;
}

}  // namespace tabula

namespace tabula {

namespace {

// What an install of `shipped` still has to write in `store`: nullopt when the
// model there was made otherwise (nothing to write), else the checkpoints it
// lacks, oldest first (all of them when the model is not there).
Result<std::optional<std::vector<ShippedCheckpoint>>> missing_checkpoints(
    Store& store, const ShippedValueModel& shipped, ModelInfo* model) {
  auto found = store.find_model(shipped.name);
  if (!found) return make_error(found.error());
  if (!*found) return std::optional(shipped.checkpoints);
  if ((*found)->hyperparams != shipped.hyperparams)
    return std::optional<std::vector<ShippedCheckpoint>>();
  if (model) *model = **found;
  auto kept = list_value_checkpoints(store, (*found)->id);
  if (!kept) return make_error(kept.error());
  std::vector<ShippedCheckpoint> missing;
  for (const ShippedCheckpoint& checkpoint : shipped.checkpoints) {
    if (std::none_of(kept->begin(), kept->end(),
                     [&](const ValueCheckpoint& k) { return k.games == checkpoint.games; })) {
      missing.push_back(checkpoint);
    }
  }
  return std::optional(std::move(missing));
}

}  // namespace

Result<bool> install_value_model(const DynGame& game, const std::string& db_path,
                                 const ShippedValueModel& shipped) {
  if (shipped.checkpoints.empty()) return make_error(shipped.name + ": no checkpoint to install");
  // Most calls find the model whole: that is read without write access (a bot
  // may be given a read-only database).
  if (std::error_code error; std::filesystem::exists(db_path, error)) {
    auto reader = Store::open(db_path, Access::kRead);
    if (!reader) return make_error(reader.error());
    auto missing = missing_checkpoints(**reader, shipped, nullptr);
    if (!missing) return make_error(missing.error());
    if (!*missing || (*missing)->empty()) return false;
  }
  auto store = Store::open(db_path, Access::kWrite);
  if (!store) return make_error(store.error());
  ModelInfo model;
  auto missing = missing_checkpoints(**store, shipped, &model);
  if (!missing) return make_error(missing.error());
  if (!*missing || (*missing)->empty()) return false;
  if (model.id == 0) {
    auto created = (*store)->create_model(shipped.name, std::string(game.name()),
                                          game_params_json(game.params()), shipped.hyperparams);
    if (!created) return make_error(created.error());
    model = *created;
  }
  Checkpoint progress;
  progress.model_id = model.id;
  progress.hyperparams = shipped.hyperparams;
  const auto save = [&](const ShippedCheckpoint& shipped_checkpoint) -> Result<sql::Unit> {
    const std::string& path = shipped_checkpoint.weights_path;
    std::ifstream in(path, std::ios::binary);
    if (!in) return make_error(path + ": cannot read the model's weights");
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto net = NTupleNetwork::deserialize(bytes);
    if (!net) return make_error(path + ": " + net.error());
    ValueCheckpoint checkpoint;
    checkpoint.games = shipped_checkpoint.games;
    checkpoint.seconds = shipped_checkpoint.seconds;
    checkpoint.evaluation = shipped_checkpoint.evaluation;
    checkpoint.weights = std::move(bytes);
    return save_value_checkpoint(**store, progress, checkpoint,
                                 static_cast<std::int64_t>(net->num_weights()));
  };
  for (const ShippedCheckpoint& checkpoint : **missing) {
    if (auto saved = save(checkpoint); !saved) return make_error(saved.error());
  }
  if (!shipped.run_metrics.empty()) {
    // The run that made the checkpoints, so the model's history (its runs'
    // metrics: the training page's game lengths) comes with it: the newest
    // checkpoint saved again, now with the run.
    auto run = (*store)->begin_run(model.id, 0, shipped.seed, shipped.threads, "self");
    if (!run) return make_error(run.error());
    progress.run_id = *run;
    progress.run_episodes = shipped.checkpoints.back().games;
    progress.metrics = shipped.run_metrics;
    progress.status = "finished";
    if (auto saved = save(shipped.checkpoints.back()); !saved) return make_error(saved.error());
  }
  if (!shipped.book_path.empty()) {
    std::ifstream in(shipped.book_path, std::ios::binary);
    if (!in) return make_error(shipped.book_path + ": cannot read the model's opening book");
    const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    auto book = OpeningBook::deserialize(bytes);
    if (!book) return make_error(shipped.book_path + ": " + book.error());
    if (auto saved = save_value_book(**store, model.id, shipped.checkpoints.back().games, bytes,
                                     static_cast<std::int64_t>(book->size()));
        !saved) {
      return make_error(saved.error());
    }
  }
  return true;
}

Result<bool> install_value_model(const DynGame& game, const std::string& db_path,
                                 const std::string& name, const std::string& weights_path,
                                 const std::string& hyperparams, std::int64_t games, double seconds,
                                 const std::string& book_path) {
  ShippedValueModel model;
  model.name = name;
  model.hyperparams = hyperparams;
  model.checkpoints.push_back({games, seconds, weights_path, "{}"});
  model.book_path = book_path;
  return install_value_model(game, db_path, model);
}

}  // namespace tabula
