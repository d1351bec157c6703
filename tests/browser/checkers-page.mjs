// Plays checkers on the web page the way a person does: by clicking pieces and
// squares. What the page shows is checked against the server's position text
// (the FEN the page received, parsed here on its own) and the move list.
import { check } from "./harness.mjs";

export const rowOf = (square) => Math.floor((square - 1) / 4);
export const squaresOf = (text) => text.split(/[-x]/).map(Number);
// A capture of more than one piece: more than two squares named, or a start
// and end further apart than one jump.
export const isMultiJump = (text) => text.includes("x") &&
  (squaresOf(text).length > 2 || Math.abs(rowOf(squaresOf(text)[0]) - rowOf(squaresOf(text)[1])) !== 2);

// The pieces of a PDN FEN ("W:W21,K30:B1,2"; the server may add ";..." after it)
// as "b1", "wK30", ... sorted.
export function fenPieces(position) {
  const [, ...fields] = position.split(";")[0].split(":");
  return fields.flatMap((field) => field.slice(1).split(",").filter(Boolean)
    .map((item) => `${field[0].toLowerCase()}${item}`)).sort();
}

export const moveList = (page) => page.$$eval("#moves li", (items) => items.map((li) => li.textContent.trim()));

export async function drawnPieces(page) {
  return (await page.$$eval("#board g.piece:not(.captured)", (nodes) => nodes.map((g) =>
    `${g.dataset.side === "black" ? "b" : "w"}${g.dataset.king ? "K" : ""}${g.dataset.square}` +
    (g.dataset.king && !g.querySelector(".crown") ? "(no crown)" : "")))).sort();
}

// The board shows exactly the pieces of the position the server sent, and
// marks the last move's squares.
export async function checkBoard(page, who) {
  const position = await page.getAttribute("#board svg", "data-position");
  const drawn = await drawnPieces(page);
  check(JSON.stringify(drawn) === JSON.stringify(fenPieces(position)),
    `${who}: the board shows ${drawn.join(" ")} but the position is ${position}`);
  const last = (await moveList(page)).at(-1);
  if (last) {
    const marked = await page.$$eval("#board rect.sq.last", (rects) => rects.map((r) => Number(r.dataset.square)));
    const ends = [squaresOf(last)[0], squaresOf(last).at(-1)];
    check(ends.every((s) => marked.includes(s)), `${who}: last move ${last}, marked ${marked.join(",")}`);
  }
  return position;
}

// Waits until it is this page's turn (true) or the game is over (false).
export async function waitTurn(page, timeout = 15000) {
  await page.waitForFunction(() => !document.getElementById("result").hidden ||
    document.querySelector("#board svg")?.dataset.interactive === "true", null, { timeout });
  return page.isHidden("#result");
}

// What the board shows now, read in one round trip: the lit squares, our pieces,
// the move count and where each square is on the screen.
const snapshot = (page) => page.evaluate(() => {
  const squares = (selector) => [...document.querySelectorAll(selector)].map((n) => Number(n.dataset.square));
  const you = document.getElementById("game-view").dataset.you;
  const centres = {};
  for (const rect of document.querySelectorAll("#board rect.sq")) {
    const box = rect.getBoundingClientRect();
    centres[rect.dataset.square] = [box.x + box.width / 2, box.y + box.height / 2];
  }
  return {
    moves: document.querySelectorAll("#moves li").length,
    movable: squares("#board rect.sq.movable"), targets: squares("#board rect.sq.target"),
    landings: squares("#board rect.sq.landing"), selected: squares("#board rect.sq.selected"),
    own: squares(`#board g.piece[data-side=${you === "0" ? "black" : "white"}]:not(.captured)`),
    notice: document.getElementById("notice").textContent.trim(), centres,
  };
});

// A real mouse click in the middle of a square.
const clickSquare = (page, view, square) => page.mouse.click(...view.centres[square]);

// One move by clicks. Options: rng, multi (prefer the piece that jumps furthest,
// when few may move), probe (first click a piece of ours that cannot move, and
// report the notice). Returns {text, notice, stepwise} once the move is in the
// page's move list; stepwise: a square along the path was clicked before its end.
export async function clickMove(page, rng, { multi = false, probe = false } = {}) {
  let view = await snapshot(page);
  const before = view.moves;
  check(view.movable.length > 0, "my turn but no piece can move");
  let notice = null;
  const stuck = view.own.filter((s) => !view.movable.includes(s));
  if (probe && stuck.length) {
    await clickSquare(page, view, rng.pick(stuck));
    notice = (await snapshot(page)).notice;
  }
  let piece = rng.pick(view.movable);
  if (multi && view.movable.length <= 3) {
    let best = -1;
    for (const square of view.movable) {
      await clickSquare(page, view, square);
      const reach = Math.max(...(await snapshot(page)).landings.map((s) => Math.abs(rowOf(s) - rowOf(square))));
      if (reach > best) { best = reach; piece = square; }
    }
  }
  await clickSquare(page, view, piece);
  let stepwise = false;
  for (let click = 0; click < 14; click++) {
    view = await snapshot(page);
    check(view.targets.length > 0, `piece ${piece} selected but no square lit`);
    // Either straight to a landing square, or square by square along the path.
    const byStep = rng.next() < (multi ? 0.7 : 0.5);
    const square = byStep || view.landings.length === 0 ? rng.pick(view.targets) : rng.pick(view.landings);
    await clickSquare(page, view, square);
    await page.waitForFunction(([count, chosen]) =>
      document.querySelectorAll("#moves li").length > count || !document.getElementById("result").hidden ||
      document.querySelectorAll("#board rect.sq.selected").length > chosen,
    [before, view.selected.length], { timeout: 10000 });
    const list = await moveList(page);
    if (list.length > before) return { text: list[before], notice, stepwise };
    stepwise = true;
  }
  throw new Error(`no move after 14 clicks from ${piece}`);
}
