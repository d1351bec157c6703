// `tabula play --server URL`: the terminal client of protocol v1. It plays a game
// hosted by `tabula serve` (against the server's AI, or a human who joins by the
// game's id) and draws the board as `tabula play` does locally.
#pragma once

#include <string>

#include "engine/dyn_game.h"

namespace tabula::cli {

struct RemotePlayOptions {
  std::string server;             // ws://host:port/ws
  std::string name = "terminal";  // the player's name on the server
  std::string opponent = "ai";    // ai | human (a seat left open for another player)
  std::string side = "first";     // first | second | random
  std::string model;              // the AI's model ("" = the server's default)
  std::string join;               // a game id: take its open seat instead
};

// Plays until the game ends or standard input does (the game then stays on the
// server). The server's refusals (an illegal move) are shown and asked again;
// a server that cannot be reached or refuses the game is a RunError.
void play_remote(const DynGame& game, const RemotePlayOptions& options);

}  // namespace tabula::cli
