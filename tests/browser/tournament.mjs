// A tournament on the tournaments page, live: the test's admin (a token from
// `tabula admin token`) creates a checkers round robin of four bots with
// `tabula tournament create` (a second one, created while the list is shown,
// appears in it without a reload) and starts it while the page shows it; three bots
// are `tabula bot run --kind random` processes, the fourth never answers
// (tests/bots/misbehaving_bot.py silent), so it can only lose, on time. The
// page must redraw its standings from the subscription as results come in
// (without a reload), and end with the table the finished games give, counted
// here from `tabula tournament export`. A running game opens from the page and
// its end is shown with its reason in words.
// Usage: node tournament.mjs binary=TABULA db=PATH bot=misbehaving_bot.py [shots=DIR]
import { spawn, spawnSync } from "node:child_process";
import { args, check, main, newPage, screenshots, startServer } from "./harness.mjs";

const { binary, db, bot, shots } = args();
const shot = screenshots(shots);
const players = ["alpha", "beta", "gamma"];
const silent = "sleepy";
const bots = [];  // bot processes, killed at the end

function tabula(...argv) {
  const run = spawnSync(binary, argv, { encoding: "utf8", timeout: 30000 });
  check(run.status === 0, `tabula ${argv.join(" ")}: exit ${run.status}\n${run.stdout}${run.stderr}`);
  return run.stdout;
}

function startBot(command, argv, env = {}) {
  const child = spawn(command, argv, { stdio: ["ignore", "ignore", "pipe"], env: { ...process.env, ...env } });
  let log = "";
  child.stderr.on("data", (chunk) => { log += chunk; });
  bots.push({ child, log: () => log });
}

// W/D/L and points of each entrant from the exported games (a win 1, a draw ½).
function tableOf(games) {
  const table = Object.fromEntries([...players, silent].map((n) => [n, { wins: 0, draws: 0, losses: 0 }]));
  for (const game of games) {
    if (game.status === "draw") game.players.forEach((p) => { table[p].draws += 1; });
    if (game.status !== "win") continue;
    table[game.players[game.winner]].wins += 1;
    table[game.players[1 - game.winner]].losses += 1;
  }
  for (const row of Object.values(table)) row.points = row.wins + row.draws / 2;
  return table;
}

// The standings table as the page shows it: {name: {games, wins, draws, losses, points, rating}}.
const shownStandings = (page) => page.$$eval("#standings tbody tr:not([data-empty])", (rows) =>
  Object.fromEntries(rows.map((tr) => {
    const cells = [...tr.cells].map((td) => td.textContent.trim());
    return [cells[1], { games: +cells[2], wins: +cells[3], draws: +cells[4], losses: +cells[5], points: +cells[6], rating: cells[7] }];
  })));

