// The page's checkers click logic (clients/web/js/checkers-rules.js) against the
// C++ move generator, in Node without a browser. Each line of FILE is a position
// with its legal moves as the server writes them and as full paths, from
// tests/web_client_browser_test.cc. For every move the page must find the
// generator's path, and clicks must reach exactly that move: its squares in
// turn always, its landing square alone when no other move of the piece ends
// there. Usage: node checkers_rules.mjs FILE
import { readFileSync } from "node:fs";
import { expandMoves, resolveClick } from "../../clients/web/js/checkers-rules.js";

const [file] = process.argv.slice(2);
const failures = [];
let positions = 0, moves = 0, landings = 0, stepwise = 0;
for (const line of readFileSync(file, "utf8").split("\n").filter(Boolean)) {
  const [fen, texts, paths] = line.split("\t");
  const legal = texts.split(" "), full = paths.split(" ");
  const expanded = expandMoves(fen, legal);
  positions += 1;
  expanded.forEach((move, i) => {
    moves += 1;
    if (move.path.join("x") !== full[i].replaceAll("-", "x")) {
      failures.push(`${fen}: ${move.text} is ${full[i]}, the page found ${move.path.join("x")}`);
      return;
    }
    const own = expanded.filter((m) => m.path[0] === move.path[0]);
    // Square by square.
    let prefix = [move.path[0]], result = null;
    for (const square of move.path.slice(1)) {
      result = resolveClick(own, prefix, square);
      if (result?.prefix) prefix = result.prefix;
      else break;
    }
    if (result?.move?.text !== move.text) {
      // A path that ends where another goes on: the shorter one needs its text typed.
      const extendable = own.some((m) => m.path.length > move.path.length && move.path.every((s, k) => m.path[k] === s));
      if (!extendable) failures.push(`${fen}: clicking ${move.path.join(",")} gives ${JSON.stringify(result)}, not ${move.text}`);
    } else if (move.path.length > 2) stepwise += 1;
    // The landing square alone.
    const sameEnd = own.filter((m) => m.path.at(-1) === move.path.at(-1));
    const direct = resolveClick(own, [move.path[0]], move.path.at(-1));
    if (sameEnd.length === 1 && !own.some((m) => m !== move && m.path[1] === move.path.at(-1))) {
      if (direct?.move?.text !== move.text) failures.push(`${fen}: the landing square of ${move.text} gives ${JSON.stringify(direct)}`);
      else landings += 1;
    } else if (direct?.move && sameEnd.length > 1 && direct.move.path.length > 2) {
      failures.push(`${fen}: the landing square of ${move.text} is ambiguous but picked ${direct.move.text}`);
    }
  });
}
if (failures.length) {
  console.error(failures.slice(0, 20).join("\n"));
  process.exit(1);
}
console.log(`checkers rules: ok (${positions} positions, ${moves} moves, ${stepwise} multi-jumps clicked square by square, ${landings} by the landing square)`);
