#include "server/training_feed.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "server/log.h"

namespace tabula::server {

using protocol::TrainingCurvePoint;
using protocol::TrainingState;
using protocol::TrainingView;

TrainingState training_state(RunStatus status, std::int64_t age_ms, std::int64_t stalled_ms) {
  switch (status) {
    case RunStatus::kFinished:
      return TrainingState::kFinished;
    case RunStatus::kInterrupted:
      return TrainingState::kInterrupted;
    case RunStatus::kRunning:
      break;
  }
  return age_ms > stalled_ms ? TrainingState::kStalled : TrainingState::kRunning;
}

std::vector<TrainingCurvePoint> value_curve(const std::vector<ValueCheckpoint>& checkpoints) {
  std::vector<TrainingCurvePoint> curve;
  for (const ValueCheckpoint& checkpoint : checkpoints) {
    // {"depth":D,"pairs":P,"vs":{"random":{"score":0.9,...},...}}; "{}" until measured.
    const auto evaluation = nlohmann::json::parse(checkpoint.evaluation, nullptr, false);
    if (!evaluation.is_object() || !evaluation.contains("vs") || !evaluation["vs"].is_object()) {
      continue;
    }
    TrainingCurvePoint point;
    point.games = checkpoint.games;
    for (const auto& [opponent, result] : evaluation["vs"].items()) {
      if (result.is_object() && result.contains("score") && result["score"].is_number()) {
        point.scores.emplace_back(opponent, result["score"].get<double>());
      }
    }
    if (!point.scores.empty()) curve.push_back(std::move(point));
  }
  return curve;
}

std::vector<TrainingCurvePoint> table_curve(const std::vector<store::TrainingRun>& runs) {
  std::vector<TrainingCurvePoint> curve;
  for (const store::TrainingRun& run : runs) {
    const auto metrics = nlohmann::json::parse(run.metrics, nullptr, false);
    if (!metrics.is_array()) continue;
    for (const auto& m : metrics) {
      if (!m.is_object() || !m.contains("episodes") || !m["episodes"].is_number_integer()) continue;
      TrainingCurvePoint point;
      point.games = m["episodes"].get<std::int64_t>();
      if (m.contains("mean_outcome") && m["mean_outcome"].is_number()) {
        point.mean_outcome = m["mean_outcome"].get<double>();
      }
      if (m.contains("epsilon") && m["epsilon"].is_number())
        point.epsilon = m["epsilon"].get<double>();
      curve.push_back(std::move(point));
    }
  }
  return curve;
}

TrainingFeed::TrainingFeed(std::shared_ptr<const store::ModelLibrary> models,
                           TrainingFeedOptions options)
    : models_(std::move(models)), options_(options), thread_([this] { run(); }) {}

TrainingFeed::~TrainingFeed() {
  stop();
}

void TrainingFeed::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void TrainingFeed::subscribe(const std::shared_ptr<Client>& client, bool on,
                             const protocol::RequestId& id) {
  {
    std::lock_guard lock(mutex_);
    const auto gone_or_this = [&](const std::weak_ptr<Client>& weak) {
      auto subscriber = weak.lock();
      return !subscriber || subscriber == client;
    };
    std::erase_if(subscribers_, gone_or_this);
    std::erase_if(welcomes_, [&](const Welcome& w) { return gone_or_this(w.client); });
    if (on) welcomes_.push_back({client, id});
  }
  if (on) {
    wake_.notify_all();
  } else {
    client->send(frame(protocol::ok(id)));
  }
}

Result<std::vector<TrainingView>> TrainingFeed::read() {
  std::vector<TrainingView> views;
  if (!models_) return views;
  auto live = models_->live_trainings(options_.keep.count());
  if (!live) return live.failure();
  for (const store::LiveTraining& run : *live) {
    auto kind = value_model_.find(run.model_id);
    if (kind == value_model_.end()) {
      auto model = models_->find_model(run.model);
      if (!model) return model.failure();
      if (!*model) continue;  // deleted since
      kind = value_model_.emplace(run.model_id, is_value_model(**model)).first;
    }
    TrainingView view;
    view.model = run.model;
    view.game = run.game;
    view.value_model = kind->second;
    view.distributed = run.report.role == store::TrainingRole::kLearner;
    view.state = training_state(run.status, run.age_ms, options_.stalled.count());
    view.games = run.report.games;
    view.target = run.report.target;
    // A stalled trainer plays nothing; its last rate would be a claim.
    view.games_per_second =
        view.state == TrainingState::kRunning ? run.report.games_per_second : 0.0;
    view.weights_version = run.report.weights_version;
    view.workers = run.report.workers;
    view.started_at = run.started_at;
    // A value model's curve gains a point when a checkpoint's matches end; a
    // Q-table's with every checkpoint (its metrics).
    Curve& curve = curves_[run.report.run_id];
    if ((view.value_model ? curve.evaluations != run.report.evaluations
                          : curve.weights_version != run.report.weights_version) ||
        curve.status != run.status) {
      if (view.value_model) {
        auto checkpoints = models_->list_value_checkpoints(run.model_id);
        if (!checkpoints) return checkpoints.failure();
        curve.points = value_curve(*checkpoints);
      } else {
        auto runs = models_->list_runs(run.model_id);
        if (!runs) return runs.failure();
        curve.points = table_curve(*runs);
      }
      curve.weights_version = run.report.weights_version;
      curve.evaluations = run.report.evaluations;
      curve.status = run.status;
    }
    view.curve = curve.points;
    views.push_back(std::move(view));
  }
  // The curves of runs gone from the list are not kept.
  std::erase_if(curves_, [&](const auto& entry) {
    return std::none_of(live->begin(), live->end(), [&](const store::LiveTraining& run) {
      return run.report.run_id == entry.first;
    });
  });
  return views;
}

void TrainingFeed::run() {
  std::unique_lock lock(mutex_);
  bool failing = false;  // said once in the log until it reads again
  for (;;) {
    wake_.wait(lock, [&] { return stopping_ || !subscribers_.empty() || !welcomes_.empty(); });
    if (stopping_) return;
    lock.unlock();
    auto runs = read();
    std::string text = runs ? protocol::training(*runs, "") : std::string();
    if (!runs && !failing) log_line("training feed: " + runs.error());
    failing = !runs;
    lock.lock();
    if (runs && text != sent_) {
      const auto pushed = frame(text);
      std::erase_if(subscribers_, [&](const std::weak_ptr<Client>& weak) {
        auto subscriber = weak.lock();
        if (subscriber) subscriber->send(pushed);
        return !subscriber;
      });
      sent_ = std::move(text);
    }
    for (Welcome& welcome : welcomes_) {
      auto client = welcome.client.lock();
      if (!client) continue;
      client->send(frame(runs ? protocol::training(*runs, welcome.id)
                              : protocol::error(protocol::ErrorCode::kUnavailable,
                                                "the trainings could not be read: " + runs.error(),
                                                welcome.id)));
      subscribers_.push_back(std::move(welcome.client));
    }
    welcomes_.clear();
    wake_.wait_for(lock, options_.poll, [&] { return stopping_ || !welcomes_.empty(); });
  }
}

}  // namespace tabula::server
