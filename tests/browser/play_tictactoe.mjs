// Plays one tic-tac-toe game on the web page in Debian's headless Chromium and
// prints the result the page shows. Usage: node play_tictactoe.mjs URL [first|second] [SHOTS_DIR]
// Exits 0 with "result: <win|draw|loss> <text>" when the page shows a result,
// 1 with a reason otherwise. server/browser_test.cc runs it against a real server.
import { launchChromium } from "./chromium.mjs";
import { screenshots } from "./harness.mjs";

const [url, side = "first", shots] = process.argv.slice(2);
const shot = screenshots(shots);
if (!url) {
  console.error("usage: node play_tictactoe.mjs URL [first|second]");
  process.exit(2);
}

const browser = await launchChromium();
const context = browser.context;
let exitCode = 1;
let page = null;
try {
  page = await context.newPage();
  const errors = [];
  page.on("pageerror", (error) => errors.push(error.message));
  await page.goto(url);
  await page.waitForSelector("#connection[data-state=open]", { timeout: 10000 });
  await page.selectOption("#side", side);
  await page.click("#new-game");
  await page.check("#show-values");
  // What the AI thinks: a value per free cell, on the board and in the list.
  // With perfect play every opening move draws, so on the empty board all are 0.
  await page.waitForSelector("#values-box[data-state=values]", { timeout: 10000 });
  const values = await page.$$eval("#values li", (items) => items.map((li) => Number(li.dataset.value)));
  const free = await page.$$eval(".cell", (cells) => cells.filter((c) => c.dataset.mark === ".").length);
  const labels = await page.$$eval(".board .q", (texts) => texts.filter((t) => t.textContent !== "").length);
  if (values.length !== free || labels !== free || values.some((v) => !(v >= -1 && v <= 1))) {
    throw new Error(`values ${values.join(",")} for ${free} free cells (${labels} on the board)`);
  }
  if (side === "first" && values.some((v) => v !== 0)) throw new Error(`opening values ${values.join(",")} are not all 0`);
  console.log(`values: ${values.join(",")}`);
  await shot(page, `tictactoe-values-${side}`);
  // Our turn: a playable cell while the move list has our parity (X moves on
  // even counts). Click the first free cell until the page shows a result.
  const seat = side === "second" ? 1 : 0;
  for (let turn = 0; turn < 9; turn++) {
    await page.waitForFunction(
      (mine) => !document.getElementById("result").hidden ||
        (document.querySelector(".cell.playable") &&
         document.querySelectorAll("#moves li").length % 2 === mine),
      seat, { timeout: 10000 });
    if (!(await page.isHidden("#result"))) break;
    const before = await page.$$eval("#moves li", (items) => items.length);
    await page.click(".cell.playable");
    await page.waitForFunction(
      (count) => document.querySelectorAll("#moves li").length > count ||
        !document.getElementById("result").hidden,
      before, { timeout: 10000 });
  }
  await page.waitForSelector("#result:not([hidden])", { timeout: 10000 });
  const outcome = await page.getAttribute("#result", "data-outcome");
  const text = (await page.textContent("#result")).trim();
  const board = await page.$$eval(".cell", (cells) => cells.map((c) => c.dataset.mark).join(""));
  console.log(`result: ${outcome} ${text} board ${board}`);
  if (errors.length) console.log(`page errors: ${errors.join("; ")}`);
  exitCode = errors.length ? 1 : 0;
} catch (error) {
  console.error(`play_tictactoe: ${error.message}`);
  if (page) console.error(await page.innerHTML("main").catch(() => ""));
} finally {
  await browser.close();
}
process.exit(exitCode);