main("tournament page", async (browser) => {
  check(binary && db && bot, "usage: node tournament.mjs binary=TABULA db=PATH bot=misbehaving_bot.py [shots=DIR]");
  const admin = tabula("admin", "token", "--db", db).trim();
  const tokens = Object.fromEntries([...players, silent].map((name) => [name, tabula("bot", "add", name, "--db", db).trim()]));
  const server = await startServer(binary, { db, extra: ["--no-train", "--endgame", ""] });
  const url = `ws://127.0.0.1:${server.port}/ws`;
  try {
    players.forEach((name, i) => startBot(binary, ["bot", "run", "--kind", "random", "--url", url,
      "--token", tokens[name], "--seed", String(i + 1), "--quiet"]));
    startBot("/usr/bin/python3", [bot, "silent"], { TABULA_URL: url, TABULA_TOKEN: tokens[silent] });
    tabula("tournament", "create", "--url", url, "--admin-token", admin, "--name", "evening", "--game", "checkers",
      "--entrants", [...players, silent].join(","), "--games-per-pair", "1", "--move-time-ms", "700",
      "--concurrency", "1", "--seed", "5");

    // The list, then the tournament, before it starts.
    const page = await newPage(browser, "tournaments");
    // What the page sends, recorded: live means subscribed, not polling.
    await page.addInitScript(() => {
      window.tabulaSent = [];
      const send = WebSocket.prototype.send;
      WebSocket.prototype.send = function (data) { window.tabulaSent.push(JSON.parse(data)); return send.call(this, data); };
    });
    await page.goto(`${server.url}tournaments.html`);
    await page.waitForSelector('#tournaments tr[data-name="evening"][data-status="created"]');
    // A tournament created while the list is shown appears in it, live (the
    // marker shows the page was not reloaded); it is never started.
    await page.evaluate(() => { window.tabulaListed = true; });
    tabula("tournament", "create", "--url", url, "--admin-token", admin, "--name", "later", "--game", "checkers",
      "--entrants", players.slice(0, 2).join(","), "--games-per-pair", "1");
    await page.waitForSelector('#tournaments tr[data-name="later"][data-status="created"]', { timeout: 2000 });
    check(await page.evaluate(() => window.tabulaListed) === true, "the list page was reloaded");
    const sent = (await page.evaluate(() => window.tabulaSent)).map((m) => m.type + (m.tournaments ? ":list" : ""));
    check(sent.includes("subscribe:list") && !sent.includes("list_tournaments"), `the list page sent ${sent.join(", ")}`);
    await shot(page, "tournaments");
    await page.click('#tournaments tr[data-name="evening"] a');
    await page.waitForSelector('#tournament-view[data-status="created"]');
    // Every redraw of the standings from here on, recorded in the page; the
    // marker shows the page was never reloaded.
    await page.evaluate(() => {
      window.tabulaSeen = [];
      const record = () => {
        const view = document.getElementById("tournament-view");
        const rows = [...document.querySelectorAll("#standings tbody tr:not([data-empty])")]
          .map((tr) => `${tr.dataset.name}=${tr.dataset.points}`).sort().join(" ");
        const entry = `${view.dataset.played}|${rows}`;
        if (window.tabulaSeen.at(-1) !== entry) window.tabulaSeen.push(entry);
      };
      new MutationObserver(record).observe(document.getElementById("tournament-view"), { subtree: true, childList: true, attributes: true });
      record();
    });
    tabula("tournament", "start", "--url", url, "--admin-token", admin, "--name", "evening");
    await page.waitForSelector('#tournament-view[data-status="running"]', { timeout: 10000 });

    // A running game, opened from the page: watched to its end.
    await page.waitForSelector("#running li[data-game-id] a", { timeout: 10000 });
    const watchLink = await page.getAttribute("#running li[data-game-id] a", "href");
    const watcher = await newPage(browser, "watcher");
    await watcher.goto(new URL(watchLink, server.url).href);
    await watcher.waitForSelector('#game-view[data-role="spectator"]');
    const context = (await watcher.textContent("#game-context")).trim();
    check(context.startsWith("Tournament evening, round"), `the game says: ${context}`);
    await shot(page, "tournament-running");

    await page.waitForSelector('#tournament-view[data-status="finished"]', { timeout: 30000 });
    await watcher.waitForSelector("#result:not([hidden])", { timeout: 10000 });
    await shot(page, "tournament-finished");
    await shot(watcher, "tournament-game");

    // Ground truth: the finished games, read back by another client.
    const exported = JSON.parse(tabula("tournament", "export", "--url", url, "--name", "evening", "--format", "json"));
    check(exported.games.length === 6, `${exported.games.length} games exported, 6 pairings of four`);
    const truth = tableOf(exported.games);
    const shown = await shownStandings(page);
    for (const [name, row] of Object.entries(truth)) {
      const got = shown[name];
      check(got && got.wins === row.wins && got.draws === row.draws && got.losses === row.losses &&
        got.points === row.points && got.games === 3, `${name}: the page shows ${JSON.stringify(got)}, the games give ${JSON.stringify(row)}`);
      check(/^[+−]\d+ ± \d+$/.test(got.rating), `${name}'s rating: ${got.rating}`);
    }
    // The bot that never answers lost every game, each on time, and the page says so.
    const timeouts = exported.games.filter((g) => g.reason === "timeout");
    check(truth[silent].losses === 3 && timeouts.length === 3 &&
      timeouts.every((g) => g.players[1 - g.winner] === silent), `${silent}: ${JSON.stringify(truth[silent])}`);
    const reasons = await page.$$eval("#reasons li", (items) => items.map((li) => li.textContent.trim()));
    check(reasons.includes("lost on time: 3"), `how games ended: ${reasons.join("; ")}`);
    const timedOut = await page.$$eval("#schedule li[data-status=win]", (items) =>
      items.filter((li) => li.textContent.includes("lost on time")).length);
    check(timedOut === 3, `${timedOut} games in the rounds say "lost on time"`);

    // The watched game's end, in the words its reason gives.
    const watchedId = new URL(watchLink, server.url).searchParams.get("watch");
    const watched = exported.games.find((g) => g.game_id === watchedId);
    const result = (await watcher.textContent("#result")).trim();
    const loser = ["Black", "White"][1 - watched.winner];
    const expected = watched.reason === "timeout" ? `${loser} lost on time.`
      : watched.status === "draw" ? "Draw." : watched.reason === null ? "left." : watched.reason;
    check(result.includes(expected), `game ${watchedId} (${watched.status}, ${watched.reason}): the page says "${result}"`);

    // Live: the standings were redrawn as the games ended, one result at a time
    // (concurrency 1, and each of sleepy's games lasts its 700 ms move time).
    const seen = await page.evaluate(() => window.tabulaSeen);
    check(seen !== undefined, "the page was reloaded");
    const played = [...new Set(seen.map((entry) => Number(entry.split("|")[0])))];
    check(played.length >= 4 && played[0] === 0 && played.at(-1) === 6 && played.every((n, i) => i === 0 || n > played[i - 1]),
      `games played as the page showed them: ${played.join(", ")}`);
    const tables = new Set(seen.map((entry) => entry.split("|")[1]).filter(Boolean));
    check(tables.size >= 3, `the standings changed ${tables.size} times: ${[...tables].join(" / ")}`);

    const errors = [page, watcher].flatMap((p) => p.errors);
    check(errors.length === 0, errors.join("; "));
    return `${played.length} game counts shown (${played.join(", ")}), ${tables.size} tables, watched ${watchedId}: "${result}"`;
  } finally {
    for (const { child } of bots) child.kill("SIGTERM");
    await server.stop();
  }
});
