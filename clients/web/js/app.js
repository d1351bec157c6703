// The first page: tic-tac-toe against the server's AI. State lives in `game`;
// every "state" frame from the server redraws the board, so the page shows
// exactly what the server says (it never applies moves itself).
import { Connection } from "./protocol.js";
import { boardFor } from "./boards/index.js";

const $ = (id) => document.getElementById(id);
const connection = new Connection();
let game = null;  // { id, name, you, state }
let values = null;  // last analysis for the shown position

function setConnection(state, text) {
  $("connection").dataset.state = state;
  $("connection").textContent = text;
}

function describe(state, you) {
  const board = boardFor(state.game);
  if (state.status === "ongoing") {
    if (state.players.includes(null)) return "Waiting for an opponent…";
    return state.to_move === you ? `Your move (${board.seatNames[you]}).` : "The AI is thinking…";
  }
  if (state.status === "draw") return "Draw.";
  return state.winner === you ? "You win!" : "You lose.";
}

async function refreshValues() {
  values = null;
  const state = game?.state;
  if (!$("show-values").checked || !state || state.status !== "ongoing" || state.to_move !== game.you) return;
  try {
    const analysis = await connection.analyze(state.game, state.position);
    if (game?.state === state) values = analysis;
  } catch { values = null; }
}

function draw() {
  if (!game) return;
  const { state, you } = game;
  const board = boardFor(state.game);
  const myTurn = state.status === "ongoing" && state.to_move === you && !state.players.includes(null);
  board.render($("board"), state, {
    interactive: myTurn,
    onMove: play,
    values: values?.q ?? null,
    best: values?.best ?? null,
  });
  $("status").textContent = describe(state, you);
  $("board").dataset.status = state.status;
  $("board").dataset.toMove = state.to_move ?? "";
  const result = $("result");
  result.hidden = state.status === "ongoing";
  result.textContent = state.status === "ongoing" ? "" : describe(state, you);
  result.dataset.outcome = state.status === "draw" ? "draw" : state.status === "win" ? (state.winner === you ? "win" : "loss") : "";
  $("ai-note").textContent = state.ai ? `AI played from ${state.ai.source === "q_table" ? "its learned Q-table" : "search"} (${state.ai.agent}).` : "";
  $("moves").replaceChildren(...state.moves.map((move) => {
    const item = document.createElement("li");
    item.textContent = move;
    return item;
  }));
}

async function show(state) {
  if (!game || state.game_id !== game.id) return;
  game.state = state;
  draw();
  await refreshValues();
  draw();
}

async function play(move) {
  try {
    await connection.move(game.id, move);
  } catch (error) {
    $("status").textContent = error.message;
  }
}

async function newGame() {
  $("new-game").disabled = true;
  try {
    const started = await connection.newGame($("game").value, { opponent: "ai", side: $("side").value });
    game = { id: started.game_id, name: started.game, you: started.you, state: started.state };
    await show(started.state);
  } catch (error) {
    $("status").textContent = error.message;
  } finally {
    $("new-game").disabled = false;
  }
}

connection.on("state", (state) => { show(state); });
connection.on("game_started", (started) => {
  // A resumed game after a reconnect: pick it up if nothing else is shown.
  if (started.resumed && !game) {
    game = { id: started.game_id, name: started.game, you: started.you, state: started.state };
    show(started.state);
  }
});
connection.on("close", ({ reason }) => {
  setConnection("closed", reason ? `disconnected (${reason})` : "disconnected");
  $("new-game").disabled = true;
});

$("new-game").addEventListener("click", newGame);
$("show-values").addEventListener("change", async () => { await refreshValues(); draw(); });

try {
  await connection.open();
  const welcome = await connection.hello("browser");
  setConnection("open", `connected as ${welcome.player}`);
  $("new-game").disabled = false;
} catch (error) {
  setConnection("closed", error.message);
}
