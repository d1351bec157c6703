// Who plays whom in a tournament: pure functions over entrant indices 0..n-1, no
// I/O. A pairing is played later as `games_per_pair` games with colours alternating;
// here `first` is the entrant in the first seat of the pairing's first game.
//  - round_robin_schedule: every pair once per cycle, laid out in rounds by FIDE's
//    Berger tables (a bye when n is odd);
//  - gauntlet_schedule: entrant 0 against each other entrant;
//  - swiss_round: the next round of a Swiss from the standings so far.
#pragma once

#include <optional>
#include <span>
#include <vector>

namespace tabula {

struct Pairing {
  int first = 0;  // first seat of the pairing's first game
  int second = 0;
};

// One round: disjoint pairings, and the entrant that sits out (odd fields).
struct Round {
  std::vector<Pairing> pairings;
  std::optional<int> bye;
};

// Every pair of `entrants` once per cycle, `cycles` times, in rounds where every
// entrant plays at most once. The rounds of a cycle are FIDE's Berger tables
// (Handbook C.05, Annex 1; the circle method with table 1 alternating): n-1 rounds
// for even n; for odd n, n rounds in which the entrant that would meet the
// virtual n+1-th sits out (`bye`, worth nothing in a round robin). Odd cycles
// swap every first seat, so over two cycles each pair has each first seat once.
// Guarantees (tested for n = 2..16): per cycle each entrant's first seats minus
// second seats is within +-1, each entrant has one bye when n is odd, and each pair
// meets once. Fewer than 2 entrants or cycles < 1 give no rounds.
std::vector<Round> round_robin_schedule(int entrants, int cycles);

// Entrant 0 against each of 1..n-1 in turn, `cycles` times, one pairing per round
// (entrant 0 plays in every pairing). Entrant 0's first seat alternates, and each
// opponent's first seat flips from one cycle to the next. Fewer than 2 entrants
// or cycles < 1 give no rounds.
std::vector<Round> gauntlet_schedule(int entrants, int cycles);

// What the Swiss pairing knows of an entrant after the rounds played.
struct SwissEntrant {
  double score = 0;            // points so far, byes included
  std::vector<int> opponents;  // entrants met (repeats allowed)
  // Pairings in the first seat minus pairings in the second seat (per pairing,
  // the seat of its first game; with an even games_per_pair the real colour
  // balance is 0 anyway).
  int colour_balance = 0;
  int last_seat = 0;  // +1 first seat in its latest pairing, -1 second, 0 none yet
  int byes = 0;
};

// The constraints swiss_round had to drop to pair everyone, from least to most
// serious; each level keeps the drops of the levels before it.
enum class SwissRelaxation {
  kNone,     // all of the constraints below hold
  kFloats,   // some pairing joins score groups that are not adjacent
  kColours,  // some entrant's colour balance leaves +-2
  kByes,     // the bye goes to an entrant with more byes than the fewest
  kRepeats,  // some pair meets again
};

struct SwissRound {
  Round round;
  SwissRelaxation relaxed = SwissRelaxation::kNone;
  // The largest number of score groups between two paired entrants: 0 when every
  // pairing is inside a group, 1 when some pairing joins adjacent groups.
  int float_distance = 0;
};

// The next Swiss round (after FIDE's Dutch system, Handbook C.04.3, simplified).
// Entrants are ranked by score, then by index (the index order is the seeding: to
// seed at random, permute the entrants before). Score groups are the distinct
// scores among the entrants paired this round (the bye excluded), numbered from
// the top. Constraints, in the order they are given up when no complete pairing
// satisfies them (reported in `relaxed`):
//   1. floats: every pairing is within a score group or between adjacent groups
//      (float_distance <= 1). Given up step by step: the round then has the least
//      float_distance any complete pairing under 2-4 allows;
//   2. colours: no entrant's colour balance leaves [-2, 2] (or, if history already
//      took it out, grows);
//   3. byes: the bye (odd fields) goes to an entrant with the fewest byes so far
//      (no second bye while someone has none);
//   4. repeats: no pair meets twice.
// Strict adjacency cannot always hold: a lone leader that has met everyone of the
// next group must float further (a real case of 7 entrants in round 4 is in the
// test). Under the constraints kept: the bye goes to the lowest-ranked entrant
// that leaves the rest pairable; then, from the top, each highest-ranked unpaired
// entrant takes the first opponent in its order of preference that leaves the
// rest pairable (checked exactly with a maximum matching, engine/matching.h, so
// the search never dead-ends): its own score group first, top half against bottom
// half (S1 against S2, S2's first first), an opponent whose colour preference
// differs before one whose is the same; then the lower groups, nearest first, each
// from its top (and, with repeats allowed, a new opponent before an old one). The
// first seat goes to the lower colour balance, then to whoever had the second
// seat last, then alternates the higher-ranked entrant's last seat (by board in
// round one: board 1's higher-ranked entrant first). `relaxed` is the least any
// complete round allows, and so is float_distance when it is above 1 (tested
// against exhaustive enumeration); so a pair meets twice only when no complete
// pairing avoids it (late rounds of small fields). Deterministic. Polynomial (a few
// milliseconds for 40 entrants).
SwissRound swiss_round(std::span<const SwissEntrant> entrants);

// The SwissEntrant state of `entrants` after `played` rounds, with `points` (byes
// included, one per entrant) from the results.
std::vector<SwissEntrant> swiss_entrants(int entrants, std::span<const Round> played,
                                         std::span<const double> points);

}  // namespace tabula
