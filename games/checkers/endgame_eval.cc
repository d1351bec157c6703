#include "games/checkers/endgame_eval.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "games/checkers/checkers.h"
#include "games/checkers/notation.h"

namespace tabula::checkers {
namespace {

double fraction(std::int64_t part, std::int64_t whole) {
  return whole > 0 ? static_cast<double>(part) / static_cast<double>(whole) : 0.0;
}

}  // namespace

EndgameEvaluation evaluate_against_endgame_db(const DynGame& game, const LearnedModel& model,
                                              const EndgameDb& db,
                                              const std::vector<Signature>& signatures) {
  const Checkers rules{Rules{false, false}};  // decodes move codes
  const SignaturePositions positions(signatures);
  EndgameEvaluation e;
  // The greedy move of the model in `board`, as a native move.
  const auto greedy = [&](const Board& board, double* value) {
    auto state = game.parse_state(board_to_fen(board));
    assert(state.ok());
    if (value) {
      const auto values = model.move_values(**state);
      *value = values.empty() ? 0.0 : values.front().q;
      for (const MoveValue& v : values) *value = std::max(*value, v.q);
    }
    State s;
    s.board = board;
    return rules.native_move(s, model.greedy_move(**state));
  };
  for (std::uint64_t i = 0; i < positions.size(); ++i) {
    const Board board = positions.board(i);
    if (!has_moves(board)) continue;
    const EndgameValue v = *db.probe(board);
    ++e.positions;
    double learned = 0.0;
    const NativeMove move = greedy(board, &learned);
    const EndgameValue after = db.after_move(board, move);
    e.value_kept += after.outcome == v.outcome;
    const bool draw = std::abs(learned) <= EndgameEvaluation::kDrawTolerance;
    e.sign_agrees += v.outcome == EndgameOutcome::kWin    ? learned > 0 && !draw
                     : v.outcome == EndgameOutcome::kLoss ? learned < 0 && !draw
                                                          : draw;
    if (v.outcome != EndgameOutcome::kWin) continue;
    ++e.won;
    // The greedy line keeps the exact distance at every ply, or it is longer.
    bool fastest = after == v;
    for (Board b = make_move(board, move); fastest && has_moves(b);) {
      const NativeMove next = greedy(b, nullptr);
      fastest = db.after_move(b, next) == *db.probe(b);
      b = make_move(b, next);
    }
    e.fastest_wins += fastest;
  }
  return e;
}

nlohmann::ordered_json to_json(const EndgameEvaluation& e) {
  return {{"positions", e.positions},
          {"value_kept", fraction(e.value_kept, e.positions)},
          {"sign_agrees", fraction(e.sign_agrees, e.positions)},
          {"fastest_wins",
           e.won > 0 ? nlohmann::ordered_json(fraction(e.fastest_wins, e.won)) : nullptr}};
}

Result<std::string> eval_vs_endgame_db(const DynGame& game, const ModelSource& models,
                                       const std::string& model, const std::string& endgame_dir,
                                       bool json) {
  if (game.name() != Checkers::kName) {
    return make_error("--vs endgame-db measures checkers models, not " + std::string(game.name()));
  }
  const auto start = game.params().find("start");
  auto signatures = start == game.params().end() || start->second.rfind("endgame:", 0) != 0
                        ? Result<std::vector<Signature>>(
                              make_error("model '" + model +
                                         "' was not trained from endgame starts (--param "
                                         "start=endgame:2K1K); --vs endgame-db needs one that was"))
                        : parse_signatures(std::string_view(start->second).substr(8));
  if (!signatures) return make_error(signatures.error());
  int pieces = 0;
  for (const Signature& s : *signatures) pieces = std::max(pieces, s.pieces());
  auto loaded = load_model(models, model, game);
  if (!loaded) return make_error(loaded.error());
  std::shared_ptr<const EndgameDb> db;
  if (!endgame_dir.empty()) {
    auto opened = EndgameDb::open_in(endgame_dir);
    if (!opened) return make_error(opened.error());
    if (*opened && (*opened)->max_pieces() >= pieces) db = *opened;
  }
  if (!db) {
    EndgameBuildOptions options;
    options.max_pieces = pieces;
    options.threads = 2;
    auto solved = build_endgame(options);
    if (!solved) return make_error(solved.error());
    db = EndgameDb::from_solved(*solved, pieces);
  }
  const EndgameEvaluation e = evaluate_against_endgame_db(game, **loaded, *db, *signatures);
  if (json) return to_json(e).dump() + "\n";
  std::ostringstream out;
  out << "model '" << model << "' against the endgame database"
      << (db->path().empty() ? " (built in memory)" : " " + db->path()) << ", " << e.positions
      << " positions of " << start->second.substr(8) << ":\n"
      << "  value kept by the greedy move: " << e.value_kept << " ("
      << 100 * fraction(e.value_kept, e.positions) << "%)\n"
      << "  learned value of the right sign: " << e.sign_agrees << " ("
      << 100 * fraction(e.sign_agrees, e.positions) << "%)\n"
      << "  won positions won in the fewest plies by the greedy line: " << e.fastest_wins << " of "
      << e.won << " (" << 100 * fraction(e.fastest_wins, e.won) << "%)\n";
  return out.str();
}

}  // namespace tabula::checkers
