// The tournaments page: the list of the server's tournaments, live from
// subscribe ("tournaments":true), and for one (?name=NAME) its live view from subscribe: standings
// with W/D/L, points and rating ± error, the pair table, the rounds with their
// pairings and games (running ones to watch, finished ones with their reasons).
// Every tournament frame redraws the whole view.
import { Connection } from "./protocol.js";
import { gameTitle, resultWords } from "./words.js";

const $ = (id) => document.getElementById(id);
const connection = new Connection();
const name = new URLSearchParams(location.search).get("name");

const FORMATS = { round_robin: "round robin", gauntlet: "gauntlet", swiss: "Swiss" };
const REASONS = {
  null: "on the board", forty_move: "40-move rule", repetition: "repetition", resign: "resignation",
  timeout: "lost on time", illegal_move: "illegal move", disconnect: "disconnection", cancelled: "cancelled",
};

function showError(error) {
  $("error").textContent = error ? error.message ?? String(error) : "";
  $("error").hidden = !error;
}

const cell = (text, className) => Object.assign(document.createElement("td"), { textContent: text, ...(className ? { className } : {}) });
function row(cells, data = {}) {
  const tr = document.createElement("tr");
  tr.append(...cells.map((c) => (c instanceof Node ? c : cell(String(c)))));
  Object.assign(tr.dataset, data);
  return tr;
}
function tdWith(node) {
  const td = document.createElement("td");
  td.append(node);
  return td;
}
const link = (href, text) => Object.assign(document.createElement("a"), { href, textContent: text });
const signed = (x, digits = 0) => `${x >= 0 ? "+" : "−"}${Math.abs(x).toFixed(digits)}`;
const fillBody = (table, rows, empty) => table.tBodies[0].replaceChildren(...(rows.length ? rows
  : [row([Object.assign(cell(empty), { colSpan: table.tHead.rows[0].cells.length })], { empty: "" })]));

// --- The list ---------------------------------------------------------------

// Each tournament_list frame (the subscription's reply and its updates) redraws the list.
function drawList({ tournaments }) {
  fillBody($("tournaments"), tournaments.map((t) => row([
    tdWith(link(`/tournaments.html?name=${encodeURIComponent(t.name)}`, t.name)),
    gameTitle(t.game), FORMATS[t.format] ?? t.format, t.status, t.entrants,
    `${t.games_played} of ${t.games_total}`, t.created_at ?? "",
  ], { name: t.name, status: t.status })), "none yet");
}

// A server from before tournaments answers unknown_type: say that in words.
function unsupported(error) {
  if (error?.code !== "unknown_type") return error;
  return new Error("This server does not run tournaments (it answers: " + error.message + ").");
}

// --- One tournament ---------------------------------------------------------

function timeControl(t) {
  const parts = [];
  if (t.move_time_ms) parts.push(`${t.move_time_ms} ms a move`);
  if (t.clock) parts.push(`${t.clock.base_ms / 1000} s + ${t.clock.increment_ms / 1000} s a move`);
  return parts.join(", ") || "no clock";
}

// A game of the schedule in words: "alpha–beta 1-0 (lost on time), 61 moves".
function gameItem(t, game) {
  const li = document.createElement("li");
  li.dataset.status = game.status;
  if (game.game_id) li.dataset.gameId = game.game_id;
  const players = game.players.join(" – ");
  let text;
  if (game.status === "pending") text = `${players}: not started`;
  else if (game.status === "ongoing") text = `${players}: playing, ${game.moves} moves`;
  else {
    const state = { ...game, game: t.game, position: "" };
    const { reason } = resultWords(state, null);
    const score = game.status === "draw" ? "½–½" : game.status === "win" ? (game.winner === 0 ? "1–0" : "0–1") : "no result";
    text = `${players}: ${score} (${game.reason === null || game.reason === undefined ? REASONS.null : reason}), ${game.moves} moves`;
  }
  li.append(text, game.opening ? ` · opening ${game.opening}` : "");
  if (game.game_id) li.append(" · ", link(`/?watch=${game.game_id}`, game.status === "ongoing" ? "watch" : "replay"));
  return li;
}

