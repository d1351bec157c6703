#include "store/games.h"

#include "engine/unix_time.h"

namespace tabula::store {

Result<std::vector<StoredGame>> GameRepository::load_unfinished() {
  return load_where("g.status = 'ongoing'", "");
}

Result<std::optional<StoredGame>> GameRepository::load_game(std::string_view game_id) {
  auto games = load_where("g.id = ?", game_id);
  if (!games) return games.failure();
  if (games->empty()) return std::optional<StoredGame>();
  return std::optional(std::move(games->front()));
}

Result<std::vector<StoredGame>> GameRepository::load_where(std::string_view condition,
                                                           std::string_view parameter) {
  auto games = db_.prepare(
      "SELECT g.id, g.game, g.model, g.seat0, g.seat1, g.start, g.clock_move_ms, "
      "g.clock_base_ms, g.clock_increment_ms, t.id, t.name, s.round, s.pairing, s.game_index, "
      "g.created_at, g.owner, g.status, g.winner, g.reason "
      "FROM games g LEFT JOIN tournaments t ON t.id = g.tournament AND g.tournament != 0 "
      "LEFT JOIN tournament_games s ON s.tournament = t.id AND s.game = g.id "
      "WHERE " +
      std::string(condition) + " ORDER BY g.created_at, g.id");
  if (!games) return games.failure();
  if (!parameter.empty()) (*games)->bind_text(1, parameter);
  std::vector<StoredGame> result;
  auto read = for_each_row(**games, [&](const Statement& r) {
    StoredGame game;
    game.id = r.column_text(0);
    game.game = r.column_text(1);
    game.model = r.column_text(2);
    game.seats = {std::string(r.column_text(3)), std::string(r.column_text(4))};
    game.start = r.column_text(5);
    game.clock = {r.column_int(6), r.column_int(7), r.column_int(8)};
    if (r.column_int(9) != 0) {
      game.slot =
          TournamentSlot{r.column_int(9), static_cast<int>(r.column_int(11)),
                         static_cast<int>(r.column_int(12)), static_cast<int>(r.column_int(13))};
      game.tournament_name = r.column_text(10);
    }
    game.created_at = r.column_int(14);
    game.owner = r.column_text(15);
    game.status = parse_game_status(r.column_text(16)).value_or(GameStatus::kAborted);
    game.winner = static_cast<int>(r.column_int(17));
    game.reason = r.column_text(18);
    result.push_back(std::move(game));
  });
  if (!read) return read.failure();
  for (StoredGame& game : result) {
    auto moves = load_moves(game.id);
    if (!moves) return moves.failure();
    for (const StoredMove& move : *moves) {
      if (move.ply != static_cast<int>(game.moves.size())) {
        return make_error("database '" + db_.where() + "': game " + game.id +
                          " has a gap in its move list at ply " +
                          std::to_string(game.moves.size()));
      }
      game.moves.push_back(move.move);
      game.move_ms.push_back(move.ms.value_or(0));
    }
  }
  return result;
}

Result<std::vector<StoredMove>> GameRepository::load_moves(std::string_view game_id) {
  auto statement =
      db_.cached("SELECT ply, move, ms, bot_ms FROM game_moves WHERE game_id = ? ORDER BY ply");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind_text(1, game_id);
  return read_rows(s, [&](const Statement& r) {
    return StoredMove{std::string(game_id), static_cast<int>(r.column_int(0)),
                      std::string(r.column_text(1)), r.column_optional_int(2),
                      r.column_optional_int(3)};
  });
}

Result<std::string> GameRepository::max_game_id() {
  auto statement = db_.prepare("SELECT MAX(id) FROM games");
  if (!statement) return statement.failure();
  auto row = (*statement)->step();
  if (!row) return row.failure();
  return std::string(*row ? (*statement)->column_text(0) : "");
}

Result<Unit> GameRepository::insert_game(const StoredGame& game) {
  auto inserted = db_.cached(
      "INSERT INTO games(id, game, model, seat0, seat1, status, winner, reason, created_at, "
      "tournament, round, start, clock_move_ms, clock_base_ms, clock_increment_ms, owner) "
      "VALUES(?,?,?,?,?,?,-1,'',?,?,?,?,?,?,?,?) ON CONFLICT (id) DO NOTHING");
  if (!inserted) return inserted.failure();
  Statement& s = **inserted;
  s.bind_text(1, game.id);
  s.bind_text(2, game.game);
  s.bind_text(3, game.model);
  s.bind_text(4, game.seats[0]);
  s.bind_text(5, game.seats[1]);
  s.bind_text(6, name_of(game.status));
  s.bind(7, game.created_at > 0 ? game.created_at : unix_seconds());
  s.bind(8, game.slot ? game.slot->tournament : std::int64_t{0});
  s.bind(9, game.slot ? game.slot->round : 0);
  s.bind_text(10, game.start);
  s.bind(11, game.clock.move_ms);
  s.bind(12, game.clock.base_ms);
  s.bind(13, game.clock.increment_ms);
  s.bind_text(14, game.owner);
  if (auto ran = s.run(); !ran) return ran;
  if (game.slot) {
    auto marked = db_.cached(
        "UPDATE tournament_games SET game = ?, status = 'ongoing' WHERE tournament = ? AND "
        "round = ? AND pairing = ? AND game_index = ?");
    if (!marked) return marked.failure();
    Statement& m = **marked;
    m.bind_text(1, game.id);
    m.bind(2, game.slot->tournament);
    m.bind(3, game.slot->round);
    m.bind(4, game.slot->pairing);
    m.bind(5, game.slot->index);
    if (auto ran = m.run(); !ran) return ran;
  }
  if (game.moves.empty()) return Unit{};
  std::vector<StoredMove> moves;
  for (std::size_t ply = 0; ply < game.moves.size(); ++ply) {
    moves.push_back({game.id, static_cast<int>(ply), game.moves[ply], std::nullopt, std::nullopt});
  }
  return add_moves(moves);
}

Result<Unit> GameRepository::set_seat(std::string_view game_id, int seat, std::string_view player) {
  auto statement = db_.cached(seat == 0 ? "UPDATE games SET seat0 = ? WHERE id = ?"
                                        : "UPDATE games SET seat1 = ? WHERE id = ?");
  if (!statement) return statement.failure();
  (*statement)->bind_text(1, player);
  (*statement)->bind_text(2, game_id);
  return (*statement)->run();
}

Result<Unit> GameRepository::finish_game(std::string_view game_id, GameStatus status, int winner,
                                         std::string_view reason,
                                         const std::optional<TournamentSlot>& slot,
                                         std::int64_t finished_at) {
  auto finished = db_.cached(
      "UPDATE games SET status = ?, winner = ?, reason = ?, finished_at = ? WHERE id = ?");
  if (!finished) return finished.failure();
  Statement& s = **finished;
  s.bind_text(1, name_of(status));
  s.bind(2, winner);
  s.bind_text(3, reason);
  s.bind(4, finished_at > 0 ? finished_at : unix_seconds());
  s.bind_text(5, game_id);
  if (auto ran = s.run(); !ran || !slot) return ran;
  auto marked = db_.cached(
      "UPDATE tournament_games SET status = ?, winner = ?, reason = ? WHERE tournament = ? AND "
      "round = ? AND pairing = ? AND game_index = ?");
  if (!marked) return marked.failure();
  Statement& m = **marked;
  m.bind_text(1, name_of(slot_status_of(status)));
  m.bind(2, winner);
  m.bind_text(3, reason);
  m.bind(4, slot->tournament);
  m.bind(5, slot->round);
  m.bind(6, slot->pairing);
  m.bind(7, slot->index);
  return m.run();
}

Result<Unit> GameRepository::add_moves(std::span<const StoredMove> moves) {
  static const BulkSpec kMoves{"game_moves",
                               {{"game_id", ColumnKind::kText},
                                {"ply", ColumnKind::kInt},
                                {"move", ColumnKind::kText},
                                {"ms", ColumnKind::kInt},
                                {"bot_ms", ColumnKind::kInt}},
                               2,
                               BulkSpec::OnConflict::kIgnore};
  if (moves.empty()) return Unit{};
  auto bulk = db_.bulk(kMoves);
  if (!bulk) return bulk.failure();
  BulkWriter& rows = **bulk;
  for (const StoredMove& move : moves) {
    rows.add_text(move.game_id);
    rows.add(move.ply);
    rows.add_text(move.move);
    rows.add(move.ms);
    rows.add(move.bot_ms);
    if (auto ended = rows.end_row(); !ended) return ended;
  }
  return rows.finish();
}

}  // namespace tabula::store
