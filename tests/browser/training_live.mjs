// The training page's live view against a real `tabula serve` and a real
// `tabula train` writing into the server's database: the page subscribes
// ("training") and, while the training runs, shows its games growing, its
// games per second and weights version, and the learning curve gaining a
// point as each checkpoint's matches end, every figure as the server pushed
// it over the WebSocket; at the end the run is finished, its curve has a
// point per evaluated checkpoint GET /api/models lists, and the model list
// below has the new model. The page does not poll: it reads /api/models only
// when a pushed message says a checkpoint was saved or the run ended.
// Usage: node training_live.mjs binary=TABULA db=PATH [shots=DIR]
import { spawn } from "node:child_process";
import { args, check, main, newPage, screenshots, startServer } from "./harness.mjs";

const { binary, db, shots } = args();
const shot = screenshots(shots);
const GAMES = 30000, EVERY = 10000;

main("training live", async (browser) => {
  check(db, "usage: node training_live.mjs binary=TABULA db=PATH");
  const server = await startServer(binary, { db, extra: ["--ai-movetime", "0.01"] });
  let trainer = null;
  try {
    const page = await newPage(browser, "training live");
    const pushed = [];  // every training message, as the page received it
    page.on("websocket", (socket) => socket.on("framereceived", ({ payload }) => {
      const message = JSON.parse(payload);
      if (message.type === "training") pushed.push({ at: Date.now(), message });
    }));
    const listings = [];  // the page's GET /api/models, when
    page.on("request", (request) => { if (request.url().endsWith("/api/models")) listings.push(Date.now()); });
    await page.goto(`${server.url}training.html`);
    await page.waitForSelector("#connection[data-state=open]");
    await page.waitForSelector('#live-runs[data-count="0"] p.note');

    trainer = spawn(binary, ["train", "--game", "checkers", "--learner", "ntuple", "--model", "live",
      "--episodes", String(GAMES), "--checkpoint-every", String(EVERY), "--eval-pairs", "1", "--eval-depth", "1",
      "--openings", "", "--db", db], { stdio: ["ignore", "ignore", "pipe"] });
    let trainerErr = "";
    trainer.stderr.on("data", (chunk) => { trainerErr += chunk; });
    const trained = new Promise((done) => trainer.on("exit", (code) => done(code)));

    const card = 'article.live-run[data-model="live"]';
    await page.waitForSelector(`${card}[data-status="running"]`, { timeout: 30000 });
    await page.waitForFunction((c) => Number(document.querySelector(c)?.dataset.gamesPerSecond) > 0, card, { timeout: 30000 });
    const rate = await page.textContent(`${card} dd[data-figure=rate]`);
    check(/^[\d,]+$/.test(rate) && Number(rate.replace(/,/g, "")) > 0, `games per second shown: ${rate}`);
    await shot(page, "training-live");
    check(await trained === 0, `tabula train: ${trainerErr}`);
    // The last checkpoint's matches end after its run is saved finished: the
    // curve's last point may come a message later.
    await page.waitForSelector(`${card}[data-status="finished"][data-points="${GAMES / EVERY + 1}"]`, { timeout: 30000 });

    const runs = pushed.map((p) => p.message.runs.find((r) => r.model === "live")).filter(Boolean);
    const running = runs.filter((r) => r.status === "running");
    const games = running.map((r) => r.games);
    check(games.every((g, i) => i === 0 || g >= games[i - 1]), `games went back: ${games}`);
    check(new Set(games).size >= 4, `the page saw ${new Set(games).size} distinct game counts while it ran: ${games}`);
    check(running.some((r) => r.games_per_second > 0), "no running message had a rate");
    const versions = [...new Set(runs.map((r) => r.weights_version))];
    check(versions.join() === [0, 10000, 20000, 30000].filter((v) => versions.includes(v)).join() && versions.length >= 3,
      `weights versions pushed: ${versions}`);
    const points = [...new Set(runs.map((r) => r.curve.length))];
    check(points.length >= 3 && points.every((n, i) => i === 0 || n > points[i - 1]), `the curve did not grow point by point: ${points}`);

    const final = runs[runs.length - 1];
    check(final.status === "finished" && final.games === GAMES && final.target === GAMES, `final: ${JSON.stringify(final).slice(0, 300)}`);
    const listed = (await (await fetch(`${server.url}api/models`)).json()).models.find((m) => m.name === "live");
    const evaluated = listed.checkpoints.filter((c) => c.evaluation?.vs);
    check(final.curve.length === evaluated.length && evaluated.length === GAMES / EVERY + 1,
      `curve ${final.curve.length} points, ${evaluated.length} evaluated checkpoints`);
    for (const [i, point] of final.curve.entries()) {
      const stored = evaluated[i];
      check(point.games === stored.games && Object.entries(stored.evaluation.vs).every(([name, r]) => point.vs[name] === r.score),
        `point ${i}: ${JSON.stringify(point)} vs stored ${JSON.stringify(stored.evaluation)}`);
    }
    const opponents = Object.keys(evaluated[0].evaluation.vs).length;
    const drawn = await page.$$eval(`${card} figure[data-curve=live] polyline.series`, (lines) => lines.map((l) => Number(l.dataset.points)));
    check(drawn.length === opponents && drawn.every((n) => n === evaluated.length), `live curves ${drawn}`);

    // The model list was read again from a pushed change, not a timer: it has
    // the new model, and nothing reads it while nothing changes.
    await page.waitForSelector('article.model[data-model="live"]');
    const before = listings.length;
    check(before >= 2 && before <= runs.length, `/api/models read ${before} times for ${runs.length} messages`);
    await page.waitForTimeout(3000);
    check(listings.length === before, `/api/models read ${listings.length - before} times in 3 quiet seconds`);
    await shot(page, "training-live-finished");
    check(page.errors.length === 0, page.errors.join("; "));
    return `${runs.length} messages, ${new Set(games).size} game counts while running, versions ${versions.join("/")}, ${final.curve.length} curve points`;
  } finally {
    if (trainer && trainer.exitCode === null) trainer.kill("SIGKILL");
    await server.stop();
  }
});
