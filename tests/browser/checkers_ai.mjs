// A whole checkers game on the web page against the server's AI, by clicks:
// random legal moves (probing, now and then, a piece that may not move because
// a capture is mandatory elsewhere), multi-jumps square by square or by their
// landing square, to the end, whose result and reason the page must show. The
// first moves are typed in PDN. The game's PDN is downloaded to pdn=PATH; then
// a rematch with the colours swapped, resigned, and "play again". Last, an
// endgame from a position typed in the lobby: the AI (with the 3-piece endgame
// database, built here into endgame=DIR) says it answered from the database,
// and its two kings beat ours.
// Usage: node checkers_ai.mjs binary=TABULA endgame=DIR [shots=DIR] [pdn=PATH] [seed=N]
import { spawnSync } from "node:child_process";
import { args, check, main, newPage, random, screenshots, startServer } from "./harness.mjs";
import { checkBoard, clickMove, fenPieces, isMultiJump, moveList, waitTurn } from "./checkers-page.mjs";

const { binary, shots, pdn, endgame, seed = "7" } = args();
const shot = screenshots(shots);

main("checkers vs AI", async (browser) => {
  check(endgame, "usage: node checkers_ai.mjs binary=TABULA endgame=DIR");
  const build = spawnSync(binary, ["endgame", "build", "--pieces", "3", "--threads", "1", "--out", `${endgame}/checkers-3.edb`],
    { encoding: "utf8", timeout: 60000 });
  check(build.status === 0, `tabula endgame build: ${build.stderr}`);
  const server = await startServer(binary, { extra: ["--ai-movetime", "0.01", "--no-train", "--endgame", endgame] });
  try {
    const rng = random(Number(seed));
    const page = await newPage(browser, "player");
    await page.goto(server.url);
    await page.waitForSelector("#connection[data-state=open]");
    await page.fill("#name", "clicker");
    await page.selectOption("#game", "checkers");
    await shot(page, "lobby");
    await page.click("#new-game");
    await page.waitForSelector("#board svg[data-board=checkers]");
    check(await page.getAttribute("#board svg", "data-white-below") === "false", "Black plays from the bottom");
    const box = (square) => page.$eval(`#board rect.sq[data-square="${square}"]`, (r) => r.getBoundingClientRect().toJSON());
    check((await box(1)).y > (await box(32)).y, "Black's squares 1-4 at the bottom");
    await page.click("#flip");
    check((await box(1)).y < (await box(32)).y, "turned: 1-4 at the top");
    await page.click("#flip");
    // Square numbers on demand; the board's size follows the slider.
    const numbers = () => page.$$eval("#board text.number", (texts) => texts.filter((t) => getComputedStyle(t).display !== "none").length);
    check(await numbers() === 0, "no square numbers until asked");
    await page.check("#show-numbers");
    check(await numbers() === 32, "32 square numbers");
    const width = (await page.$eval("#board", (b) => b.getBoundingClientRect().width));
    await page.$eval("#board-size", (range) => { range.value = "600"; range.dispatchEvent(new Event("input")); });
    const wider = (await page.$eval("#board", (b) => b.getBoundingClientRect().width));
    check(Math.abs(wider - 600) < 1 && wider > width, `board ${width} px, then ${wider} px`);
    check(await waitTurn(page), "the game ended before it began");

    // Typed moves: an illegal one is refused in words, a legal one is played.
    await page.fill("#move-input", "11-18");
    await page.press("#move-input", "Enter");
    await page.waitForFunction(() => document.getElementById("notice").textContent.includes("illegal_move"));
    await page.fill("#move-input", "11-15");
    await page.press("#move-input", "Enter");
    await page.waitForFunction(() => document.querySelectorAll("#moves li").length >= 1);
    check((await moveList(page))[0] === "11-15", `typed 11-15, the list says ${(await moveList(page))[0]}`);

    // A second tab of the same browser (the same player) lists the game as one
    // of ours; the first tab still gets the AI's moves.
    const tab = await page.context().newPage();
    await tab.goto(server.url);
    const id = await page.getAttribute("#game-view", "data-game-id");
    await tab.waitForSelector(`#my-games li[data-game-id="${id}"]`);
    await tab.close();

    // No learned checkers model on this server: the overlay says so.
    await page.check("#show-values");
    await page.waitForSelector("#values-box[data-state=none]");
    const none = (await page.textContent("#values-note")).trim();
    check(none.startsWith("No values for checkers yet"), `values note: ${none}`);

    let mine = 1, captures = 0, multi = 0, stepwise = 0;
    const notices = [];
    while (await waitTurn(page)) {
      const move = await clickMove(page, rng, { probe: true, multi: rng.next() < 0.5 });
      mine += 1;
      if (move.notice) notices.push(move);
      if (move.text.includes("x")) captures += 1;
      if (isMultiJump(move.text)) { multi += 1; if (move.stepwise) stepwise += 1; }
      if (mine === 6) {
        await page.click(`#board rect.sq.movable`);
        await shot(page, "checkers-selected");
      }
      check(mine < 200, "no end after 200 moves");
    }
    await page.waitForSelector("#result:not([hidden])");
    const result = (await page.textContent("#result")).trim();
    const reason = await page.getAttribute("#result", "data-reason");
    // The AI's win (or a draw) with its reason in words.
    const words = { "": /no (move|pieces) left|40-move rule|repetition/, forty_move: /40-move rule/, repetition: /repetition/ };
    check((words[reason] ?? /./).test(result), `result "${result}" (reason ${reason}) gives no reason`);
    check(/^(You lose\.|Draw\.|You win!)/.test(result), `result: ${result}`);
    await checkBoard(page, "player");
    check(Number(await page.getAttribute("#board svg", "data-animated")) > 0, "no move was animated");
    // A piece that may not move because of a capture elsewhere says so, and then
    // the move played is a capture. (How often that happens depends on the AI;
    // checkers_friends.mjs plays a game where it must.)
    const forced = notices.filter((n) => n.notice.includes("capture is mandatory"));
    for (const n of forced) check(n.text.includes("x"), `"${n.notice}" but then ${n.text} was legal`);
    for (const n of notices.filter((n) => !n.notice.includes("capture is mandatory"))) {
      check(/has no legal move/.test(n.notice) && !n.text.includes("x"), `notice "${n.notice}" before ${n.text}`);
    }
    check((await moveList(page)).some((m) => m.includes("x")), "a whole game without a capture");
    await shot(page, "checkers-over");

    if (pdn) {
      const [download] = await Promise.all([page.waitForEvent("download"), page.click("#download-pdn")]);
      await download.saveAs(pdn);
    }
    const plies = (await moveList(page)).length;

    // A rematch with the colours swapped: White now, the board turned, the AI
    // (Black) opens. Resigned at once; then "play again" keeps White.
    const first = await page.getAttribute("#game-view", "data-game-id");
    await page.click("#rematch");
    await page.waitForFunction((old) => document.getElementById("game-view").dataset.gameId !== old, first);
    check(await page.getAttribute("#game-view", "data-you") === "1", "the rematch seats us as White");
    check(await page.getAttribute("#board svg", "data-white-below") === "true", "the board is turned for White");
    await page.waitForFunction(() => document.querySelectorAll("#moves li").length === 1, null, { timeout: 10000 });
    check((await page.textContent("#players")).trim() === "Black (AI) vs White (clicker)", `rematch: ${await page.textContent("#players")}`);
    await page.click("#resign");
    await page.waitForSelector("#result:not([hidden])");
    const resigned = (await page.textContent("#result")).trim();
    check(resigned === "You lose. White resigned.", `after resigning: ${resigned}`);
    const second = await page.getAttribute("#game-view", "data-game-id");
    await page.click("#play-again");
    await page.waitForFunction((old) => document.getElementById("game-view").dataset.gameId !== old, second);
    check(await page.getAttribute("#game-view", "data-you") === "1", "play again keeps White");
    check(await page.isHidden("#result"), "the new game shows no result");
    check(page.errors.length === 0, page.errors.join("; "));
    const endgameSummary = await playEndgame(page, server.url, rng);
    return `${plies} plies, ${captures} captures of ours, ${multi} multi-jumps (${stepwise} square by square), ` +
      `${forced.length} forced-capture notices; "${result}"; ${endgameSummary}`;
  } finally {
    await server.stop();
  }
});

