// Opens pictures in the page as a user would (the Open… file input) in headless Chromium, then
// presses Auto rig, and prints per picture: the time from choosing the file to the model on the
// status line, the time Auto rig took, and the longest gap between animation frames meanwhile
// (the page's thread blocked). With `vite preview` serving dist/:
//   node scripts/open-bench.mjs PICTURE... [--url http://127.0.0.1:4173/]
import { chromium } from "playwright-core";
import { execSync } from "node:child_process";
import { readFileSync } from "node:fs";
import { basename } from "node:path";
import { watchFrames } from "./page-frames.mjs";

const args = process.argv.slice(2);
const at = args.indexOf("--url");
const url = at >= 0 ? args.splice(at, 2)[1] : "http://127.0.0.1:4173/";
if (args.length === 0) {
  console.error("usage: node scripts/open-bench.mjs PICTURE... [--url URL]");
  process.exit(2);
}
const executablePath = process.env.CHROMIUM_PATH ?? execSync("command -v chromium", { encoding: "utf8" }).trim();
const browser = await chromium.launch({
  executablePath,
  // As the WebGL2 browser tests run it (playwright.config.ts).
  args: ["--no-sandbox", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--enable-unsafe-swiftshader"],
});
const rows = [];
try {
  for (const file of args) {
    const page = await browser.newPage();
    await page.goto(`${url}?test`);
    await page.waitForSelector("body[data-ready='1']", { timeout: 120_000 });
    // The page settles first (the model worker compiles its wasm), so only the open is timed.
    await page.waitForTimeout(3000);
    await page.evaluate(watchFrames);
    const before = await page.evaluate(() => document.body.dataset.revision);
    const t0 = Date.now();
    await page.locator("#open-file").setInputFiles({ name: basename(file), mimeType: "image/jpeg", buffer: readFileSync(file) });
    await page.waitForFunction((r) => document.body.dataset.revision !== r && /vertices/.test(document.getElementById("status")?.textContent ?? ""), before, { timeout: 120_000 });
    const openMs = Date.now() - t0;
    const openGap = await page.evaluate(() => window.__gap);
    await page.evaluate(() => (window.__gap = 0));
    const t1 = Date.now();
    await page.getByRole("button", { name: "Auto rig" }).click();
    await page.waitForSelector("#tool-pose[aria-pressed='true']", { timeout: 120_000 });
    const rigMs = Date.now() - t1;
    const rigGap = await page.evaluate(() => window.__gap);
    const status = await page.locator("#status").textContent();
    const message = await page.locator("#message").textContent();
    rows.push({ picture: basename(file), open_ms: openMs, open_longest_frame_gap_ms: Math.round(openGap), auto_rig_ms: rigMs, rig_longest_frame_gap_ms: Math.round(rigGap), status: status?.trim(), message: message?.trim() || undefined });
    await page.close();
  }
} finally {
  await browser.close();
}
console.log(JSON.stringify(rows, null, 2));
