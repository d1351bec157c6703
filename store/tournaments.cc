#include "store/tournaments.h"

#include <algorithm>
#include <array>
#include <map>

namespace tabula::store {

Result<Unit> TournamentRepository::insert(const TournamentRecord& t) {
  auto inserted = db_.cached(
      "INSERT INTO tournaments(id, name, game, format, config, status, created_at) "
      "VALUES(?,?,?,?,?,?,?) ON CONFLICT (id) DO NOTHING");
  if (!inserted) return inserted.failure();
  Statement& s = **inserted;
  s.bind(1, t.id);
  s.bind_text(2, t.name);
  s.bind_text(3, t.game);
  s.bind_text(4, name_of(t.format));
  s.bind_text(5, t.config);
  s.bind_text(6, name_of(t.status));
  s.bind(7, t.created_at);
  if (auto ran = s.run(); !ran) return ran;
  for (std::size_t i = 0; i < t.entrants.size(); ++i) {
    auto added = db_.cached(
        "INSERT INTO tournament_entrants(tournament, entrant, player, name) VALUES(?,?,?,?) "
        "ON CONFLICT DO NOTHING");
    if (!added) return added.failure();
    Statement& e = **added;
    e.bind(1, t.id);
    e.bind(2, static_cast<std::int64_t>(i));
    e.bind_text(3, t.entrants[i].player);
    e.bind_text(4, t.entrants[i].name);
    if (auto ran = e.run(); !ran) return ran;
  }
  return Unit{};
}

Result<Unit> TournamentRepository::set_status(std::int64_t id, TournamentStatus status,
                                              std::int64_t started_at, std::int64_t finished_at) {
  auto statement =
      db_.cached("UPDATE tournaments SET status = ?, started_at = ?, finished_at = ? WHERE id = ?");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind_text(1, name_of(status));
  started_at ? s.bind(2, started_at) : s.bind_null(2);
  finished_at ? s.bind(3, finished_at) : s.bind_null(3);
  s.bind(4, id);
  return s.run();
}

Result<bool> TournamentRepository::finish(std::int64_t id, std::int64_t finished_at) {
  auto statement = db_.cached(
      "UPDATE tournaments SET status = 'finished', finished_at = ? WHERE id = ? AND "
      "status != 'finished' RETURNING id");
  if (!statement) return statement.failure();
  Statement& s = **statement;
  s.bind(1, finished_at);
  s.bind(2, id);
  auto row = s.step();
  if (!row) return row.failure();
  const bool changed = *row;
  s.reset();
  return changed;
}

Result<Unit> TournamentRepository::insert_slots(std::int64_t tournament,
                                                std::span<const SlotRecord> slots) {
  for (const SlotRecord& slot : slots) {
    auto added = db_.cached(
        "INSERT INTO tournament_games(tournament, round, pairing, game_index, first, second, "
        "opening, status) VALUES(?,?,?,?,?,?,?,?) ON CONFLICT DO NOTHING");
    if (!added) return added.failure();
    Statement& s = **added;
    s.bind(1, tournament);
    s.bind(2, slot.round);
    s.bind(3, slot.pairing);
    s.bind(4, slot.index);
    s.bind(5, slot.first);
    s.bind(6, slot.second);
    s.bind(7, slot.opening);
    s.bind_text(8, name_of(slot.status));
    if (auto ran = s.run(); !ran) return ran;
  }
  return Unit{};
}

Result<std::vector<StoredTournament>> TournamentRepository::load_all() {
  std::vector<StoredTournament> all;
  std::map<std::int64_t, std::size_t> by_id;
  auto tournaments = db_.prepare(
      "SELECT id, name, game, format, config, status, created_at, started_at, finished_at "
      "FROM tournaments ORDER BY id");
  if (!tournaments) return tournaments.failure();
  auto read = for_each_row(**tournaments, [&](const Statement& r) -> Result<Unit> {
    StoredTournament t;
    t.record.id = r.column_int(0);
    t.record.name = r.column_text(1);
    t.record.game = r.column_text(2);
    const auto format = parse_tournament_format(r.column_text(3));
    const auto status = parse_tournament_status(r.column_text(5));
    if (!format || !status) {
      return make_error(db_.where() + ": tournament " + t.record.name + ": unknown format '" +
                        std::string(r.column_text(3)) + "' or status '" +
                        std::string(r.column_text(5)) + "'");
    }
    t.record.format = *format;
    t.record.config = r.column_text(4);
    t.record.status = *status;
    t.record.created_at = r.column_int(6);
    t.record.started_at = r.column_int(7);  // NULL: 0
    t.record.finished_at = r.column_int(8);
    by_id[t.record.id] = all.size();
    all.push_back(std::move(t));
    return Unit{};
  });
  if (!read) return read.failure();
  auto entrants = db_.prepare(
      "SELECT tournament, entrant, player, name FROM tournament_entrants ORDER BY "
      "tournament, entrant");
  if (!entrants) return entrants.failure();
  read = for_each_row(**entrants, [&](const Statement& r) {
    const auto it = by_id.find(r.column_int(0));
    if (it == by_id.end()) return;
    all[it->second].record.entrants.push_back(
        {std::string(r.column_text(3)), std::string(r.column_text(2))});
  });
  if (!read) return read.failure();
  // Slots in order, so a slot's place in `slots` is found by binary search.
  auto slots = db_.prepare(
      "SELECT s.tournament, s.round, s.pairing, s.game_index, s.first, s.second, s.opening, "
      "s.game, s.status, s.winner, s.reason, g.created_at, g.finished_at "
      "FROM tournament_games s LEFT JOIN games g ON g.id = s.game "
      "ORDER BY s.tournament, s.round, s.pairing, s.game_index");
  if (!slots) return slots.failure();
  read = for_each_row(**slots, [&](const Statement& r) {
    const auto it = by_id.find(r.column_int(0));
    if (it == by_id.end()) return;
    SlotRecord slot;
    slot.round = static_cast<int>(r.column_int(1));
    slot.pairing = static_cast<int>(r.column_int(2));
    slot.index = static_cast<int>(r.column_int(3));
    slot.first = static_cast<int>(r.column_int(4));
    slot.second = static_cast<int>(r.column_int(5));
    slot.opening = static_cast<int>(r.column_int(6));
    slot.game_id = r.column_text(7);
    slot.status = parse_slot_status(r.column_text(8)).value_or(SlotStatus::kPending);
    slot.winner = static_cast<int>(r.column_int(9));
    slot.reason = r.column_text(10);
    slot.started_at = r.column_int(11);  // NULL (not started, not finished): 0
    slot.finished_at = r.column_int(12);
    all[it->second].slots.push_back(std::move(slot));
  });
  if (!read) return read.failure();
  // The finished games' records, for exports.
  auto moves = db_.prepare(
      "SELECT s.tournament, s.round, s.pairing, s.game_index, m.move, m.ms, m.bot_ms "
      "FROM tournament_games s JOIN game_moves m ON m.game_id = s.game "
      "WHERE s.status NOT IN ('pending', 'ongoing', 'bye') "
      "ORDER BY s.tournament, s.round, s.pairing, s.game_index, m.ply");
  if (!moves) return moves.failure();
  const auto before = [](const SlotRecord& s, const std::array<int, 3>& key) {
    return std::array<int, 3>{s.round, s.pairing, s.index} < key;
  };
  read = for_each_row(**moves, [&](const Statement& r) {
    const auto it = by_id.find(r.column_int(0));
    if (it == by_id.end()) return;
    auto& list = all[it->second].slots;
    const std::array<int, 3> key = {static_cast<int>(r.column_int(1)),
                                    static_cast<int>(r.column_int(2)),
                                    static_cast<int>(r.column_int(3))};
    const auto slot = std::lower_bound(list.begin(), list.end(), key, before);
    if (slot == list.end() || slot->round != key[0] || slot->pairing != key[1] ||
        slot->index != key[2]) {
      return;
    }
    slot->moves.emplace_back(r.column_text(4));
    slot->move_ms.push_back(r.column_int(5));
    slot->bot_ms.push_back(r.column_optional_int(6));
  });
  if (!read) return read.failure();
  return all;
}

}  // namespace tabula::store
