// The soak test of the game server (issue 16): `server_load --soak`.
//
// Starts `tabula serve` on a loopback port with a fresh SQLite file and has N
// connections play tic-tac-toe (and some checkers) against the AI for a fixed
// time, the way real clients do it badly: each drops its connection at random
// (a clean close or a reset, sometimes with a request in flight), comes back
// with its token and resumes its games, and about 1% of what it sends is
// malformed (bad JSON, bad shapes, unknown types, illegal moves, binary
// frames). Then it stops the server with SIGTERM, opens the database file and
// checks:
//   - memory: the server's RSS at the end is within a margin of its RSS after
//     the warm-up (the margin and why it suffices: soak.cc, kRssMargin);
//   - records: every game a client saw finish is in SQLite once, with the
//     same result and moves; every game a client saw is there; no unseen game
//     but those whose new_game reply a disconnect cut; one player per
//     connection; no gap in any move list; `PRAGMA integrity_check` ok;
//   - errors: every malformed frame got an error frame with the right code,
//     and nothing else got an error (but the stale move a client may send
//     just after resuming, which a real client also meets);
//   - the server exits 0 on SIGTERM and never closed a connection itself.
// It prints the figures (RSS start/warm/middle/end, p50/p99/max of move ->
// state, counts) and returns non-zero when an invariant failed.
//
//   build/bench/server_load --soak --connections 1000 --seconds 600
#pragma once

namespace tabula::bench {

// argv[0] is "--soak"; the rest are the soak's flags (--help lists them).
int run_soak(int argc, char** argv);

}  // namespace tabula::bench
