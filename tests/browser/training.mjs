// The training page and the lobby's model choice against a server whose
// database holds the tic-tac-toe model `tabula serve` trains on its first start
// (50000 self-play games, README): the page draws the model's learning curve
// with a point per checkpoint the server lists (GET /api/models), and a game
// against that model, chosen in the lobby, is answered from its Q-table.
// Usage: node training.mjs binary=TABULA db=PATH [shots=DIR]
import { args, check, main, newPage, screenshots, startServer } from "./harness.mjs";

const { binary, db, shots } = args();
const shot = screenshots(shots);

main("training page", async (browser) => {
  check(db, "usage: node training.mjs binary=TABULA db=PATH");
  const server = await startServer(binary, { db });
  try {
    const listed = await (await fetch(`${server.url}api/models`)).json();
    const model = listed.models.find((m) => m.name === "tictactoe");
    check(model && model.episodes === 50000, `the first start trains tictactoe: ${JSON.stringify(listed).slice(0, 200)}`);
    const checkpoints = model.runs.flatMap((r) => r.metrics).length;

    const page = await newPage(browser, "training");
    await page.goto(`${server.url}training.html`);
    await page.waitForSelector('article.model[data-model="tictactoe"]');
    const facts = await page.textContent('article.model[data-model="tictactoe"] .note');
    check(facts.includes("50,000 games trained") && facts.includes(`${model.states} positions`), `facts: ${facts}`);
    const points = await page.$$eval('article.model[data-model="tictactoe"] polyline.series',
      (lines) => lines.map((l) => Number(l.dataset.points)));
    check(points.length === 4 && points.every((n) => n === checkpoints), `${points} points, ${checkpoints} checkpoints`);
    await shot(page, "training");

    // The lobby offers the model; a game against it is answered from its table.
    await page.goto(server.url);
    await page.waitForSelector("#connection[data-state=open]");
    await page.waitForSelector('#models option[value="tictactoe"]', { state: "attached" });
    await page.fill("#model", "tictactoe");
    await page.selectOption("#side", "second");
    await page.click("#new-game");
    await page.waitForFunction(() => document.getElementById("ai-note").dataset.source === "q_table");
    const note = (await page.textContent("#ai-note")).trim();
    check(note === "The AI answered from its learned Q-table (tictactoe).", `AI line: ${note}`);

    // A model the server does not have is refused in words.
    await page.goto(server.url);
    await page.waitForSelector("#connection[data-state=open]");
    await page.fill("#model", "no-such-model");
    await page.click("#new-game");
    await page.waitForSelector("#error:not([hidden])");
    const error = (await page.textContent("#error")).trim();
    check(error.startsWith("not_found:") && error.includes("no-such-model"), `error: ${error}`);
    check(page.errors.length === 0, page.errors.join("; "));
    return `${checkpoints} checkpoints drawn`;
  } finally {
    await server.stop();
  }
});
