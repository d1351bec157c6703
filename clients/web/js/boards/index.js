// Board renderers by game name. A game's module exports render(container, state,
// options) and seatNames.
import * as tictactoe from "./tictactoe.js";
import * as checkers from "./checkers.js";
import * as text from "./text.js";

export const boards = { tictactoe, checkers };

// The game's board, or the plain text one for a game without its own.
export function boardFor(game) {
  return boards[game] ?? text;
}
