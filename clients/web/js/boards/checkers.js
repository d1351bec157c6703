// The checkers board in SVG. Every call to render() redraws the pieces from the
// state's position (the server's FEN); clicks pick a piece and then one of the
// server's legal moves (checkers-rules.js turns the clicks into a move text).
// When the new state is the previous one plus one move, that move is animated
// along its path and the pieces it captured fade out; the last move stays marked.
//
// The squares are built once per container and updated in place, so a click
// that straddles a redraw is not lost.
import { parseFen, rowOf, columnOf, expandMoves, targets, resolveClick, isCapture, BLACK } from "../checkers-rules.js";

const SVG = "http://www.w3.org/2000/svg";
const CELL = 100, SIZE = 8 * CELL;
const STEP_MS = 160;  // animation time per square of a path

function element(name, attributes = {}) {
  const node = document.createElementNS(SVG, name);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  return node;
}

// Top-left corner of a square's cell: Black's side at the bottom unless
// `whiteBelow` (the diagram as printed, 1-4 at the top).
function corner(square, whiteBelow) {
  const row = rowOf(square), column = columnOf(square);
  return whiteBelow ? [column * CELL, row * CELL] : [(7 - column) * CELL, (7 - row) * CELL];
}

const CROWN = "M-22 8 L-26 -14 L-12 -2 L0 -20 L12 -2 L26 -14 L22 8 Z";

function pieceNode(piece, square) {
  const group = element("g", {
    class: `piece ${piece.side === BLACK ? "black" : "white"}${piece.king ? " king" : ""}`,
    "data-square": square, "data-side": piece.side === BLACK ? "black" : "white",
    ...(piece.king ? { "data-king": "true" } : {}),
  });
  group.append(element("circle", { r: CELL * 0.38, class: "disc" }), element("circle", { r: CELL * 0.28, class: "rim" }));
  if (piece.king) group.append(element("path", { d: CROWN, class: "crown" }));
  return group;
}

function build(container) {
  const svg = element("svg", { viewBox: `0 0 ${SIZE} ${SIZE}`, role: "grid", "data-board": "checkers" });
  const squares = element("g", { class: "squares" });
  const marks = element("g", { class: "marks" });
  const numbers = element("g", { class: "numbers" });
  const pieces = element("g", { class: "pieces" });
  const labels = element("g", { class: "labels" });
  const light = [];
  for (let row = 0; row < 8; row++) {
    for (let column = 0; column < 8; column++) {
      if ((row + column) % 2 === 0) {
        light.push(element("rect", { x: column * CELL, y: row * CELL, width: CELL, height: CELL, class: "light" }));
      }
    }
  }
  squares.append(...light);
  const cells = new Map();
  for (let square = 1; square <= 32; square++) {
    const rect = element("rect", { width: CELL, height: CELL, class: "sq", "data-square": square });
    const number = element("text", { class: "number" });
    number.textContent = String(square);
    squares.append(rect);
    numbers.append(number);
    cells.set(square, { rect, number });
  }
  svg.append(squares, marks, numbers, pieces, labels);
  container.replaceChildren(svg);
  const view = { svg, cells, marks, numbers, pieces, labels, selected: null, prefix: [], drawn: null, lastMove: null, animation: null };
  svg.addEventListener("click", (event) => {
    const rect = event.target.closest?.("rect.sq");
    if (rect) container.tabulaClick?.(Number(rect.dataset.square));
  });
  return view;
}

function place(node, square, whiteBelow) {
  const [x, y] = corner(square, whiteBelow);
  node.setAttribute("transform", `translate(${x + CELL / 2} ${y + CELL / 2})`);
}

// The last move of `state` with its path: from the position drawn before when
// the state is that position plus this one move, else the squares its text names.
function lastMoveOf(view, state) {
  const last = state.moves.at(-1);
  if (last === undefined) return null;
  const before = view.drawn;
  if (before && before.moves.length === state.moves.length - 1 && before.moves.every((m, i) => m === state.moves[i])) {
    return { ...expandMoves(before.position, [last])[0], fresh: true };
  }
  if (view.lastMove && view.lastMove.text === last && view.drawn?.moves.length === state.moves.length) {
    return { ...view.lastMove, fresh: false };
  }
  return { text: last, path: last.split(/[-x]/).map(Number), captured: [], fresh: false };
}

function animate(view, node, move, whiteBelow, before) {
  view.animation?.cancel();
  const points = move.path.map((square) => corner(square, whiteBelow).map((v) => v + CELL / 2));
  const frames = points.map(([x, y]) => ({ transform: `translate(${x}px, ${y}px)` }));
  node.removeAttribute("transform");
  node.style.transform = frames[0].transform;
  const ghosts = move.captured.map((square) => {
    const ghost = pieceNode(before.pieces[square] ?? { side: 1 - (before.pieces[move.path[0]]?.side ?? 0), king: false }, square);
    ghost.classList.add("captured");
    place(ghost, square, whiteBelow);
    view.pieces.append(ghost);
    return ghost;
  });
  view.svg.dataset.animated = String(Number(view.svg.dataset.animated ?? 0) + 1);
  const duration = STEP_MS * (points.length - 1);
  const motion = node.animate(frames, { duration, easing: "ease-in-out" });
  const fades = ghosts.map((ghost, i) => ghost.animate([{ opacity: 1 }, { opacity: 0 }],
    { duration: STEP_MS, delay: STEP_MS * i + STEP_MS / 2, fill: "forwards" }));
  const finish = () => {
    node.style.transform = "";
    place(node, move.path.at(-1), whiteBelow);
    ghosts.forEach((ghost) => ghost.remove());
  };
  view.animation = { cancel: () => { motion.cancel(); fades.forEach((f) => f.cancel()); finish(); } };
  motion.finished.then(finish, () => {});
}

