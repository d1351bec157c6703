// The training message of protocol v1 (docs/protocol.md, "Training"): the
// trainings running now, as the training page shows them. The same writer as
// every other message (server/json_writer.h).
#include "engine/unix_time.h"
#include "server/json_writer.h"
#include "server/protocol.h"

namespace tabula::server::protocol {

std::string_view training_state_name(TrainingState state) {
  switch (state) {
    case TrainingState::kStalled:
      return "stalled";
    case TrainingState::kFinished:
      return "finished";
    case TrainingState::kInterrupted:
      return "interrupted";
    case TrainingState::kRunning:
      break;
  }
  return "running";
}

std::string training(const std::vector<TrainingView>& runs, const RequestId& id) {
  Writer out = message("training");
  out.key("runs").begin_array();
  for (const TrainingView& run : runs) {
    out.begin_object();
    out.key("model").value(run.model);
    out.key("game").value(run.game);
    out.key("learner").value(run.value_model ? "ntuple" : "table");
    out.key("mode").value(run.distributed ? "distributed" : "single");
    out.key("status").value(training_state_name(run.state));
    out.key("games").value(run.games);
    out.key("target").value(run.target);
    out.key("games_per_second").value(run.games_per_second);
    out.key("weights_version").value(run.weights_version);
    out.key("workers").value(run.workers);
    out.key("started_at").value(iso_utc(run.started_at));
    out.key("curve").begin_array();
    for (const TrainingCurvePoint& point : run.curve) {
      out.begin_object();
      out.key("games").value(point.games);
      if (!point.scores.empty()) {
        out.key("vs").begin_object();
        for (const auto& [opponent, score] : point.scores) out.key(opponent).value(score);
        out.end_object();
      }
      if (point.mean_outcome) out.key("mean_outcome").value(*point.mean_outcome);
      if (point.epsilon) out.key("epsilon").value(*point.epsilon);
      out.end_object();
    }
    out.end_array();
    out.end_object();
  }
  out.end_array();
  return end_message(out, id);
}

}  // namespace tabula::server::protocol
