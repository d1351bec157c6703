// The game view: the board, whose move it is, the move list, the AI's line and
// values, the share link of an open seat, and the end (result, reason, play
// again, rematch, PDN). show(state) redraws everything from the server's state;
// moves go to the server, which answers with the next state.
import { boardFor } from "./boards/index.js";
import { gameTitle, seatNames, seatLabel, resultWords, turnWords, aiLine, sourceWords, clockText } from "./words.js";
import { gamePdn } from "./pdn.js";

const $ = (id) => document.getElementById(id);

export class GameView {
  constructor(connection, { onNewGame, onError }) {
    this.connection = connection;
    this.onNewGame = onNewGame;
    this.onError = onError;
    this.id = null;
    this.you = null;        // the viewer's seat, null for a spectator
    this.state = null;
    this.settings = null;   // how the game was started, for "play again"
    this.turned = false;    // the viewer turned the board
    this.values = null;     // {position, analysis} or {position, error}
    this.clockAt = 0;       // when the shown state arrived (its clock counts from then)
    this.wire();
    setInterval(() => this.drawClocks(), 100);
  }

  wire() {
    const size = Number(localStorage.getItem("tabula.boardSize") ?? 440);
    $("board-size").value = String(size);
    $("board").style.setProperty("--board-size", `${size}px`);
    $("board-size").addEventListener("input", () => {
      $("board").style.setProperty("--board-size", `${$("board-size").value}px`);
      localStorage.setItem("tabula.boardSize", $("board-size").value);
    });
    $("show-numbers").checked = localStorage.getItem("tabula.numbers") === "1";
    $("show-numbers").addEventListener("change", () => {
      localStorage.setItem("tabula.numbers", $("show-numbers").checked ? "1" : "0");
      this.draw();
    });
    $("flip").addEventListener("click", () => { this.turned = !this.turned; this.draw(); });
    $("show-values").addEventListener("change", () => { this.draw(); this.refreshValues(); });
    $("resign").addEventListener("click", () => this.send(() => this.connection.resign(this.id)));
    $("move-form").addEventListener("submit", (event) => {
      event.preventDefault();
      const text = $("move-input").value.trim();
      if (!text) return;
      this.send(() => this.connection.move(this.id, text)).then((ok) => { if (ok) $("move-input").value = ""; });
    });
    $("copy-link").addEventListener("click", async () => {
      $("share-link").select();
      try {
        await navigator.clipboard.writeText($("share-link").value);
        this.notice("Link copied.");
      } catch {
        this.notice("Select the link and copy it.");
      }
    });
    $("play-again").addEventListener("click", () => this.again(false));
    $("rematch").addEventListener("click", () => this.again(true));
    $("download-pdn").addEventListener("click", () => this.downloadPdn());
  }

  open({ id, you, state, settings = null }) {
    if (this.id !== id) {
      this.turned = false;
      this.values = null;
      $("board").replaceChildren();
      $("board").tabulaCheckers = null;
      $("board").tabulaCells = null;
      this.notice("");
    }
    this.id = id;
    this.you = you;
    this.settings = settings;
    this.state = null;
    this.show(state);
    // A player watches its own game too: the server sends a player's states to
    // the connection that said hello last, so a second tab of this browser
    // would otherwise take them from this one.
    if (you !== null) this.connection.watch(id).catch((error) => this.notice(error.message));
  }

  close() {
    this.id = null;
    this.state = null;
  }

  // The server seated the viewer (a join, a resume).
  seat(you, state) {
    this.you = you;
    this.show(state);
  }

  notice(text) { $("notice").textContent = text; }

  // Runs a request; an error is shown in words. Resolves true on success.
  async send(request) {
    try {
      await request();
      return true;
    } catch (error) {
      this.notice(error.message);
      return false;
    }
  }

  show(state) {
    if (!state || state.game_id !== this.id) return;
    const moved = this.state && this.state.moves.length !== state.moves.length;
    this.state = state;
    this.clockAt = performance.now();
    if (moved) this.notice("");
    this.draw();
    this.refreshValues();
  }

  myTurn() {
    const s = this.state;
    return s.status === "ongoing" && this.you !== null && s.to_move === this.you && !s.players.includes(null);
  }

