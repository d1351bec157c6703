// The training page: every learned model of the server (GET /api/models) with
// its learning curve, checkpoint by checkpoint: the mean outcome of its
// self-play games and their length, its exploration rate, and the size of its
// table.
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

function modelCard(model) {
  const card = document.createElement("article");
  card.className = "model";
  card.dataset.model = model.name;
  const title = document.createElement("h3");
  title.textContent = `${model.name} — ${gameTitle(model.game)}`;
  const facts = document.createElement("p");
  facts.className = "note";
  const runs = model.runs.length;
  facts.textContent = `${model.episodes.toLocaleString("en")} games trained in ${runs} run${runs === 1 ? "" : "s"}; ` +
    `table: ${model.states.toLocaleString("en")} positions, ${model.entries.toLocaleString("en")} (position, move) values; ` +
    `last trained ${model.updated_at}.`;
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
