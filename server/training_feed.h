// The trainings as they run, pushed to the clients that subscribe to them
// (`{"type":"subscribe","training":true}`, docs/protocol.md "Training"): the
// training page's live view. While anyone subscribes, one thread reads the
// trainers' live rows (store/training_live.h) and the models' checkpoints
// twice a second and, when what it read differs from what it sent, sends the
// one new message to every subscriber (encoded once, however many they are).
// Nobody subscribed: nothing is read. The trainers may be other processes on
// other machines; the database is where they meet.
#pragma once

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "server/lobby.h"
#include "server/protocol.h"
#include "store/models.h"

namespace tabula::server {

struct TrainingFeedOptions {
  std::chrono::milliseconds poll{500};
  // A running training whose trainer has not reported for this long is
  // stalled (its process was killed, or lost its database).
  std::chrono::milliseconds stalled{10'000};
  // A training stays on the page this long after its last report.
  std::chrono::milliseconds keep{300'000};
};

// The pure part, tested alone: a run's state by its row and its age, and the
// curve points of its model's checkpoints.
protocol::TrainingState training_state(RunStatus status, std::int64_t age_ms,
                                       std::int64_t stalled_ms);
// A value model's checkpoints: the evaluated ones, each with its scores.
std::vector<protocol::TrainingCurvePoint> value_curve(
    const std::vector<ValueCheckpoint>& checkpoints);
// A Q-table's runs: a point per checkpoint of every run (their metrics).
std::vector<protocol::TrainingCurvePoint> table_curve(const std::vector<store::TrainingRun>& runs);

class TrainingFeed {
 public:
  // `models` null: a server without a database, which has no trainings.
  explicit TrainingFeed(std::shared_ptr<const store::ModelLibrary> models,
                        TrainingFeedOptions options = {});
  ~TrainingFeed();
  TrainingFeed(const TrainingFeed&) = delete;
  TrainingFeed& operator=(const TrainingFeed&) = delete;

  // Subscribes (`on`) or unsubscribes `client`. A subscriber's first message
  // is the trainings now, with `id`, from the feed's thread; an unsubscribe is
  // answered ok at once.
  void subscribe(const std::shared_ptr<Client>& client, bool on, const protocol::RequestId& id);
  // Ends the thread; later subscribers get nothing.
  void stop();

 private:
  struct Welcome {
    std::weak_ptr<Client> client;
    protocol::RequestId id;
  };
  void run();
  // The trainings now, or an error to log.
  Result<std::vector<protocol::TrainingView>> read();

  std::shared_ptr<const store::ModelLibrary> models_;
  TrainingFeedOptions options_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::vector<std::weak_ptr<Client>> subscribers_;
  std::vector<Welcome> welcomes_;  // subscribed, first message not sent yet
  // The feed thread's own: what it sent last, whether models are value
  // models, and each run's curve, read again only when it may have changed:
  // a value model's evaluations, a Q-table's version, or the run's status
  // (reading a SQLite file's checkpoints walks past their weights: about
  // 20 ms for a dozen checkers checkpoints).
  struct Curve {
    std::int64_t weights_version = -1, evaluations = -1;
    RunStatus status = RunStatus::kRunning;
    std::vector<protocol::TrainingCurvePoint> points;
  };
  std::optional<std::string> sent_;
  std::unordered_map<std::int64_t, bool> value_model_;  // by model id
  std::unordered_map<std::int64_t, Curve> curves_;      // by run id
  std::thread thread_;
};

}  // namespace tabula::server
