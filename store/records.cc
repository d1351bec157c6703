#include "store/records.h"

namespace tabula::store {
namespace {

template <class E, std::size_t N>
std::optional<E> parse(std::string_view text, const std::array<std::string_view, N>& names) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i] == text) return static_cast<E>(i);
  }
  return std::nullopt;
}

// In the enums' order.
constexpr std::array<std::string_view, 4> kRoles = {"player", "bot", "admin", "removed"};
constexpr std::array<std::string_view, 4> kGameStatuses = {"ongoing", "win", "draw", "aborted"};
constexpr std::array<std::string_view, 6> kSlotStatuses = {"pending", "ongoing", "win",
                                                           "draw",    "aborted", "bye"};
constexpr std::array<std::string_view, 4> kTournamentStatuses = {"created", "running", "finished",
                                                                 "cancelled"};
constexpr std::array<std::string_view, 3> kFormats = {"round_robin", "gauntlet", "swiss"};

}  // namespace

std::string_view name_of(Role role) {
  return kRoles[static_cast<std::size_t>(role)];
}
std::string_view name_of(GameStatus status) {
  return kGameStatuses[static_cast<std::size_t>(status)];
}
std::string_view name_of(SlotStatus status) {
  return kSlotStatuses[static_cast<std::size_t>(status)];
}
std::string_view name_of(TournamentStatus status) {
  return kTournamentStatuses[static_cast<std::size_t>(status)];
}
std::string_view name_of(TournamentFormat format) {
  return kFormats[static_cast<std::size_t>(format)];
}

std::optional<Role> parse_role(std::string_view text) {
  return parse<Role>(text, kRoles);
}
std::optional<GameStatus> parse_game_status(std::string_view text) {
  return parse<GameStatus>(text, kGameStatuses);
}
std::optional<SlotStatus> parse_slot_status(std::string_view text) {
  return parse<SlotStatus>(text, kSlotStatuses);
}
std::optional<TournamentStatus> parse_tournament_status(std::string_view text) {
  return parse<TournamentStatus>(text, kTournamentStatuses);
}
std::optional<TournamentFormat> parse_tournament_format(std::string_view text) {
  return parse<TournamentFormat>(text, kFormats);
}

SlotStatus slot_status_of(GameStatus status) {
  switch (status) {
    case GameStatus::kWin:
      return SlotStatus::kWin;
    case GameStatus::kDraw:
      return SlotStatus::kDraw;
    case GameStatus::kAborted:
      return SlotStatus::kAborted;
    case GameStatus::kOngoing:
      break;
  }
  return SlotStatus::kOngoing;
}

}  // namespace tabula::store
