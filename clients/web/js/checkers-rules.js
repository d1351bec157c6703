// What the checkers board needs to know about English draughts to draw the
// server's positions and to turn clicks into one of the server's legal moves: the
// PDN FEN, the square geometry, and the jump paths behind a capture's text (the
// server writes "26x10" when only one path leads there, so the page recovers the
// squares in between to light them up and animate them). The page never applies
// a move: the position always comes from the server's next `state`.
//
// Squares 1-32 as in PDN: row 0 holds 1-4 (Black's side, far from White), even
// rows have their dark squares in columns 1,3,5,7, odd rows in 0,2,4,6. Black
// (seat 0) moves toward 29-32, White (seat 1) toward 1-4.

export const BLACK = 0, WHITE = 1;

export function rowOf(square) { return Math.floor((square - 1) / 4); }
export function columnOf(square) {
  const index = square - 1, row = rowOf(square);
  return row % 2 === 0 ? 2 * (index % 4) + 1 : 2 * (index % 4);
}
// The square at (row, column), or 0 off the board or on a light square.
export function squareAt(row, column) {
  if (row < 0 || row > 7 || column < 0 || column > 7 || (row + column) % 2 === 0) return 0;
  return row * 4 + Math.floor(column / 2) + 1;
}

// A PDN FEN ("B:W21,22,K30:B1-12", optionally followed by the server's
// ";COUNT MOVE ..." draw-rule suffix) as {toMove, pieces, reversible}: pieces[s]
// is null or {side, king} for s = 1..32. Throws on text that is not a FEN.
export function parseFen(text) {
  const [fen, suffix = ""] = String(text).split(";");
  const fields = fen.trim().split(":");
  if (fields.length !== 3 || !/^[BW]$/.test(fields[0])) throw new Error(`not a checkers FEN: ${text}`);
  const pieces = new Array(33).fill(null);
  for (const field of fields.slice(1)) {
    const side = field[0] === "B" ? BLACK : field[0] === "W" ? WHITE : -1;
    if (side < 0) throw new Error(`not a checkers FEN: ${text}`);
    for (const item of field.slice(1).split(",").filter((s) => s !== "")) {
      const king = item.startsWith("K");
      const [low, high = low] = item.replace("K", "").split("-").map(Number);
      for (let s = low; s <= high; s++) {
        if (!(s >= 1 && s <= 32)) throw new Error(`bad square in FEN: ${text}`);
        pieces[s] = { side, king };
      }
    }
  }
  const reversible = Number(suffix.trim().split(/\s+/)[0] || 0);
  return { toMove: fields[0] === "B" ? BLACK : WHITE, pieces, reversible };
}

// The squares a move's text names, in order: "11-15" -> [11, 15], "26x17x10" -> [26, 17, 10].
export function moveSquares(text) { return String(text).split(/[-x]/).map(Number); }
export const isCapture = (text) => String(text).includes("x");

const DIAGONALS = [[1, -1], [1, 1], [-1, -1], [-1, 1]];  // (row step, column step)

function forwardDiagonals(piece) {
  if (piece.king) return DIAGONALS;
  return DIAGONALS.filter(([dr]) => (piece.side === BLACK ? dr > 0 : dr < 0));
}

// Every complete jump path of the piece on `from`, as {path, captured} (square
// lists): a sequence goes on while a jump is possible, a piece is captured once,
// the start square is empty once the piece left, and a man that reaches the far
// row is crowned and stops there.
export function jumpPaths(pieces, from) {
  const piece = pieces[from];
  if (!piece) return [];
  const results = [];
  const crowningRow = piece.side === BLACK ? 7 : 0;
  const walk = (square, path, captured) => {
    let extended = false;
    const crowned = !piece.king && path.length > 1 && rowOf(square) === crowningRow;
    if (!crowned) {
      for (const [dr, dc] of forwardDiagonals(piece)) {
        const over = squareAt(rowOf(square) + dr, columnOf(square) + dc);
        const land = squareAt(rowOf(square) + 2 * dr, columnOf(square) + 2 * dc);
        if (!over || !land || captured.includes(over)) continue;
        if (!pieces[over] || pieces[over].side === piece.side) continue;
        if (pieces[land] && land !== from) continue;
        extended = true;
        walk(land, [...path, land], [...captured, over]);
      }
    }
    if (!extended && path.length > 1) results.push({ path, captured });
  };
  walk(from, [from], []);
  return results;
}

// True when `names` (a move text's squares) picks out `path`: the same start and
// end, and every square named in between visited in that order.
function names(path, squares) {
  if (path[0] !== squares[0] || path.at(-1) !== squares.at(-1)) return false;
  let at = 1;
  for (const square of squares.slice(1, -1)) {
    while (at < path.length - 1 && path[at] !== square) at++;
    if (at >= path.length - 1) return false;
    at++;
  }
  return true;
}

// The server's legal move texts in `position` with their paths: {text, path,
// captured}. A capture whose path the page cannot find (it should not happen)
// keeps the squares its text names.
export function expandMoves(position, legalMoves) {
  const { pieces } = typeof position === "string" ? parseFen(position) : position;
  const pathsFrom = new Map();
  return legalMoves.map((text) => {
    const squares = moveSquares(text);
    if (!isCapture(text)) return { text, path: squares, captured: [] };
    if (!pathsFrom.has(squares[0])) pathsFrom.set(squares[0], jumpPaths(pieces, squares[0]));
    const paths = pathsFrom.get(squares[0]);
    const found = paths.find((p) => p.path.join() === squares.join()) ?? paths.find((p) => names(p.path, squares));
    return found ? { text, ...found } : { text, path: squares, captured: [] };
  });
}

const startsWith = (path, prefix) => prefix.every((square, i) => path[i] === square);

// The squares to light up after `prefix` (the selected piece and the squares
// clicked since): the next square of every move that goes on from there, and
// their landing squares.
export function targets(moves, prefix) {
  const next = new Set(), ends = new Set();
  for (const move of moves) {
    if (!startsWith(move.path, prefix) || move.path.length <= prefix.length) continue;
    next.add(move.path[prefix.length]);
    ends.add(move.path.at(-1));
  }
  return { next, ends };
}

// What a click on `square` after `prefix` means: {move} when it names one legal
// move (the landing square of the only path that leads there, or the last square
// of a path clicked square by square), {prefix} when it is a step along a
// multi-jump that has more than one way on, or null when it names no move.
export function resolveClick(moves, prefix, square) {
  const open = moves.filter((m) => startsWith(m.path, prefix) && m.path.length > prefix.length);
  const ending = open.filter((m) => m.path.at(-1) === square);
  const through = open.filter((m) => m.path[prefix.length] === square && m.path.at(-1) !== square);
  if (ending.length === 1 && through.length === 0) return { move: ending[0] };
  const stepped = open.filter((m) => m.path[prefix.length] === square);
  if (stepped.length === 0) return null;
  const longer = [...prefix, square];
  const complete = stepped.filter((m) => m.path.length === longer.length);
  if (complete.length === stepped.length && complete.length === 1) return { move: complete[0] };
  return { prefix: longer };
}
