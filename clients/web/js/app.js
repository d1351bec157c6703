// The play page: the lobby (new games against the AI or a friend, open games to
// join, running games to watch), the join view of a shared link, and the game
// view (game-view.js). Addresses: /?game=ID (a game you play), /?join=ID (the
// link that opens the other seat), /?watch=ID (a spectator).
//
// The page keeps no game state of its own: the server's `game_started` and
// `state` frames are what it draws. After a server restart the connection comes
// back by itself (protocol.js) and the page picks up where it was.
import { Connection } from "./protocol.js";
import { LobbyFeed } from "./lobby-feed.js";
import { GameView } from "./game-view.js";
import { gameTitle, seatNames, seatLabel } from "./words.js";

const $ = (id) => document.getElementById(id);
const connection = new Connection();
const myGames = new Map();  // game id -> {game, you, state}: unfinished games this player sits in
let route = null;           // {view: "lobby"|"game"|"join"|"watch", id}
let firstReady = true;
let lastList = [];

const view = new GameView(connection, {
  onNewGame: (settings) => startGame(settings),
  onError: (error) => showError(error),
});

function showError(error) {
  const box = $("error");
  box.textContent = error ? (error.message ?? String(error)) : "";
  box.hidden = !error;
}

function setConnection(state, text) {
  $("connection").dataset.state = state;
  $("connection").textContent = text;
}

function identityName() {
  const name = $("name").value.trim() || "guest";
  localStorage.setItem("tabula.name", name);
  return name;
}

function showIdentity() {
  const welcome = connection.welcome;
  $("identity").textContent = welcome ? `You play as ${welcome.name} (${welcome.player}).` : "";
  $("name-field").hidden = Connection.hasToken();
  $("join-name-field").hidden = Connection.hasToken();
}

// --- Addresses --------------------------------------------------------------

function parseRoute() {
  const params = new URLSearchParams(location.search);
  for (const view of ["game", "join", "watch"]) {
    if (params.get(view)) return { view, id: params.get(view) };
  }
  return { view: "lobby", id: null };
}

function navigate(url, replace = false) {
  if (replace) history.replaceState(null, "", url); else history.pushState(null, "", url);
  return applyRoute();
}

function showSection(name) {
  $("lobby-view").hidden = name !== "lobby";
  $("join-view").hidden = name !== "join";
  $("game-view").hidden = name !== "game";
}

async function applyRoute() {
  route = parseRoute();
  showError(null);
  if (!connection.connected) return;  // the next "ready" applies it
  try {
    if (route.view === "lobby") {
      view.close();
      showSection("lobby");
      document.title = "Tabula";
    } else if (route.view === "game" && myGames.has(route.id)) {
      const mine = myGames.get(route.id);
      view.open({ id: route.id, you: mine.you, state: mine.state, settings: mine.settings });
      showSection("game");
    } else if (route.view === "join") {
      await showJoin(route.id);
    } else {  // watch, or a game of someone else (or over): as a spectator
      const state = await connection.watch(route.id);
      view.open({ id: route.id, you: null, state });
      showSection("game");
    }
  } catch (error) {
    showError(error);
  }
}

// --- Joining by a shared link ----------------------------------------------

async function showJoin(id) {
  if (myGames.has(id)) return navigate(`/?game=${id}`, true);
  const state = await connection.watch(id);
  const open = state.players.indexOf(null);
  if (state.status !== "ongoing" || open < 0) {
    view.open({ id, you: null, state });
    showSection("game");
    view.notice(state.status !== "ongoing" ? "This game is over." : "Both seats are taken: you are watching.");
    return;
  }
  const names = seatNames(state.game);
  $("join-summary").textContent =
    `${gameTitle(state.game)}: ${seatLabel(state, 1 - open)} is waiting for an opponent. You would play ${names[open]}.`;
  $("join-button").textContent = `Take the seat (${names[open]})`;
  showSection("join");
  showIdentity();
}

