// Time to the first drawn frame: opens the page in headless Chromium, each time in a fresh
// browser context (nothing cached, no service worker), and prints, per renderer, the median time
// from navigation start to the first frame with the sample fully drawn, and to the wasm answering.
// With `vite preview` serving dist/ (the production build):
//   node scripts/start-bench.mjs [--url http://127.0.0.1:4173/] [--runs 7]
import { chromium } from "playwright-core";
import { execSync } from "node:child_process";

const args = process.argv.slice(2);
const opt = (name, fallback) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : fallback;
};
const url = opt("--url", "http://127.0.0.1:4173/");
const runs = Number(opt("--runs", "7"));
const executablePath = process.env.CHROMIUM_PATH ?? execSync("command -v chromium", { encoding: "utf8" }).trim();
const common = ["--no-sandbox", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--enable-unsafe-swiftshader"];
const renderers = {
  webgpu: [...common, "--enable-unsafe-webgpu", "--enable-features=Vulkan", "--use-angle=swiftshader", "--use-vulkan=swiftshader"],
  webgl: common,
};
const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];

const out = {};
for (const [name, flags] of Object.entries(renderers)) {
  const browser = await chromium.launch({ executablePath, args: flags });
  const first = [];
  const wasm = [];
  let backend = "";
  try {
    for (let r = 0; r < runs; r++) {
      const context = await browser.newContext({ serviceWorkers: "block", viewport: { width: 1000, height: 760 } });
      const page = await context.newPage();
      await page.goto(url);
      await page.waitForFunction(() => performance.getEntriesByName("skelanim-first-frame").length > 0, null, { timeout: 60_000 });
      const t = await page.evaluate(() => {
        const wasm = performance.getEntriesByType("resource").find((e) => e.name.endsWith(".wasm"));
        return {
          first: performance.getEntriesByName("skelanim-first-frame")[0].startTime,
          wasm: wasm ? wasm.responseEnd : NaN,
          backend: document.body.dataset.renderer ?? "",
        };
      });
      first.push(t.first);
      wasm.push(t.wasm);
      backend = t.backend;
      await context.close();
    }
  } finally {
    await browser.close();
  }
  out[name] = { backend, runs, first_frame_median_ms: Math.round(median(first)), first_frame_max_ms: Math.round(Math.max(...first)), wasm_loaded_median_ms: Math.round(median(wasm)) };
}
console.log(JSON.stringify(out, null, 2));
