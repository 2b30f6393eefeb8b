// Opens the wasm timing page (bench.html, served by `vite preview` from dist/) in headless
// Chromium and prints its timings.
import { chromium } from "playwright-core";
import { execSync } from "node:child_process";

const executablePath = process.env.CHROMIUM_PATH ?? execSync("command -v chromium", { encoding: "utf8" }).trim();
const browser = await chromium.launch({
  executablePath,
  args: ["--no-sandbox", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
try {
  const page = await browser.newPage();
  await page.goto(process.argv[2] ?? "http://127.0.0.1:4173/bench.html");
  await page.waitForSelector("body[data-done='1']", { timeout: 300_000 });
  console.log(await page.locator("#result").textContent());
} finally {
  await browser.close();
}