$("join-form").addEventListener("submit", async (event) => {
  event.preventDefault();
  const id = route?.id;
  $("join-button").disabled = true;
  try {
    localStorage.setItem("tabula.name", $("join-name").value.trim() || "guest");
    await connection.ensureHello($("join-name").value.trim() || "guest");
    const started = await connection.join(id);
    remember(started, { game: started.game, opponent: "human" });
    await navigate(`/?game=${id}`, true);
  } catch (error) {
    showError(error);
  } finally {
    $("join-button").disabled = false;
  }
});

// --- Games ------------------------------------------------------------------

function remember(started, settings) {
  const known = myGames.get(started.game_id);
  myGames.set(started.game_id, {
    game: started.game, you: started.you, state: started.state,
    settings: settings ?? known?.settings ?? null,
  });
  renderMyGames();
}

async function startGame(settings) {
  showError(null);
  try {
    await connection.ensureHello(connection.helloName ?? identityName());
    showIdentity();
    const started = await connection.newGame(settings.game, settings);
    remember(started, settings);
    await navigate(`/?game=${started.game_id}`);
  } catch (error) {
    showError(error);
  }
}

connection.on("game_started", (started) => {
  remember(started);
  if (view.id === started.game_id) view.seat(started.you, started.state);
});

connection.on("state", (state) => {
  const mine = myGames.get(state.game_id);
  if (mine) {
    mine.state = state;
    if (state.status !== "ongoing") myGames.delete(state.game_id);
    renderMyGames();
  }
  if (view.id === state.game_id) view.show(state);
});

// --- The lobby --------------------------------------------------------------

function gameLink(id, kind) {
  const a = document.createElement("a");
  a.href = `/?${kind}=${id}`;
  a.dataset.route = "";
  a.textContent = { game: "resume", join: "join", watch: "watch" }[kind];
  return a;
}

function summaryText(summary) {
  const names = seatNames(summary.game);
  const seats = summary.players.map((name, seat) => `${names[seat]} ${name ?? "(open)"}`).join(" vs ");
  return `${gameTitle(summary.game)}: ${seats}, ${summary.moves} move${summary.moves === 1 ? "" : "s"} `;
}

function fillList(list, items) {
  list.replaceChildren(...(items.length ? items : [Object.assign(document.createElement("li"), { className: "empty", textContent: "none" })]));
}

function renderLists(games) {
  lastList = games;
  const item = (summary, links) => {
    const li = document.createElement("li");
    li.dataset.gameId = summary.game_id;
    li.dataset.game = summary.game;
    li.append(summaryText(summary), ...links.flatMap((link, i) => (i ? [" · ", link] : [link])));
    return li;
  };
  fillList($("open-games"), games.filter((g) => g.status === "open").map((g) =>
    item(g, myGames.has(g.game_id) ? [gameLink(g.game_id, "game")] : [gameLink(g.game_id, "join"), gameLink(g.game_id, "watch")])));
  fillList($("running-games"), games.filter((g) => g.status !== "open").map((g) =>
    item(g, myGames.has(g.game_id) ? [gameLink(g.game_id, "game"), gameLink(g.game_id, "watch")] : [gameLink(g.game_id, "watch")])));
}

function renderMyGames() {
  const items = [...myGames.entries()].map(([id, { state }]) => {
    const li = document.createElement("li");
    li.dataset.gameId = id;
    li.append(`${gameTitle(state.game)}: ${state.players.map((p, seat) => `${seatNames(state.game)[seat]} ${p ?? "(open)"}`).join(" vs ")}, ${state.moves.length} moves `, gameLink(id, "game"));
    return li;
  });
  $("my-games-box").hidden = items.length === 0;
  $("my-games").replaceChildren(...items);
  renderLists(lastList);
}

const feed = new LobbyFeed(connection, renderLists, showError);

let models = [];  // GET /api/models: the learned models the AI can play with