function drawTournament(t) {
  document.title = `Tabula · ${t.name}`;
  $("t-title").textContent = `${t.name}: ${gameTitle(t.game)}, ${FORMATS[t.format] ?? t.format}`;
  $("tournament-view").dataset.status = t.status;
  $("t-body").hidden = false;
  $("tournament-view").dataset.played = String(t.games_played);
  $("t-summary").textContent = `${t.entrants.length} entrants (${t.entrants.join(", ")}), ` +
    `${t.games_per_pair} game${t.games_per_pair === 1 ? "" : "s"} a pairing, ${timeControl(t)}, openings: ` +
    `${Array.isArray(t.openings) ? `${t.openings.length} positions` : t.openings}, seed ${t.seed}.`;
  const round = t.rounds_total ? `round ${t.round ?? 0} of ${t.rounds_total}, ` : "";
  $("t-progress").textContent = `${t.status[0].toUpperCase()}${t.status.slice(1)}: ${round}${t.games_played} of ${t.games_total} games played.`;

  fillBody($("standings"), (t.standings ?? []).map((s) => row([
    s.rank, s.name, s.games, s.wins, s.draws, s.losses, s.points,
    s.rating === null || s.rating === undefined ? "—" : `${signed(s.rating)} ± ${Math.round(s.rating_error ?? 0)}`,
  ], { name: s.name, points: String(s.points) })), "no games yet");

  fillBody($("pairs"), (t.pairs ?? []).map((p) => row([
    `${p.a} – ${p.b}`, p.wins, p.draws, p.losses,
    p.elo === null || p.elo === undefined || !Number.isFinite(p.elo) ? "—" : `${signed(p.elo, 1)} ± ${Number.isFinite(p.elo_error) ? p.elo_error.toFixed(1) : "∞"}`,
    p.los === null || p.los === undefined ? "—" : `${(100 * p.los).toFixed(0)}%`,
  ], { pair: `${p.a}-${p.b}` })), "no games yet");

  const running = (t.running ?? []).map((g) => {
    const li = document.createElement("li");
    li.dataset.gameId = g.game_id;
    li.append(`Round ${g.round}: ${g.players.join(" – ")}, ${g.moves} moves · `, link(`/?watch=${g.game_id}`, "watch"));
    return li;
  });
  $("running").replaceChildren(...(running.length ? running : [Object.assign(document.createElement("li"), { className: "empty", textContent: "none" })]));

  const reasons = Object.entries(t.reasons ?? {}).map(([reason, count]) =>
    Object.assign(document.createElement("li"), { textContent: `${REASONS[reason] ?? reason}: ${count}` }));
  $("reasons").replaceChildren(...(reasons.length ? reasons : [Object.assign(document.createElement("li"), { className: "empty", textContent: "no games finished" })]));

  $("schedule").replaceChildren(...(t.schedule ?? []).map((r) => {
    const section = document.createElement("section");
    section.className = "round";
    section.dataset.round = String(r.round);
    section.append(Object.assign(document.createElement("h4"), { textContent: `Round ${r.round}` }));
    const list = document.createElement("ul");
    list.className = "game-list pairings";
    for (const pairing of r.pairings) {
      const li = document.createElement("li");
      if (pairing.bye) {
        li.textContent = `${pairing.a ?? pairing.b}: a bye`;
      } else {
        li.append(Object.assign(document.createElement("strong"), { textContent: `${pairing.a} – ${pairing.b}` }));
        const games = document.createElement("ul");
        games.append(...pairing.games.map((g) => gameItem(t, g)));
        li.append(games);
      }
      list.append(li);
    }
    section.append(list);
    return section;
  }));
}

connection.on("tournament", (t) => { if (t.name === name) drawTournament(t); });
connection.on("tournament_list", (list) => { if (!name) drawList(list); });
connection.on("open", () => { $("connection").dataset.state = "open"; $("connection").textContent = "connected"; });
connection.on("close", ({ reason }) => {
  $("connection").dataset.state = "closed";
  $("connection").textContent = `disconnected${reason ? ` (${reason})` : ""}, reconnecting…`;
});
connection.on("failure", showError);
connection.on("ready", async () => {
  try {
    // The reply is drawn by the handlers above, and so is every update.
    await connection.subscribe(name ? { tournament: name } : { tournaments: true });
    showError(null);
  } catch (error) {
    showError(unsupported(error));
  }
});

$("list-view").hidden = Boolean(name);
$("tournament-view").hidden = !name;
connection.keepOpen();