// An endgame typed into the lobby: Black's kings on 1 and 5 (the AI) against
// our king on 14. Every answer of the AI comes from the endgame database, and
// the page says so in words; two kings beat one.
async function playEndgame(page, url, rng) {
  const position = "B:WK14:BK1,K5";
  await page.goto(url);
  await page.waitForSelector("#connection[data-state=open]");
  await page.selectOption("#game", "checkers");
  await page.selectOption("#side", "second");
  await page.fill("#position", position);
  await page.click("#new-game");
  await page.waitForSelector("#board svg[data-board=checkers]");
  const context = (await page.textContent("#game-context")).trim();
  check(context === `From the position ${position}`, `game context: ${context}`);
  let answers = 0;
  while (true) {
    // The AI's answer (it moves first, so it made move 2n+1), or the end.
    await page.waitForFunction((n) => document.querySelectorAll("#moves li").length >= n || !document.getElementById("result").hidden, 2 * answers + 1);
    if ((await moveList(page)).length >= 2 * answers + 1) {
      const line = (await page.textContent("#ai-note")).trim();
      check(line === "The AI answered from the endgame database (alphabeta).", `AI line in the endgame: ${line}`);
      answers += 1;
      if (answers === 1) {
        check(fenPieces(await page.getAttribute("#board svg", "data-position")).length === 3, "the endgame has 3 pieces");
        await shot(page, "checkers-endgame");
      }
    }
    if (!(await waitTurn(page))) break;
    await clickMove(page, rng);
    check(answers < 60, "the database's win takes more than 60 moves");
  }
  const result = (await page.textContent("#result")).trim();
  check(result.startsWith("You lose."), `the endgame's result: ${result}`);
  check(page.errors.length === 0, page.errors.join("; "));
  return `the endgame database answered ${answers} times: "${result}"`;
}
