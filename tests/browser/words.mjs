// The page's words for how a game ended (clients/web/js/words.js) against the
// contract: every `reason` the state table of docs/protocol.md lists must have
// words of its own (not the "ended: REASON" kept for reasons the page does not
// know), and those the issue names read as it says: "draw by the 40-move
// rule", "lost on time". Node, no browser. Usage: node words.mjs PROTOCOL_MD
import { readFileSync } from "node:fs";
import { resultWords } from "../../clients/web/js/words.js";

const [doc] = process.argv.slice(2);
const failures = [];
// The rows of the reason table: | `"forty_move"` | draw | ... |
const rows = [...readFileSync(doc, "utf8").matchAll(/^\s*\| `"([a-z_]+)"` \| (win|draw|aborted) \|/gm)]
  .map(([, reason, status]) => ({ reason, status }));
if (rows.length < 7) failures.push(`only ${rows.length} reasons found in ${doc}`);

const said = {};
for (const { reason, status } of rows) {
  for (const game of ["checkers", "tictactoe"]) {
    const state = { game, status, reason, winner: status === "win" ? 0 : null, players: ["alice", "bob"],
      position: game === "checkers" ? "W:W21:B1" : "XXX/OO./..." };
    const words = resultWords(state, 1);
    if (!words.reason || words.reason.startsWith("ended:")) failures.push(`${game} ${reason}: no words (${words.reason})`);
    if (game === "checkers") said[reason] = `${words.headline} ${words.reason}`;
  }
}
const expected = {
  forty_move: "Draw. draw by the 40-move rule",
  repetition: "Draw. draw by threefold repetition",
  timeout: "You lose. White lost on time",
  resign: "You lose. White resigned",
};
for (const [reason, text] of Object.entries(expected)) {
  if (said[reason] !== text) failures.push(`${reason}: "${said[reason]}", not "${text}"`);
}
// A reason the page does not know is shown as it is, not hidden.
const unknown = resultWords({ game: "checkers", status: "win", winner: 0, reason: "meteor", position: "W:W21:B1", players: [] }, null);
if (unknown.reason !== "ended: meteor") failures.push(`an unknown reason reads "${unknown.reason}"`);
if (failures.length) {
  console.error(failures.join("\n"));
  process.exit(1);
}
console.log(`end words: ok (${rows.length} documented reasons: ${Object.entries(said).map(([r, t]) => `${r} "${t}"`).join(", ")})`);
