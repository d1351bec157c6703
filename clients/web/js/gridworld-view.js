// SVG drawings of the grid world: the field with the robot, its trail and the
// greedy arrows; the field once per action with Q-values as colours and numbers
// (as the lesson draws the Q-table); and line plots over episodes.
const NS = "http://www.w3.org/2000/svg";
const CELL = 48;
const ARROWS = ["↑", "↓", "←", "→", "K"];

const fieldIndex = (game, name) => game.fields.indexOf(name);
const rowOf = (game, cell) => Math.floor(cell / game.cols);
const colOf = (game, cell) => cell % game.cols;

// A Q-value as a colour: white at 0, greener towards +10, redder towards -10.
export function qColour(q) {
  const t = Math.min(1, Math.abs(q) / 10);
  return q >= 0 ? `hsl(140, 55%, ${100 - 50 * t}%)` : `hsl(0, 70%, ${100 - 42 * t}%)`;
}

function svg(width, height, body, label) {
  return `<svg xmlns="${NS}" viewBox="0 0 ${width} ${height}" role="img" aria-label="${label}">${body}</svg>`;
}

// Column numbers above, row letters at the left, `cellBody(cell, x, y)` per field.
function grid(game, cellBody, label) {
  const margin = 18;
  let body = "";
  for (let c = 0; c < game.cols; c++) {
    body += `<text class="axis" x="${margin + c * CELL + CELL / 2}" y="13">${c + 1}</text>`;
  }
  for (let r = 0; r < game.rows; r++) {
    body += `<text class="axis" x="8" y="${margin + r * CELL + CELL / 2 + 4}">${String.fromCharCode(65 + r)}</text>`;
  }
  for (let cell = 0; cell < game.rows * game.cols; cell++) {
    const x = margin + colOf(game, cell) * CELL, y = margin + rowOf(game, cell) * CELL;
    body += `<g data-field="${game.fields[cell]}">${cellBody(cell, x, y)}</g>`;
  }
  return svg(margin + game.cols * CELL + 2, margin + game.rows * CELL + 2, body, label);
}

// The field: grass, cliffs, the ball, greedy arrows, this episode's trail, the robot.
export function drawField(container, trace, replay) {
  const { game } = trace;
  const ball = fieldIndex(game, game.ball);
  const cliffs = new Set(game.cliffs.map((name) => fieldIndex(game, name)));
  const centre = (cell) => [18 + colOf(game, cell) * CELL + CELL / 2, 18 + rowOf(game, cell) * CELL + CELL / 2];
  const svgText = grid(game, (cell, x, y) => {
    let body = `<rect class="${cliffs.has(cell) ? "cliff" : "grass"}" x="${x}" y="${y}" width="${CELL}" height="${CELL}"/>`;
    if (cell === ball) body += `<circle class="ball" cx="${x + CELL / 2}" cy="${y + CELL / 2}" r="9"/>`;
    const action = cliffs.has(cell) ? null : replay.greedy(cell);
    if (action !== null) {
      body += `<text class="arrow" data-action="${game.actions[action]}" x="${x + CELL - 10}" y="${y + 15}">${ARROWS[action]}</text>`;
    }
    return body;
  }, "The field");
  const points = replay.trail().map((cell) => centre(cell).join(",")).join(" ");
  const [rx, ry] = centre(replay.robot());
  const overlay = `<polyline class="trail" points="${points}"/>` +
    `<circle id="robot" class="robot" cx="${rx}" cy="${ry}" r="13" data-field="${game.fields[replay.robot()]}"/>` +
    `<text class="robot-label" x="${rx}" y="${ry + 5}">R</text>`;
  container.innerHTML = svgText.replace("</svg>", overlay + "</svg>");
}

// One small field per action; each field's Q(s, action) as colour and number.
export function drawTables(container, trace, replay) {
  const { game } = trace;
  const cliffs = new Set(game.cliffs.map((name) => fieldIndex(game, name)));
  container.innerHTML = game.actions.map((action, a) => {
    const table = grid(game, (cell, x, y) => {
      if (cliffs.has(cell)) return `<rect class="cliff" x="${x}" y="${y}" width="${CELL}" height="${CELL}"/>`;
      const q = replay.q[cell][a];
      const best = replay.greedy(cell) === a;
      return `<rect class="q-cell" x="${x}" y="${y}" width="${CELL}" height="${CELL}" fill="${qColour(q)}"/>` +
        `<text class="q-value${best ? " best" : ""}" x="${x + CELL / 2}" y="${y + CELL / 2 + 4}" data-q="${q}">${q === 0 ? "0" : q.toFixed(2)}</text>`;
    }, `Q-values of ${action}`);
    return `<figure class="q-table" data-action="${action}"><figcaption>Q(s, ${action})</figcaption>${table}</figure>`;
  }).join("");
}

// A line over episodes with a marker at `current`; `log` for a logarithmic axis.
export function drawPlot(container, values, current, { label, log = false, reference = null }) {
  const width = 420, height = 150, left = 44, bottom = 22, top = 8;
  const finite = values.filter((v) => Number.isFinite(v) && (!log || v > 0));
  let low = log ? Math.max(1, Math.min(...finite)) : 0;
  let high = Math.max(...finite, reference ?? 0, log ? 2 : 1e-9);
  if (log && high <= low) high = low * 2;
  const scale = (v) => (log ? Math.log(Math.max(v, low)) : v);
  const y = (v) => top + (height - top - bottom) * (1 - (scale(v) - scale(low)) / (scale(high) - scale(low) || 1));
  const x = (i) => left + (width - left - 6) * (values.length > 1 ? i / (values.length - 1) : 0);
  const points = values.map((v, i) => `${x(i).toFixed(1)},${y(v).toFixed(1)}`).join(" ");
  const ticks = [low, high].map((v) => `<text class="axis" x="${left - 4}" y="${y(v) + 4}" text-anchor="end">${Number(v.toPrecision(3))}</text>`).join("");
  const marker = `<line class="marker" x1="${x(current)}" x2="${x(current)}" y1="${top}" y2="${height - bottom}"/>`;
  const ref = reference === null ? "" : `<line class="reference" x1="${left}" x2="${width - 6}" y1="${y(reference)}" y2="${y(reference)}"/>`;
  container.innerHTML = svg(width, height,
    `<line class="frame" x1="${left}" y1="${height - bottom}" x2="${width - 6}" y2="${height - bottom}"/>` +
    `<line class="frame" x1="${left}" y1="${top}" x2="${left}" y2="${height - bottom}"/>` + ticks + ref +
    `<polyline class="series" points="${points}" data-points="${values.length}"/>` + marker +
    `<text class="axis" x="${width - 6}" y="${height - 6}" text-anchor="end">episode ${current + 1} of ${values.length}</text>`,
    label);
}