  draw() {
    const state = this.state;
    if (!state) return;
    const board = boardFor(state.game);
    const player = this.you !== null;
    const interactive = this.myTurn();
    const values = this.values?.position === state.position ? this.values.analysis : null;
    board.render($("board"), state, {
      interactive,
      onMove: (move) => this.send(() => this.connection.move(this.id, move)),
      onNotice: (text) => this.notice(text),
      whiteBelow: (this.you === 1) !== this.turned,
      numbers: $("show-numbers").checked,
      values: $("show-values").checked ? values?.q ?? null : null,
      best: $("show-values").checked ? values?.best ?? null : null,
    });
    const names = seatNames(state.game);
    document.title = `Tabula · ${gameTitle(state.game)}`;
    $("game-title").textContent = `${gameTitle(state.game)}${player ? ` — you play ${names[this.you]}` : " — watching"}`;
    $("players").textContent = `${seatLabel(state, 0) || names[0]} vs ${state.players[1] === null ? `${names[1]} (open seat)` : seatLabel(state, 1)}`;
    $("game-view").dataset.status = state.status;
    $("game-view").dataset.role = player ? "player" : "spectator";
    $("game-view").dataset.you = player ? String(this.you) : "";
    $("game-view").dataset.gameId = this.id;
    $("board").dataset.status = state.status;
    $("board").dataset.toMove = state.to_move ?? "";
    $("board").dataset.game = state.game;
    $("flip").hidden = state.game !== "checkers";
    $("show-numbers").parentElement.hidden = state.game !== "checkers";

    const over = state.status !== "ongoing";
    $("status").textContent = over ? "Game over." : turnWords(state, this.you);
    const result = resultWords(state, this.you);
    $("result-box").hidden = !over;
    $("result").hidden = !over;
    $("result").textContent = over ? `${result.headline} ${capitalise(result.reason)}.` : "";
    $("result").dataset.outcome = over ? result.outcome : "";
    $("result").dataset.reason = over ? state.reason ?? "" : "";
    $("play-again").hidden = !player;
    $("rematch").hidden = !player;
    $("download-pdn").hidden = state.game !== "checkers";
    $("resign").hidden = !player || over;
    $("move-form").hidden = !interactive;

    const open = state.players.indexOf(null);
    $("share").hidden = !(player && open >= 0 && !over);
    if (!$("share").hidden) $("share-link").value = `${location.origin}/?join=${this.id}`;

    $("game-context").hidden = !state.tournament && !state.start;
    if (state.tournament) {
      const link = Object.assign(document.createElement("a"), {
        href: `/tournaments.html?name=${encodeURIComponent(state.tournament)}`, textContent: state.tournament });
      $("game-context").replaceChildren("Tournament ", link, state.round ? `, round ${state.round}` : "",
        state.start ? ` — from the opening ${state.start.split(";")[0]}` : "");
    } else if (state.start) {
      $("game-context").replaceChildren(`From the position ${state.start}`);
    }
    this.drawClocks();
    $("ai-note").textContent = aiLine(state.ai);
    $("ai-note").dataset.source = state.ai?.source ?? "";
    this.drawMoves();
    this.drawValues();
  }

  // Timed games: each seat's clock and the time left for this move, counting
  // down from the moment the state arrived (the server's clock decides).
  drawClocks() {
    const state = this.state;
    const box = $("clocks");
    box.hidden = !state?.clock;
    if (box.hidden) return;
    const { move_ms: moveMs, left_ms: left } = state.clock;
    const running = state.status === "ongoing" && state.to_move !== null;
    const spent = running ? performance.now() - this.clockAt : 0;
    const names = seatNames(state.game);
    const seats = (left ?? []).map((ms, seat) =>
      `${names[seat]} ${clockText(seat === state.to_move && running ? ms - spent : ms)}`);
    const move = running && moveMs !== undefined ? `${names[state.to_move]} to move: ${clockText(moveMs - spent)} left` : "";
    box.textContent = [...seats, move].filter(Boolean).join(" · ");
  }

