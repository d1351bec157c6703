// Two people play checkers on the web page by the link that opens the other
// seat, a third watches from the lobby and sees every move as it is played. The
// game has a multi-jump clicked square by square; White resigns; the winner
// downloads the PDN (pdn=PATH) and asks for a rematch with the colours swapped,
// which the other joins by its new link.
// Usage: node checkers_friends.mjs binary=TABULA [shots=DIR] [pdn=PATH] [seed=N]
import { args, check, main, newPage, random, screenshots, startServer } from "./harness.mjs";
import { checkBoard, clickMove, isMultiJump, moveList, waitTurn } from "./checkers-page.mjs";

const { binary, shots, pdn, seed = "3" } = args();
const shot = screenshots(shots);

const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

async function waitMoves(page, count) {
  await page.waitForFunction((n) => document.querySelectorAll("#moves li").length >= n, count, { timeout: 10000 });
  return moveList(page);
}

main("checkers by a shared link", async (browser) => {
  const server = await startServer(binary, { extra: ["--no-train"] });
  try {
    const rng = random(Number(seed));
    const [alice, bob, carol] = await Promise.all(["alice", "bob", "carol"].map((name) => newPage(browser, name)));

    await alice.goto(server.url);
    await alice.waitForSelector("#connection[data-state=open]");
    await alice.fill("#name", "alice");
    await alice.selectOption("#game", "checkers");
    await alice.selectOption("#opponent", "human");
    await alice.click("#new-game");
    await alice.waitForSelector("#share:not([hidden])");
    const link = await alice.inputValue("#share-link");
    const id = new URL(link).searchParams.get("join");
    check(id && id.startsWith("g"), `share link ${link}`);
    check((await alice.textContent("#status")).includes("Waiting for an opponent"), "alice waits");
    await shot(alice, "share-link");

    // The open game is in carol's lobby.
    await carol.goto(server.url);
    await carol.waitForSelector(`#open-games li[data-game-id="${id}"]`, { timeout: 10000 });
    await shot(carol, "lobby-open-game");

    await bob.goto(link);
    await bob.waitForSelector("#join-view:not([hidden])");
    const summary = await bob.textContent("#join-summary");
    check(summary.includes("alice") && summary.includes("You would play White"), `join view: ${summary}`);
    await shot(bob, "join");
    await bob.fill("#join-name", "bob");
    await bob.click("#join-button");
    await bob.waitForSelector('#game-view[data-you="1"]');
    check(await bob.getAttribute("#board svg", "data-white-below") === "true", "the board is turned for White");
    await alice.waitForSelector("#share", { state: "hidden" });

    // Now a running game in carol's lobby (updated without a reload): watch it.
    await carol.waitForSelector(`#running-games li[data-game-id="${id}"] a[href="/?watch=${id}"]`, { timeout: 10000 });
    await carol.click(`#running-games li[data-game-id="${id}"] a[href="/?watch=${id}"]`);
    await carol.waitForSelector('#game-view[data-role="spectator"]');
    check((await carol.textContent("#players")).includes("bob"), "carol sees both players");

    const players = [alice, bob];
    let plies = 0, stepwiseMulti = null, captures = 0, forced = null;
    for (; plies < 150; plies++) {
      const mover = players[plies % 2];
      if (!(await waitTurn(mover))) break;
      const move = await clickMove(mover, rng, { multi: true, probe: true });
      if (move.text.includes("x")) captures += 1;
      if (move.notice?.includes("capture is mandatory")) {
        check(move.text.includes("x"), `"${move.notice}", then ${move.text}`);
        forced = forced ?? move.notice;
      }
      if (isMultiJump(move.text) && move.stepwise && !stepwiseMulti) stepwiseMulti = move.text;
      const list = await moveList(mover);
      for (const [page, name] of [[carol, "carol"], [players[(plies + 1) % 2], "the opponent"]]) {
        const seen = await waitMoves(page, list.length);
        check(same(seen, list), `${name} sees ${seen.join(" ")}, the mover ${list.join(" ")}`);
      }
      await checkBoard(carol, "carol");
      if (stepwiseMulti && forced && plies >= 12 && plies % 2 === 0) { plies++; break; }  // White to move next
      if (plies === 8) await shot(carol, "spectator");
    }
    check(stepwiseMulti, `no multi-jump clicked square by square in ${plies} plies`);
    check(forced, `no piece said a capture was mandatory in ${plies} plies`);
    await checkBoard(alice, "alice");
    await checkBoard(bob, "bob");

    // White resigns; all three see it.
    if (await bob.isVisible("#resign")) {
      await bob.click("#resign");
    }
    for (const page of [alice, bob, carol]) await page.waitForSelector("#result:not([hidden])");
    const results = await Promise.all([alice, bob, carol].map(async (p) => (await p.textContent("#result")).trim()));
    check(results[0] === "You win! White resigned.", `alice: ${results[0]}`);
    check(results[1] === "You lose. White resigned.", `bob: ${results[1]}`);
    check(results[2] === "Black (alice) wins. White resigned.", `carol: ${results[2]}`);
    check(await carol.isHidden("#rematch") && await carol.isHidden("#play-again"), "a spectator gets no rematch");
    await shot(carol, "spectator-over");

    if (pdn) {
      const [download] = await Promise.all([alice.waitForEvent("download"), alice.click("#download-pdn")]);
      await download.saveAs(pdn);
    }

    // A rematch with the colours swapped: alice is White now; bob joins by the new link.
    await alice.click("#rematch");
    await alice.waitForSelector('#game-view[data-you="1"] #share:not([hidden])');
    const rematch = await alice.inputValue("#share-link");
    check(rematch !== link, "the rematch is a new game");
    await bob.goto(rematch);
    await bob.click("#join-button");
    await bob.waitForSelector('#game-view[data-you="0"]');
    check(await bob.getAttribute("#board svg", "data-white-below") === "false", "bob plays Black from the bottom");
    await clickMove(bob, rng);
    await waitMoves(alice, 1);
    await shot(alice, "rematch");

    const errors = [alice, bob, carol].flatMap((p) => p.errors);
    check(errors.length === 0, errors.join("; "));
    return `${plies} plies watched move by move, ${captures} captures, multi-jump ${stepwiseMulti} clicked square by square, "${forced}"`;
  } finally {
    await server.stop();
  }
});