function updateSides() {
  const game = $("game").value;
  const names = seatNames(game);
  $("side").options[0].textContent = `first (${names[0]})`;
  $("side").options[1].textContent = `second (${names[1]})`;
  $("model-field").hidden = $("opponent").value !== "ai";
  // A value model keeps its checkpoints: each is a strength level, from
  // "after N games" to the newest (the model's own name).
  const option = (value, textContent) => Object.assign(document.createElement("option"), { value, textContent });
  $("models").replaceChildren(...models.filter((m) => m.game === game).flatMap((m) => [
    option(m.name, `${m.episodes} games trained${m.checkpoints?.length ? " (the newest)" : ""}`),
    ...(m.checkpoints ?? []).filter((c) => c.games !== m.episodes).reverse()
      .map((c) => option(`${m.name}@${c.games}`, c.games === 0 ? "untrained (0 games)" : `after ${c.games} games`)),
  ]));
}

async function loadModels() {
  try {
    const response = await fetch("/api/models");
    if (!response.ok) throw new Error(`GET /api/models: ${response.status} ${(await response.text()).trim()}`);
    models = (await response.json()).models;
  } catch (error) {
    showError(error);  // the model field still takes a name
  }
  updateSides();
}

async function loadGames() {
  // The descriptions of the games the server hosts (documented HTTP).
  try {
    const response = await fetch("/api/games");
    if (!response.ok) throw new Error(`GET /api/games: ${response.status}`);
    const { games } = await response.json();
    const select = $("game");
    const chosen = select.value;
    select.replaceChildren(...games.map(({ name, description }) =>
      Object.assign(document.createElement("option"), { value: name, textContent: gameTitle(name), title: description })));
    if (games.some((g) => g.name === chosen)) select.value = chosen;
    updateSides();
  } catch (error) {
    showError(error);
  }
}

$("game").addEventListener("change", updateSides);
$("opponent").addEventListener("change", updateSides);
$("new-game-form").addEventListener("submit", (event) => {
  event.preventDefault();
  startGame({ game: $("game").value, opponent: $("opponent").value, side: $("side").value,
    model: $("opponent").value === "ai" ? $("model").value.trim() : "", position: $("position").value.trim() });
});

document.addEventListener("click", (event) => {
  const link = event.target.closest?.("a[data-route]");
  if (!link || event.ctrlKey || event.metaKey || event.shiftKey || event.button !== 0) return;
  event.preventDefault();
  navigate(link.getAttribute("href"));
});
window.addEventListener("popstate", () => applyRoute());

// --- The connection ---------------------------------------------------------

connection.on("open", () => setConnection("open", "connected"));
connection.on("close", ({ code, reason }) => {
  myGames.clear();  // the server says again which games are ours when we are back
  setConnection("closed", `disconnected${reason ? ` (${reason})` : code === 1006 ? " (the server went away)" : ""}, reconnecting…`);
  $("new-game").disabled = true;
});
connection.on("retrying", ({ delay }) => {
  if ($("connection").dataset.state !== "closed") setConnection("closed", `cannot reach the server, retrying in ${(delay / 1000).toFixed(1)} s…`);
});
connection.on("failure", (error) => showError(error));
connection.on("server_error", (error) => showError(error));
connection.on("ready", async () => {
  setConnection("open", connection.welcome ? `connected as ${connection.welcome.name}` : "connected");
  showIdentity();
  $("new-game").disabled = false;
  try {
    // Its reply comes after the game_started frames of a resumed player.
    await feed.follow();
    $("feed-note").textContent = feed.mode === "push" ? "Updated live." : "Updated every 2 seconds.";
  } catch (error) {
    showError(error);
  }
  if (firstReady) {
    firstReady = false;
    await applyRoute();
  } else if (view.id) {
    // Back after a disconnection: a resumed game came with its game_started;
    // the shown game is watched again on the new connection either way (a game
    // watched, or over meanwhile, has no game_started).
    try {
      view.show(await connection.watch(view.id));
      view.notice("Reconnected.");
    } catch (error) {
      showError(error);
    }
  }
});

$("name").value = localStorage.getItem("tabula.name") ?? "guest";
$("join-name").value = $("name").value;
updateSides();
route = parseRoute();
loadGames();
loadModels();
connection.keepOpen();