  drawMoves() {
    const { moves, game, start } = this.state;
    const offset = start?.startsWith("W") ? 1 : 0;  // a checkers opening with White to move
    $("moves").dataset.game = game;
    $("moves").replaceChildren(...moves.map((move, ply) => {
      const item = document.createElement("li");
      item.textContent = move;
      item.dataset.ply = String(ply + 1);
      const half = ply + offset;
      if (game === "checkers" && half % 2 === 0) item.dataset.number = `${half / 2 + 1}.`;
      if (game === "checkers" && half === 1) Object.assign(item.dataset, { number: "1…", white: "" });
      return item;
    }));
  }

  // "What the AI thinks": analyze the shown position once per position.
  async refreshValues() {
    const state = this.state;
    const wanted = $("show-values").checked && state && state.status === "ongoing";
    if (!wanted || this.values?.position === state.position) return;
    const position = state.position;
    this.values = { position, pending: true };
    this.drawValues();
    try {
      const analysis = await this.connection.analyze(state.game, position, this.settings?.model || undefined);
      if (this.values?.position === position) this.values = { position, analysis };
    } catch (error) {
      if (this.values?.position === position) this.values = { position, error };
    }
    if (this.state?.position === position) this.draw();
  }

  drawValues() {
    const box = $("values-box");
    const state = this.state;
    box.hidden = !$("show-values").checked || state.status !== "ongoing";
    if (box.hidden) return;
    const entry = this.values?.position === state.position ? this.values : null;
    const note = $("values-note");
    const list = $("values");
    box.dataset.state = entry?.analysis ? "values" : entry?.error ? (entry.error.code === "not_found" ? "none" : "error") : "pending";
    if (!entry || entry.pending) {
      note.textContent = "Asking the AI…";
      list.replaceChildren();
      return;
    }
    if (entry.error) {
      note.textContent = entry.error.code === "not_found"
        ? `No values for ${gameTitle(state.game).toLowerCase()} yet: the server has no learned model for it.`
        : `The AI could not say: ${entry.error.message}`;
      list.replaceChildren();
      return;
    }
    const { q, best, source, model, visits } = entry.analysis;
    box.dataset.source = source ?? "";
    // A Q-table answers for a position it never learned from too (every value
    // 0, no move tried): the note says so rather than show them as a judgement.
    const unseen = source === "q_table" && visits && Object.values(visits).every((n) => n === 0);
    note.textContent = `From ${sourceWords(source)}${model ? ` (model ${model})` : ""}` +
      (unseen ? ": it has not tried a move in this position yet (every value 0)" : "") +
      "; +1 is a win for the side to move, −1 a loss.";
    box.dataset.unseen = String(Boolean(unseen));
    const rows = Object.entries(q).sort((a, b) => b[1] - a[1] || (b[0] === best) - (a[0] === best)).map(([move, value]) => {
      const item = document.createElement("li");
      item.dataset.move = move;
      item.dataset.value = String(value);
      if (move === best) item.classList.add("best");
      const seen = visits?.[move];
      item.textContent = `${move}: ${value >= 0 ? "+" : ""}${value.toFixed(3)}${move === best ? " (best)" : ""}` +
        (seen ? ` · tried ${seen} time${seen === 1 ? "" : "s"}` : "");
      return item;
    });
    list.replaceChildren(...rows);
  }

  // A new game like this one; `swap`: with the colours swapped.
  again(swap) {
    const state = this.state;
    const known = this.settings ?? {};
    const opponent = known.opponent ?? (state.players.includes("AI") ? "ai" : "human");
    const seat = swap ? 1 - this.you : this.you;
    const side = !swap && known.side === "random" ? "random" : seat === 0 ? "first" : "second";
    // From the same position when the game began from one.
    this.onNewGame({ game: state.game, opponent, side, model: known.model ?? "", position: known.position ?? state.start?.split(";")[0] ?? "" });
  }

  downloadPdn() {
    const text = gamePdn(this.state);
    const url = URL.createObjectURL(new Blob([text], { type: "application/x-chess-pdn" }));
    const link = Object.assign(document.createElement("a"), { href: url, download: `tabula-${this.id}.pdn` });
    document.body.append(link);
    link.click();
    link.remove();
    setTimeout(() => URL.revokeObjectURL(url), 1000);
  }
}

const capitalise = (text) => text.charAt(0).toUpperCase() + text.slice(1);
