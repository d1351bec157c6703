// Drives the robot-football page (clients/web/gridworld.html) in Debian's headless
// Chromium against a real server: trains, steps through the replay and checks
// what the page shows against the textbook. Usage: node gridworld.mjs BASE_URL [SHOTS_DIR]
// (a screenshot of the page goes there). Exits 0 with "gridworld page: ok ..." or 1 with the reason.
// tests/gridworld_browser_test.cc runs it.
import { launchChromium } from "./chromium.mjs";
import { screenshots } from "./harness.mjs";

const [base, shots] = process.argv.slice(2);
const shot = screenshots(shots);
if (!base) {
  console.error("usage: node gridworld.mjs BASE_URL");
  process.exit(2);
}

function check(condition, message) {
  if (!condition) throw new Error(message);
}

// Every Q-value the tables show, as {action, field, q}, the non-zero ones only.
const nonZero = (page) => page.$$eval(".q-table", (tables) => tables.flatMap((table) =>
  [...table.querySelectorAll("g[data-field]")].flatMap((g) => {
    const text = g.querySelector(".q-value");
    const q = text ? Number(text.dataset.q) : 0;
    return q !== 0 ? [{ action: table.dataset.action, field: g.dataset.field, q }] : [];
  })));
const status = async (page) => ({
  episode: Number(await page.getAttribute("#status", "data-episode")),
  step: Number(await page.getAttribute("#status", "data-step")),
  text: (await page.textContent("#status")).trim(),
});
const arrow = (page, field) =>
  page.getAttribute(`#field g[data-field="${field}"] .arrow`, "data-action");

const browser = await launchChromium();
let exitCode = 1;
let page = null;
try {
  page = await browser.context.newPage();
  const errors = [];
  page.on("pageerror", (error) => errors.push(error.message));
  // The textbook run: alpha 1, gamma 0.8, start A1, ball C7; a link starts it.
  await page.goto(`${base}/gridworld.html?episodes=150&seed=4&run`);
  await page.waitForSelector("#status[data-episode]", { timeout: 15000 });
  let s = await status(page);
  check(s.episode === 1 && s.step === 0 && s.text.includes("of 150"), `start: ${s.text}`);
  check(await page.getAttribute("#robot", "data-field") === "A1", "the robot starts on A1");
  check((await nonZero(page)).length === 0, "the table starts at 0");

  for (let i = 0; i < 3; i++) await page.click("#step");
  check((await status(page)).step === 3, "three steps");

  // After the first episode (it ends with the kick) the only non-zero entry is
  // Q(C7, KICK) = 10.
  await page.click("#next-episode");
  s = await status(page);
  check(s.episode === 1 && s.text.includes("goal!"), `first episode: ${s.text}`);
  check(await page.getAttribute("#robot", "data-field") === "C7", "the episode ends on the ball");
  let values = await nonZero(page);
  check(values.length === 1 && values[0].action === "KICK" && values[0].field === "C7" &&
        values[0].q === 10, `after episode 1: ${JSON.stringify(values)}`);

  // From then on values spread back from the ball: every one is 10 * 0.8^k.
  await page.click("#next-episode");  // into episode 2 ...
  await page.click("#next-episode");  // ... to its end
  values = await nonZero(page);
  check(values.length > 1, "episode 2 spreads the value back");
  for (const { field, action, q } of values) {
    const k = Math.log(q / 10) / Math.log(0.8);
    check(Math.abs(k - Math.round(k)) < 1e-9, `Q(${field}, ${action}) = ${q} is not 10 * 0.8^k`);
  }

  // At the end the robot walks straight from A1 to the ball: 2 down, 6 right, kick.
  await page.click("#end");
  s = await status(page);
  check(s.episode === 150 && s.step === 9 && s.text.includes("goal!"), `end: ${s.text}`);
  check(await arrow(page, "C7") === "KICK", "kick on the ball");
  check(await arrow(page, "B7") === "DOWN", "down onto the ball from above");
  const b7 = await page.getAttribute('.q-table[data-action="DOWN"] g[data-field="B7"] .q-value', "data-q");
  check(Math.abs(Number(b7) - 8) < 1e-12, `Q(B7, DOWN) = ${b7}, not 8`);
  const a7 = await page.getAttribute('.q-table[data-action="DOWN"] g[data-field="A7"] .q-value', "data-q");
  check(Math.abs(Number(a7) - 6.4) < 1e-12, `Q(A7, DOWN) = ${a7}, not 6.4`);
  const points = await page.getAttribute("#plot-length .series", "data-points");
  check(points === "150", `episode-length plot has ${points} points`);

  await shot(page, "gridworld");

  // Play at speed, an episode at a time, from the start.
  await page.click("#reset");
  await page.selectOption("#speed", "episode");
  await page.click("#play");
  await page.waitForFunction(() => Number(document.getElementById("status").dataset.episode) >= 4,
                             null, { timeout: 10000 });
  await page.click("#play");  // pause
  const paused = (await status(page)).episode;
  await page.waitForTimeout(400);
  check((await status(page)).episode === paused, "pause stops the player");

  // A bad setting is shown, not thrown.
  await page.fill("#start", "Z9");
  await page.click("#train");
  await page.waitForSelector("#error:not([hidden])", { timeout: 10000 });
  const error = (await page.textContent("#error")).trim();
  check(error.includes("bad field 'Z9'"), `error shown: ${error}`);

  check(errors.length === 0, `page errors: ${errors.join("; ")}`);
  console.log(`gridworld page: ok (${values.length} values after episode 2; episode ${s.episode} walks straight)`);
  exitCode = 0;
} catch (error) {
  console.error(`gridworld: ${error.message}`);
} finally {
  await browser.close();
}
process.exit(exitCode);
