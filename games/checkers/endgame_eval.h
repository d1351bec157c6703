// A learned checkers model against the endgame database: `tabula eval --game
// checkers --model M --vs endgame-db`, for models trained from endgame starts
// (`--param start=endgame:2K1K`, checkers.h). Over every non-terminal position
// of the model's signatures, either side to move:
//   value_kept    the greedy move keeps the database's value (a win stays a
//                 win, a draw a draw; from a lost position every move does);
//   sign_agrees   the learned value max_a Q(s, a) has the value's sign: > 0 for
//                 a win, < 0 for a loss, 0 for a draw (|v| <= kDrawTolerance);
//   fastest_wins  of the won positions, those where the greedy line (the model
//                 moving for both sides) wins in exactly the database's plies:
//                 the winner's fastest win against the loser's slowest loss.
// The checkers version of the grid world's comparison of Q with Q*.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/dyn_game.h"
#include "engine/model.h"
#include "engine/result.h"
#include "games/checkers/endgame_db.h"

namespace tabula::checkers {

struct EndgameEvaluation {
  // A draw's learned value is 0 up to this; the smallest win value a model can
  // learn is gamma^(plies - 1), 0.9^108 ~ 1e-5 for the longest 4-piece win.
  static constexpr double kDrawTolerance = 1e-9;
  std::int64_t positions = 0, value_kept = 0, sign_agrees = 0;
  std::int64_t won = 0, fastest_wins = 0;
};

// Measures `model` (loaded for `game`) on the positions of `signatures`.
EndgameEvaluation evaluate_against_endgame_db(const DynGame& game, const LearnedModel& model,
                                              const EndgameDb& db,
                                              const std::vector<Signature>& signatures);

// {"positions":N,"value_kept":F,"sign_agrees":F,"fastest_wins":F} (fractions;
// fastest_wins null without a won position).
nlohmann::ordered_json to_json(const EndgameEvaluation& evaluation);

// `tabula eval --vs endgame-db`: loads `model` from `models` for `game` (made
// with the model's parameters), takes its signatures from its `start`
// parameter, and the database from `endgame_dir` when it holds enough pieces,
// else builds the few it needs in memory (seconds up to 4 pieces).
Result<std::string> eval_vs_endgame_db(const DynGame& game, const ModelSource& models,
                                       const std::string& model, const std::string& endgame_dir,
                                       bool json);

}  // namespace tabula::checkers
