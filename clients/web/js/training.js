// The training page: every learned model of the server (GET /api/models) with
// its learning curve, checkpoint by checkpoint. A Q-table: the mean outcome of
// its self-play games and their length, its exploration rate, and the size of
// its table. A value model (n-tuple network): each kept checkpoint's score in
// its matches against the fixed opponents (random, alpha-beta at depths 2 and
// 4), its self-play games' length, and its number of weights.
import { linePlot } from "./plot.js";
import { gameTitle } from "./words.js";

const $ = (id) => document.getElementById(id);

function showError(error) {
  $("error").textContent = error ? error.message ?? String(error) : "";
  $("error").hidden = !error;
}

// Every checkpoint of every run of the model, in order.
const checkpoints = (model) => model.runs.flatMap((run) => run.metrics ?? []);
const series = (points, label, value) => ({ label, points: points.filter((m) => Number.isFinite(value(m))).map((m) => [m.episodes, value(m)]) });

// A value model's card body: the matches of its checkpoints, and its games' length.
function valueFigures(model) {
  const kept = model.checkpoints ?? [];
  const opponents = [...new Set(kept.flatMap((c) => Object.keys(c.evaluation?.vs ?? {})))];
  const results = document.createElement("figure");
  results.className = "curve";
  results.dataset.curve = "matches";
  linePlot(results, {
    label: `${model.name}: score against the fixed opponents`, xLabel: "games trained", yRange: [0, 1],
    series: opponents.map((name) => ({
      label: `score vs ${name}`,
      points: kept.filter((c) => Number.isFinite(c.evaluation?.vs?.[name]?.score)).map((c) => [c.games, c.evaluation.vs[name].score]),
    })),
  });
  const length = document.createElement("figure");
  length.className = "curve";
  length.dataset.curve = "length";
  const metrics = checkpoints(model);
  linePlot(length, {
    label: `${model.name}: game length`, xLabel: "games trained",
    series: [{ label: "mean self-play game length (plies)", points: metrics.filter((m) => m.mean_plies > 0).map((m) => [m.games, m.mean_plies]) }],
  });
  return [results, length];
}

// The rated ladder a shipped model comes with: its checkpoints and alpha-beta
// in one tournament (scripts/ship_model): ratings with their 95% errors, and
// the rating drawn against the games each checkpoint had trained.
function ladderFigures(model) {
  const ladder = model.ladder;
  if (!ladder?.standings?.length) return [];
  const trained = (name) => {
    const games = name.startsWith(`${model.name}-`) ? Number(name.slice(model.name.length + 1)) : NaN;
    return Number.isFinite(games) ? games : null;
  };
  const rated = document.createElement("figure");
  rated.className = "curve";
  rated.dataset.curve = "ladder";
  const points = ladder.standings.filter((row) => trained(row.name) !== null)
    .map((row) => [trained(row.name), row.rating]).sort((a, b) => a[0] - b[0]);
  // The other entrants (alpha-beta with the material evaluation) as level lines.
  const last = points.length ? points[points.length - 1][0] : 1;
  const others = ladder.standings.filter((row) => trained(row.name) === null)
    .map((row) => ({ label: row.name, points: [[0, row.rating], [last, row.rating]] }));
  linePlot(rated, { label: `${model.name}: rating by games trained`, xLabel: "games trained",
    series: [{ label: "Elo in the ladder tournament", points }, ...others] });
  const table = document.createElement("table");
  table.className = "table ladder";
  table.innerHTML = "<caption></caption><thead><tr><th>entrant</th><th>games trained</th><th>rating (95%)</th>" +
    "<th>W</th><th>D</th><th>L</th></tr></thead><tbody></tbody>";
  table.querySelector("caption").textContent = `The learning ladder: ${ladder.games} games in one tournament`;
  for (const row of ladder.standings) {
    const tr = document.createElement("tr");
    const games = trained(row.name);
    const sign = row.rating >= 0 ? "+" : "−";
    for (const text of [row.name, games === null ? "—" : games.toLocaleString("en"),
      `${sign}${Math.abs(Math.round(row.rating))} ± ${Math.round(row.rating_error)}`, row.wins, row.draws, row.losses]) {
      const td = document.createElement("td");
      td.textContent = String(text);
      tr.append(td);
    }
    table.tBodies[0].append(tr);
  }
  const how = document.createElement("p");
  how.className = "note ladder-how";
  const command = document.createElement("code");
  command.textContent = ladder.command ?? "";
  how.append("Measured with ", command, ladder.machine ? ` (${ladder.machine}).` : ".");
  const box = document.createElement("div");
  box.className = "ladder-box";
  box.append(table, how);
  return [rated, box];
}

function modelCard(model) {
  const card = document.createElement("article");
  card.className = "model";
  card.dataset.model = model.name;
  const title = document.createElement("h3");
  title.textContent = `${model.name} — ${gameTitle(model.game)}`;
  const facts = document.createElement("p");
  facts.className = "note";
  const runs = model.runs.length;
  const value = model.learner === "ntuple";
  facts.textContent = `${model.episodes.toLocaleString("en")} games trained in ${runs} run${runs === 1 ? "" : "s"}; ` +
    (value ? `a learned evaluation of ${model.entries.toLocaleString("en")} weights, ${(model.checkpoints ?? []).length} checkpoints kept; `
      : `table: ${model.states.toLocaleString("en")} positions, ${model.entries.toLocaleString("en")} (position, move) values; `) +
    `last trained ${model.updated_at}.`;
  card.dataset.learner = value ? "ntuple" : "table";
  if (value) {
    const figures = document.createElement("div");
    figures.className = "curves";
    figures.append(...valueFigures(model), ...ladderFigures(model));
    card.append(title, facts, figures);
    return card;
  }
  const points = checkpoints(model);
  const outcome = document.createElement("figure");
  outcome.className = "curve";
  outcome.dataset.curve = "outcome";
  linePlot(outcome, {
    label: `${model.name}: learning curve`, xLabel: "games trained", yRange: [-1, 1],
    series: [series(points, "mean outcome (first player)", (m) => m.mean_outcome), series(points, "exploration ε", (m) => m.epsilon)],
  });
  const size = document.createElement("figure");
  size.className = "curve";
  size.dataset.curve = "size";
  linePlot(size, {
    label: `${model.name}: table size`, xLabel: "games trained",
    series: [series(points, "positions in the table", (m) => m.states), series(points, "mean game length (plies)", (m) => m.mean_episode_length)],
  });
  const figures = document.createElement("div");
  figures.className = "curves";
  figures.append(outcome, size);
  card.append(title, facts, figures);
  return card;
}

async function refresh() {
  try {
    const response = await fetch("/api/models");
    if (!response.ok) throw new Error(`GET /api/models: ${response.status} ${(await response.text()).trim()}`);
    const { models } = await response.json();
    $("models").replaceChildren(...(models.length ? models.map(modelCard)
      : [Object.assign(document.createElement("p"), { className: "note", textContent: "The server has no learned models (it plays by search)." })]));
    $("models").dataset.count = String(models.length);
    showError(null);
  } catch (error) {
    showError(error);
  }
}

refresh();
setInterval(refresh, 10000);
