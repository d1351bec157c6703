// The server's results, reasons and AI sources in words. Reasons are those of
// docs/protocol.md (`state.reason`): null when the rules ended the game, or
// "resign", "forty_move", "repetition", "timeout", "illegal_move", "disconnect";
// an unknown one is shown as it is rather than hidden.
import { parseFen } from "./checkers-rules.js";

export const GAME_TITLES = { tictactoe: "Tic-tac-toe", checkers: "Checkers" };
export const gameTitle = (name) => GAME_TITLES[name] ?? name;

export const SEAT_NAMES = { tictactoe: ["X", "O"], checkers: ["Black", "White"] };
export const seatNames = (game) => SEAT_NAMES[game] ?? ["first player", "second player"];

// The seat's colour and, when it has one, its player: "White (AI)".
export function seatLabel(state, seat) {
  const name = state.players?.[seat];
  return `${seatNames(state.game)[seat]}${name ? ` (${name})` : ""}`;
}

// Why the game ended, as the end of a sentence about the loser (or the draw).
function reasonWords(state) {
  const loser = state.winner === null ? null : 1 - state.winner;
  const colour = loser === null ? "" : seatNames(state.game)[loser];
  switch (state.reason) {
    case "resign": return `${colour} resigned`;
    case "timeout": return `${colour} lost on time`;
    case "illegal_move": return `${colour} lost by an illegal move`;
    case "disconnect": return `${colour} lost by leaving the game (disconnected)`;
    case "forty_move": return "draw by the 40-move rule";
    case "repetition": return "draw by threefold repetition";
    case "cancelled": return "the tournament was cancelled";
    case null: case undefined: case "": break;
    default: return `ended: ${state.reason}`;
  }
  // The rules ended it.
  if (state.game === "tictactoe") return state.status === "draw" ? "the board is full" : `${seatNames(state.game)[state.winner]} has three in a row`;
  if (state.game === "checkers") {
    let position = null;
    try { position = parseFen(state.position); } catch { /* not a FEN: say less */ }
    if (state.status === "win") {
      const left = position?.pieces.some((piece) => piece?.side === loser);
      return position && !left ? `${colour} has no pieces left` : `${colour} has no move left`;
    }
    return position?.reversible >= 80 ? "draw by the 40-move rule" : "draw by threefold repetition";
  }
  return state.status === "draw" ? "a draw by the rules" : "won by the rules";
}

// The result for the viewer: `you` is the viewer's seat, or null for a spectator.
// {outcome: "win"|"loss"|"draw"|"aborted"|"", headline, reason}
export function resultWords(state, you) {
  const reason = reasonWords(state);
  if (state.status === "aborted") return { outcome: "aborted", headline: "Game aborted, no result.", reason };
  if (state.status === "draw") return { outcome: "draw", headline: "Draw.", reason };
  const winner = seatLabel(state, state.winner);
  if (you === null || you === undefined) return { outcome: "", headline: `${winner} wins.`, reason };
  return { outcome: state.winner === you ? "win" : "loss", headline: state.winner === you ? "You win!" : "You lose.", reason };
}

// Who moves now, for the viewer.
export function turnWords(state, you) {
  if (state.players?.includes(null)) return "Waiting for an opponent to join…";
  const mover = state.to_move;
  if (you === null || you === undefined) return `${seatLabel(state, mover)} to move.`;
  if (mover === you) return `Your move (${seatNames(state.game)[you]}).`;
  return state.players[mover] === "AI" ? "The AI is thinking…" : `Waiting for ${seatLabel(state, mover)}…`;
}

const SOURCES = {
  learned: "its learned values",
  q_table: "its learned Q-table",
  endgame_db: "the endgame database",
  search: "search",
  solver: "the exact solver",
};
export const sourceWords = (source) => SOURCES[source] ?? source;

// The line under the board about the AI's last move (state.ai).
export function aiLine(ai) {
  if (!ai) return "";
  return `The AI answered from ${sourceWords(ai.source)}${ai.agent ? ` (${ai.agent})` : ""}.`;
}

// A clock in minutes and seconds: 65300 -> "1:05.3".
export function clockText(ms) {
  const tenths = Math.max(0, Math.floor(ms / 100));
  const minutes = Math.floor(tenths / 600);
  return `${minutes}:${String(Math.floor((tenths % 600) / 10)).padStart(2, "0")}.${tenths % 10}`;
}
