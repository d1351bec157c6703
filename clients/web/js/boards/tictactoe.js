// Tic-tac-toe board in SVG. Cells are numbered 0-8 row-major (the move text);
// the position text is three rows of X, O or '.' separated by '/'.
//
// The SVG is built once per container and updated in place: the page redraws
// whenever a state or the AI's values arrive, and rebuilding the cells would
// lose a click that straddles a redraw.

const SVG = "http://www.w3.org/2000/svg";
const SIZE = 300, CELL = SIZE / 3;

function element(name, attributes = {}) {
  const node = document.createElementNS(SVG, name);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  return node;
}

function build(container) {
  const svg = element("svg", { viewBox: `0 0 ${SIZE} ${SIZE}`, role: "grid", "data-board": "tictactoe" });
  const cells = [];
  for (let cell = 0; cell < 9; cell++) {
    const x = (cell % 3) * CELL, y = Math.floor(cell / 3) * CELL;
    const cx = x + CELL / 2, cy = y + CELL / 2, r = CELL * 0.3;
    const rect = element("rect", { x, y, width: CELL, height: CELL, class: "cell", "data-move": String(cell) });
    const cross = element("path", {
      class: "mark-x", display: "none",
      d: `M${cx - r} ${cy - r}L${cx + r} ${cy + r}M${cx + r} ${cy - r}L${cx - r} ${cy + r}`,
    });
    const nought = element("circle", { class: "mark-o", cx, cy, r, display: "none" });
    const label = element("text", { x: cx, y: cy + 5, class: "q" });
    svg.append(rect, cross, nought, label);
    cells.push({ rect, cross, nought, label });
  }
  container.replaceChildren(svg);
  svg.addEventListener("click", (event) => {
    const rect = event.target.closest?.("rect.playable");
    if (rect) container.tabulaOnMove?.(rect.dataset.move);
  });
  return cells;
}

// Draws `state` into `container`. onMove(move) is called when a legal cell is
// clicked and `interactive` is true; `values` ({move: q}) are shown per empty cell.
export function render(container, state, { interactive = false, onMove = () => {}, values = null, best = null } = {}) {
  if (!container.tabulaCells) container.tabulaCells = build(container);
  container.tabulaOnMove = onMove;
  const marks = state.position.replaceAll("/", "");
  const legal = new Set(state.legal_moves ?? []);
  container.tabulaCells.forEach(({ rect, cross, nought, label }, cell) => {
    const move = String(cell);
    rect.setAttribute("class", interactive && legal.has(move) ? "cell playable" : "cell");
    rect.dataset.mark = marks[cell];
    cross.setAttribute("display", marks[cell] === "X" ? "inline" : "none");
    nought.setAttribute("display", marks[cell] === "O" ? "inline" : "none");
    const value = marks[cell] === "." && values ? values[move] : undefined;
    label.textContent = value === undefined ? "" : value.toFixed(2);
    label.setAttribute("class", move === best ? "q best" : "q");
  });
}

export const seatNames = ["X", "O"];
