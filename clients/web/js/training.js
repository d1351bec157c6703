// The training page: every learned model of the server (GET /api/models) with
// its learning curve, checkpoint by checkpoint. A Q-table: the mean outcome of
// its self-play games and their length, its exploration rate, and the size of
// its table. A value model (n-tuple network): each kept checkpoint's score in
// its matches against the fixed opponents (random, alpha-beta at depths 2 and
// 4), its self-play games' length, and its number of weights.
//
// Above them, the trainings running now, pushed by the server (subscribe
// "training", docs/protocol.md): each run's games, games per second, workers,
// weights version and its learning curve, redrawn at every message. The list
// of models below is read again when a running training saves a checkpoint or
// ends, not on a timer.
import { linePlot } from "./plot.js";
import { Connection } from "./protocol.js";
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

// ---------------------------------------------------------------------------
// Live: the trainings running now.

const number = (n) => Math.round(n).toLocaleString("en");
const STATUS = { running: "running", stalled: "stalled: its trainer has not reported for 10 s", finished: "finished", interrupted: "interrupted" };

function liveCurve(run) {
  const figure = document.createElement("figure");
  figure.className = "curve";
  figure.dataset.curve = "live";
  if (run.learner === "ntuple") {
    const opponents = [...new Set(run.curve.flatMap((p) => Object.keys(p.vs ?? {})))];
    linePlot(figure, {
      label: `${run.model}: score against the fixed opponents, live`, xLabel: "games trained", yRange: [0, 1], xMax: run.target,
      series: opponents.map((name) => ({
        label: `score vs ${name}`,
        points: run.curve.filter((p) => Number.isFinite(p.vs?.[name])).map((p) => [p.games, p.vs[name]]),
      })),
    });
  } else {
    linePlot(figure, {
      label: `${run.model}: learning curve, live`, xLabel: "games trained", yRange: [-1, 1], xMax: run.target,
      series: [
        { label: "mean outcome (first player)", points: run.curve.filter((p) => Number.isFinite(p.mean_outcome)).map((p) => [p.games, p.mean_outcome]) },
        { label: "exploration ε", points: run.curve.filter((p) => Number.isFinite(p.epsilon)).map((p) => [p.games, p.epsilon]) },
      ],
    });
  }
  return figure;
}

function liveCard(run) {
  const card = document.createElement("article");
  card.className = "live-run";
  Object.assign(card.dataset, {
    model: run.model, status: run.status, mode: run.mode, games: String(run.games),
    gamesPerSecond: String(run.games_per_second), workers: String(run.workers), version: String(run.weights_version),
    points: String(run.curve.length),
  });
  const title = document.createElement("h3");
  const how = run.mode === "distributed" ? "a learner and its workers" : "one process";
  title.textContent = `${run.model} — ${gameTitle(run.game)}, ${how}: ${STATUS[run.status] ?? run.status}`;
  const figures = document.createElement("dl");
  figures.className = "live-figures";
  const figure = (name, value, key) => {
    const dt = Object.assign(document.createElement("dt"), { textContent: name });
    const dd = Object.assign(document.createElement("dd"), { textContent: value });
    dd.dataset.figure = key;
    figures.append(dt, dd);
  };
  figure("games", `${number(run.games)} of ${number(run.target)}`, "games");
  figure("games per second", run.status === "running" ? number(run.games_per_second) : "—", "rate");
  if (run.mode === "distributed") figure("workers connected", String(run.workers), "workers");
  figure("weights version", `${number(run.weights_version)} games`, "version");
  figure("started", new Date(run.started_at).toLocaleTimeString(), "started");
  const bar = document.createElement("progress");
  bar.max = Math.max(1, run.target);
  bar.value = Math.min(run.games, bar.max);
  const curves = document.createElement("div");
  curves.className = "curves";
  curves.append(liveCurve(run));
  card.append(title, figures, bar, curves);
  return card;
}

// What, once changed, makes the model list worth reading again.
let listedKey = "";
function drawLive(runs) {
  $("live-runs").replaceChildren(...(runs.length ? runs.map(liveCard)
    : [Object.assign(document.createElement("p"), { className: "note", textContent: "No training is running on this server's database." })]));
  $("live-runs").dataset.count = String(runs.length);
  $("live-runs").dataset.messages = String(Number($("live-runs").dataset.messages ?? 0) + 1);
  const key = runs.map((r) => `${r.model}:${r.status}:${r.weights_version}:${r.curve.length}`).join();
  if (key !== listedKey) {
    if (listedKey !== "") refresh();
    listedKey = key;
  }
}

const connection = new Connection();
connection.on("training", ({ runs }) => drawLive(runs));
connection.on("open", () => { $("connection").dataset.state = "open"; $("connection").textContent = "live"; });
connection.on("close", () => { $("connection").dataset.state = "closed"; $("connection").textContent = "disconnected, reconnecting…"; });
connection.on("ready", async () => {
  try {
    await connection.subscribe({ training: true });
  } catch (error) {
    showError(error);
  }
});
connection.keepOpen();
refresh();
