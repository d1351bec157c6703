// Board renderers by game name. A game's module exports render(container, state,
// options) and seatNames; adding checkers is one more entry here.
import * as tictactoe from "./tictactoe.js";

export const boards = { tictactoe };

export function boardFor(game) {
  const board = boards[game];
  if (!board) throw new Error(`no board for ${game}`);
  return board;
}
