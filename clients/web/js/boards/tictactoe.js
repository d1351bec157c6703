// Tic-tac-toe board in SVG. Cells are numbered 0-8 row-major (the move text);
// the position text is three rows of X, O or '.' separated by '/'.

const SVG = "http://www.w3.org/2000/svg";
const SIZE = 300, CELL = SIZE / 3;

function element(name, attributes = {}) {
  const node = document.createElementNS(SVG, name);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  return node;
}

// Draws `state` into `container`. onMove(move) is called when a legal cell is
// clicked and `interactive` is true; `values` ({move: q}) are shown per cell.
export function render(container, state, { interactive = false, onMove = () => {}, values = null, best = null } = {}) {
  const cells = state.position.replaceAll("/", "");
  const legal = new Set(state.legal_moves ?? []);
  const svg = element("svg", { viewBox: `0 0 ${SIZE} ${SIZE}`, role: "grid" });
  for (let cell = 0; cell < 9; cell++) {
    const x = (cell % 3) * CELL, y = Math.floor(cell / 3) * CELL;
    const playable = interactive && legal.has(String(cell));
    const rect = element("rect", {
      x, y, width: CELL, height: CELL, class: playable ? "cell playable" : "cell",
      "data-move": String(cell), "data-mark": cells[cell],
    });
    if (playable) rect.addEventListener("click", () => onMove(String(cell)));
    svg.append(rect);
    const cx = x + CELL / 2, cy = y + CELL / 2, r = CELL * 0.3;
    if (cells[cell] === "X") {
      svg.append(element("path", { class: "mark-x", d: `M${cx - r} ${cy - r}L${cx + r} ${cy + r}M${cx + r} ${cy - r}L${cx - r} ${cy + r}` }));
    } else if (cells[cell] === "O") {
      svg.append(element("circle", { class: "mark-o", cx, cy, r }));
    } else if (values && values[String(cell)] !== undefined) {
      const label = element("text", { x: cx, y: cy + 5, class: String(cell) === best ? "q best" : "q" });
      label.textContent = values[String(cell)].toFixed(2);
      svg.append(label);
    }
  }
  container.replaceChildren(svg);
}

export const seatNames = ["X", "O"];
