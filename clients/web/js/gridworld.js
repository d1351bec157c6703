// The robot-football page: asks the server for a recorded Q-learning run
// (computed by the C++ learner) and plays it back step by step or at speed, so a
// student sees the robot explore at random, the values spread back from the ball,
// and at last the straight walk.
import { Replay } from "./gridworld-replay.js";
import { drawField, drawTables, drawPlot } from "./gridworld-view.js";

const $ = (id) => document.getElementById(id);
let trace = null;
let replay = null;
let errors = [];  // max |Q - Q*| after each episode
let timer = null;
let showEpisode = null;

function query() {
  const params = new URLSearchParams();
  for (const name of ["episodes", "seed", "start", "ball", "slip", "alpha", "omega", "gamma"]) {
    const value = $(name).value.trim();
    if (value !== "") params.set(name, value);
  }
  const cliffs = $("cliffs").value.replace(/\s+/g, "");
  if (cliffs !== "") params.set("cliffs", cliffs);
  return params.toString();
}

// One pass over the whole run for the error plot; the replay then starts afresh.
function errorsPerEpisode(run) {
  const scratch = new Replay(run);
  return run.episodes.map((_, e) => {
    scratch.seek(e, scratch.length(e));
    return scratch.errorToOptimum();
  });
}

function draw() {
  if (!replay) return;
  const e = replay.episode, ep = trace.episodes[e];
  drawField($("field"), trace, replay);
  drawTables($("tables"), trace, replay);
  drawPlot($("plot-length"), trace.episodes.map((x) => x.actions.length), e, { label: "Episode length", log: true });
  drawPlot($("plot-error"), errors, e, { label: "Error to Q*" });
  const done = replay.step === replay.length();
  const last = done && replay.step > 0 ? ep.actions[replay.step - 1] : null;
  $("status").textContent =
    `Episode ${e + 1} of ${trace.episodes.length}, step ${replay.step} of ${ep.actions.length}` +
    ` (ε ${ep.epsilon.toFixed(2)}); robot on ${trace.game.fields[replay.robot()]}` +
    (done ? (ep.return > 0 && trace.game.actions[last] === "KICK" ? " — goal!" : ` — episode over, return ${ep.return}`) : "") +
    `; max |Q − Q*| = ${replay.errorToOptimum().toFixed(3)}`;
  $("status").dataset.episode = e + 1;
  $("status").dataset.step = replay.step;
  $("episode-slider").value = e + 1;
}

function stop() {
  if (timer !== null) clearInterval(timer);
  timer = null;
  $("play").textContent = "▶ Play";
}

function play() {
  if (timer !== null) return stop();
  const speed = $("speed").value;
  $("play").textContent = "⏸ Pause";
  const tick = () => {
    if (replay.atEnd()) return stop();
    if (speed === "episode") replay.finishEpisode(); else replay.forward();
    draw();
  };
  timer = setInterval(tick, speed === "episode" ? 150 : 1000 / Number(speed));
}

async function train(event) {
  event.preventDefault();
  stop();
  $("error").hidden = true;
  $("train").disabled = true;
  $("status").textContent = "Training…";
  try {
    // A player's token (the lobby's, kept by protocol.js) lets a longer run through
    // (docs/protocol.md, "Transport").
    const token = localStorage.getItem("tabula.token");
    const response = await fetch(`/api/gridworld/trace?${query()}`,
      token ? { headers: { Authorization: `Bearer ${token}` } } : {});
    const text = await response.text();
    if (!response.ok) throw new Error(text.trim());
    trace = JSON.parse(text);
    replay = new Replay(trace);
    errors = errorsPerEpisode(trace);
    for (const id of ["reset", "step", "next-episode", "play", "end", "episode-slider"]) $(id).disabled = false;
    $("episode-slider").max = trace.episodes.length;
    if (showEpisode !== null) {  // a link's episode=N: the table after episode N
      const e = Math.min(showEpisode, trace.episodes.length) - 1;
      replay.seek(e, replay.length(e));
      showEpisode = null;
    }
    draw();
  } catch (error) {
    $("error").textContent = error.message;
    $("error").hidden = false;
    $("status").textContent = "No run.";
  } finally {
    $("train").disabled = false;
  }
}

$("settings").addEventListener("submit", train);
// A link can fill in the form and start the run: gridworld.html?slip=0.2&run
const linked = new URLSearchParams(location.search);
for (const [name, value] of linked) if ($(name) && name !== "run") $(name).value = value;
if (Number(linked.get("episode")) >= 1) showEpisode = Number(linked.get("episode"));
if (linked.has("run")) $("settings").requestSubmit();
$("reset").addEventListener("click", () => { stop(); replay.reset(); draw(); });
$("step").addEventListener("click", () => { stop(); replay.forward(); draw(); });
$("next-episode").addEventListener("click", () => { stop(); replay.finishEpisode(); draw(); });
$("end").addEventListener("click", () => {
  stop();
  replay.seek(trace.episodes.length - 1, replay.length(trace.episodes.length - 1));
  draw();
});
$("play").addEventListener("click", play);
$("speed").addEventListener("change", () => { if (timer !== null) { stop(); play(); } });
$("episode-slider").addEventListener("input", (event) => {
  stop();
  replay.seek(Number(event.target.value) - 1, 0);
  draw();
});
