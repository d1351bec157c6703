// Debian's headless Chromium (/usr/bin/chromium) through npm's playwright-core,
// with the flags the browser tests use. launchChromium(): one persistent context
// on a fresh profile that close() removes. launchBrowser(): a browser for
// several contexts (each its own localStorage: one player per context).
import { chromium } from "playwright-core";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

const options = {
  executablePath: "/usr/bin/chromium",
  headless: true,
  args: [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--no-first-run", "--disable-quic", "--disable-component-update", "--disable-sync",
  ],
};

export async function launchChromium() {
  const profile = mkdtempSync(join(tmpdir(), "tabula-chromium-"));
  const context = await chromium.launchPersistentContext(profile, options);
  return {
    context,
    close: async () => {
      await context.close();
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

export async function launchBrowser() {
  return chromium.launch(options);
}
