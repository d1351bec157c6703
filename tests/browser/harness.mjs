// What the web client's browser tests share: the real server (`tabula serve`
// started on a free port, stopped with SIGTERM, started again on the same port
// and database), pages with their errors collected, screenshots, a seeded
// random number generator and checks that fail with a message.
import { spawn } from "node:child_process";
import { mkdirSync } from "node:fs";
import { join } from "node:path";
import { launchBrowser } from "./chromium.mjs";

export function check(condition, message) {
  if (!condition) throw new Error(message);
}

// Command-line arguments as name=value pairs: binary=..., shots=..., db=...
export function args() {
  const result = {};
  for (const arg of process.argv.slice(2)) {
    const at = arg.indexOf("=");
    if (at > 0) result[arg.slice(0, at)] = arg.slice(at + 1);
  }
  return result;
}

const running = new Set();  // servers to kill if a test ends early

// `tabula serve` on `port` (0: a free one). Resolves once it prints its URL.
export function startServer(binary, { port = 0, db = "", extra = [] } = {}) {
  const child = spawn(binary, ["serve", "--port", String(port), "--db", db, "--threads", "1", ...extra],
    { stdio: ["ignore", "pipe", "pipe"] });
  running.add(child);
  child.on("exit", () => running.delete(child));
  let log = "";
  child.stderr.on("data", (chunk) => { log += chunk; });
  return new Promise((resolve, reject) => {
    let out = "";
    const timer = setTimeout(() => reject(new Error(`tabula serve printed no URL: ${out}${log}`)), 20000);
    child.on("exit", (code) => reject(new Error(`tabula serve exited with ${code}: ${out}${log}`)));
    child.stdout.on("data", (chunk) => {
      out += chunk;
      const match = out.match(/open (http:\/\/127\.0\.0\.1:(\d+)\/)/);
      if (!match) return;
      clearTimeout(timer);
      child.removeAllListeners("exit");
      const exited = new Promise((done) => child.on("exit", (code, signal) => done({ code, signal })));
      resolve({
        url: match[1], port: Number(match[2]), child, log: () => log,
        // SIGTERM; resolves with the exit code.
        stop: async () => { child.kill("SIGTERM"); return (await exited).code; },
      });
    });
  });
}

// A page in a fresh context (its own player), 1200x900, with errors collected.
export async function newPage(browser, name) {
  const context = await browser.newContext({ viewport: { width: 1200, height: 900 }, acceptDownloads: true });
  const page = await context.newPage();
  page.errors = [];
  page.on("pageerror", (error) => page.errors.push(`${name}: ${error.message}`));
  return page;
}

export function screenshots(dir) {
  if (dir) mkdirSync(dir, { recursive: true });
  return async (page, name) => { if (dir) await page.screenshot({ path: join(dir, `${name}.png`) }); };
}

// mulberry32: a small seeded generator, so a failing run can be replayed.
export function random(seed) {
  let a = seed >>> 0;
  const next = () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
  return { next, pick: (items) => items[Math.floor(next() * items.length)] };
}

// Runs `body(browser)`, prints "NAME: ok ..." or the failure, and exits 0 or 1.
export async function main(name, body) {
  const browser = await launchBrowser();
  let code = 1;
  try {
    const summary = await body(browser);
    console.log(`${name}: ok${summary ? ` (${summary})` : ""}`);
    code = 0;
  } catch (error) {
    console.error(`${name}: ${error.stack ?? error.message}`);
  } finally {
    await browser.close().catch(() => {});
    for (const child of running) child.kill("SIGKILL");
  }
  process.exit(code);
}