// Draws `state` into `container`.
// options: interactive (the viewer may move now), onMove(text), onNotice(text)
// (why a click did nothing), whiteBelow (turn the board), numbers (show square
// numbers), values ({move text: value}) and best (a move text).
export function render(container, state, options = {}) {
  const { interactive = false, onMove = () => {}, onNotice = () => {}, whiteBelow = false,
    numbers = false, values = null, best = null } = options;
  const view = container.tabulaCheckers ?? (container.tabulaCheckers = build(container));
  const position = parseFen(state.position);
  const samePosition = view.drawn?.position === state.position && view.drawn?.moves.length === state.moves.length;
  const lastMove = lastMoveOf(view, state);
  const before = view.drawn ? parseFen(view.drawn.position) : null;
  const turned = view.whiteBelow !== whiteBelow;
  if (!samePosition || !interactive) { view.selected = null; view.prefix = []; }
  const moves = interactive ? expandMoves(position, state.legal_moves ?? []) : [];
  view.svg.dataset.moves = String(state.moves.length);
  view.svg.dataset.position = state.position;
  view.svg.dataset.whiteBelow = String(whiteBelow);
  view.svg.dataset.interactive = String(interactive);
  view.svg.classList.toggle("show-numbers", numbers);

  // Squares and their numbers.
  for (const [square, { rect, number }] of view.cells) {
    const [x, y] = corner(square, whiteBelow);
    rect.setAttribute("x", x);
    rect.setAttribute("y", y);
    number.setAttribute("x", x + 6);
    number.setAttribute("y", y + 22);
  }

  // Pieces: rebuilt from the position; the moving one animated when fresh.
  if (!samePosition || turned) {
    view.animation?.cancel();
    view.animation = null;
    const nodes = [];
    let moving = null;
    for (let square = 1; square <= 32; square++) {
      const piece = position.pieces[square];
      if (!piece) continue;
      const node = pieceNode(piece, square);
      place(node, square, whiteBelow);
      nodes.push(node);
      if (lastMove?.fresh && !turned && square === lastMove.path.at(-1)) moving = node;
    }
    view.pieces.replaceChildren(...nodes);
    if (moving && before && lastMove.path.length > 1) animate(view, moving, lastMove, whiteBelow, before);
  }
  view.lastMove = lastMove;
  view.whiteBelow = whiteBelow;
  view.drawn = { position: state.position, moves: [...state.moves] };

  const click = (square) => {
    if (!interactive) return;
    const mine = position.pieces[square]?.side === state.to_move;
    if (view.selected !== null) {
      const result = resolveClick(moves.filter((m) => m.path[0] === view.selected), view.prefix, square);
      if (result?.move) {
        view.selected = null;
        view.prefix = [];
        onMove(result.move.text);
        return;
      }
      if (result?.prefix) {
        view.prefix = result.prefix;
        onNotice("");
        decorate();
        return;
      }
      if (!mine) {
        onNotice(view.prefix.length > 1 ? "Not a square of this jump: go on from the last square, or pick the piece again." : "");
        if (view.prefix.length <= 1) { view.selected = null; view.prefix = []; }
        decorate();
        return;
      }
    }
    if (!mine) return;
    const own = moves.filter((m) => m.path[0] === square);
    if (own.length === 0) {
      const capturers = [...new Set(moves.filter((m) => isCapture(m.text)).map((m) => m.path[0]))];
      onNotice(capturers.length
        ? `The piece on ${square} cannot move: a capture is mandatory (with ${capturers.join(", ")}).`
        : `The piece on ${square} has no legal move.`);
      view.selected = null;
      view.prefix = [];
    } else {
      onNotice("");
      view.selected = square;
      view.prefix = [square];
    }
    decorate();
  };
  container.tabulaClick = click;

  // Highlights: the last move, the movable pieces, the selection and its targets, values.
  function decorate() {
    const { next, ends } = view.selected === null ? { next: new Set(), ends: new Set() } : targets(moves.filter((m) => m.path[0] === view.selected), view.prefix);
    const movable = new Set(moves.map((m) => m.path[0]));
    for (const [square, { rect }] of view.cells) {
      const classes = ["sq"];
      if (lastMove?.path.includes(square)) classes.push("last");
      if (interactive && movable.has(square)) classes.push("movable");
      if (view.prefix.includes(square)) classes.push("selected");
      if (next.has(square)) classes.push("target");
      if (ends.has(square)) classes.push("landing");
      rect.setAttribute("class", classes.join(" "));
    }
    const labels = [];
    if (values && view.selected !== null) {
      for (const move of moves.filter((m) => m.path[0] === view.selected && values[m.text] !== undefined)) {
        const [x, y] = corner(move.path.at(-1), whiteBelow);
        const label = element("text", { x: x + CELL / 2, y: y + CELL - 10, class: move.text === best ? "value best" : "value", "data-move": move.text });
        label.textContent = values[move.text].toFixed(2);
        labels.push(label);
      }
    }
    view.labels.replaceChildren(...labels);
    view.svg.dataset.selected = view.selected ?? "";
  }
  decorate();
}

export const seatNames = ["Black", "White"];
