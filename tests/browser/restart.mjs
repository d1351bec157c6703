// The server restarts under a game: SIGTERM, then `tabula serve` again on the
// same port and database. The player's page reconnects by itself (its token is
// in localStorage), resumes the game and plays on; a spectator's page picks the
// game up again too.
// Usage: node restart.mjs binary=TABULA db=PATH [shots=DIR] [seed=N]
import { args, check, main, newPage, random, screenshots, startServer } from "./harness.mjs";
import { checkBoard, clickMove, moveList, waitTurn } from "./checkers-page.mjs";

const { binary, db, shots, seed = "5" } = args();
const shot = screenshots(shots);
const extra = ["--ai-movetime", "0.01", "--no-train"];

main("restart", async (browser) => {
  check(db, "usage: node restart.mjs binary=TABULA db=PATH");
  let server = await startServer(binary, { db, extra });
  try {
    const rng = random(Number(seed));
    const [player, watcher] = await Promise.all([newPage(browser, "player"), newPage(browser, "watcher")]);
    await player.goto(server.url);
    await player.waitForSelector("#connection[data-state=open]");
    await player.selectOption("#game", "checkers");
    await player.click("#new-game");
    for (let i = 0; i < 2; i++) {
      check(await waitTurn(player), "the game ended at once");
      await clickMove(player, rng);
    }
    check(await waitTurn(player), "the game ended early");
    const id = await player.getAttribute("#game-view", "data-game-id");
    await watcher.goto(`${server.url}?watch=${id}`);
    await watcher.waitForSelector('#game-view[data-role="spectator"]');
    const before = await moveList(player);
    check(before.length === 4, `4 plies before the restart, not ${before.join(" ")}`);

    const code = await server.stop();
    check(code === 0, `tabula serve exited with ${code} on SIGTERM`);
    await player.waitForSelector("#connection[data-state=closed]");
    const shown = await player.textContent("#connection");
    check(shown.includes("service restart"), `the page says: ${shown}`);
    await shot(player, "reconnecting");

    server = await startServer(binary, { port: server.port, db, extra });
    await player.waitForSelector("#connection[data-state=open]", { timeout: 15000 });
    await watcher.waitForSelector("#connection[data-state=open]", { timeout: 15000 });
    check(await waitTurn(player), "after the restart the game is over");
    check(JSON.stringify(await moveList(player)) === JSON.stringify(before), "the moves before the restart are back");
    await checkBoard(player, "player after the restart");
    await clickMove(player, rng);  // the game goes on: our move, the AI's reply
    await player.waitForFunction((n) => document.querySelectorAll("#moves li").length >= n || !document.getElementById("result").hidden, before.length + 2);
    const after = await moveList(player);
    check(after.length >= before.length + 2, `no AI reply after the restart: ${after.join(" ")}`);
    await watcher.waitForFunction((n) => document.querySelectorAll("#moves li").length >= n, after.length);
    check(JSON.stringify(await moveList(watcher)) === JSON.stringify(after), "the spectator follows after the restart");
    await shot(player, "resumed");
    const errors = [player, watcher].flatMap((p) => p.errors);
    check(errors.length === 0, errors.join("; "));
    return `game ${id} resumed after ${before.length} plies, ${after.length} now`;
  } finally {
    await server.stop();
  }
});
