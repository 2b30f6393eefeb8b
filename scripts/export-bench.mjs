// Times the page's exports in headless Chromium as a user runs them: the built-in sample with two
// keys, a 48-frame timeline, 512×512 frames over transparency, Export GIF, APNG, sprite sheet and
// video clicked and timed from the click to the download (the page's own figure,
// data-export-ms), the file's size, and the longest gap between animation frames while each runs
// (how long the page froze at most); the GIF again without its changed-area option.
// Also playback at 24 fps (the frames a second really shown), and the autosave of a 1024² and a
// 12 MP picture (the longest frame gap while it saves).
// Usage: node scripts/export-bench.mjs [URL] (the page served by `vite preview`).
import { chromium } from "playwright-core";
import { execSync } from "node:child_process";
import { statSync } from "node:fs";
import { PNG } from "pngjs";
import { watchFrames } from "./page-frames.mjs";

const executablePath = process.env.CHROMIUM_PATH ?? execSync("command -v chromium", { encoding: "utf8" }).trim();
const url = process.argv[2] ?? "http://127.0.0.1:4173/?test";
const common = ["--no-sandbox", "--disable-quic", "--no-first-run", "--enable-unsafe-swiftshader"];
const backends = {
  webgpu: [...common, "--enable-unsafe-webgpu", "--enable-features=Vulkan", "--use-angle=swiftshader", "--use-vulkan=swiftshader"],
  webgl: common,
};


async function key(page, frame, to) {
  await page.locator(`#frames [data-frame="${frame}"]`).click();
  const rev = Number(await page.locator("body").getAttribute("data-revision"));
  const [hx, hy] = await page.evaluate(() => window.skelanim.engine.toCss(window.skelanim.engine.joints()[8]));
  const [tx, ty] = await page.evaluate((p) => window.skelanim.engine.toCss(p), to);
  const box = await page.locator("#view").boundingBox();
  await page.mouse.move(box.x + hx, box.y + hy);
  await page.mouse.down();
  await page.mouse.move(box.x + tx, box.y + ty, { steps: 8 });
  await page.mouse.up();
  await page.waitForFunction((r) => Number(document.body.dataset.revision) > r, rev);
}

async function exportOnce(page, button) {
  await page.evaluate(() => { window.__gap = 0; delete document.body.dataset.exportMs; });
  const download = page.waitForEvent("download", { timeout: 120_000 });
  await page.getByRole("button", { name: button }).click();
  await page.waitForFunction(() => document.body.dataset.exportMs !== undefined, null, { timeout: 120_000 });
  const d = await download;
  const bytes = statSync(await d.path()).size;
  const r = await page.evaluate(() => ({ ms: Number(document.body.dataset.exportMs), gap: window.__gap }));
  return { ...r, bytes, name: d.suggestedFilename() };
}

const browser = await chromium.launch({ executablePath, headless: true, args: backends[process.env.BACKEND ?? "webgpu"] });
try {
  const page = await browser.newPage({ viewport: { width: 1200, height: 800 }, acceptDownloads: true });
  await page.goto(url);
  await page.waitForSelector("body[data-ready='1']", { timeout: 60_000 });
  await page.evaluate(watchFrames);
  await page.locator("#length").fill("48");
  await page.locator("#length").press("Enter");
  await key(page, 0, [470, 140]);
  await key(page, 24, [470, 420]);
  await page.locator("#export-width").fill("512");
  await page.locator("#export-height").fill("512");
  const backend = await page.locator("#renderer").textContent();
  // Playback at 24 fps: how many frames a second the page really shows over 3 seconds.
  await page.locator("#fps").fill("24");
  await page.locator("#fps").press("Enter");
  await page.locator("#play").click();
  const shown = await page.evaluate(async () => {
    const seen = [];
    const t0 = performance.now();
    let last = -1;
    while (performance.now() - t0 < 3000) {
      await new Promise((ok) => requestAnimationFrame(ok));
      const f = Number(window.skelanim.store.state.summary.frame);
      if (f !== last) seen.push(performance.now());
      last = f;
    }
    return seen.length / ((seen[seen.length - 1] - seen[0]) / 1000);
  });
  await page.locator("#play").click();
  console.log(`${backend}: playback at 24 fps on the sample shows ${shown.toFixed(1)} frames a second`);
  // BUTTONS="Export GIF,Export sprite sheet" times only those (an older build has no others).
  const buttons = process.env.BUTTONS?.split(",") ?? ["Export GIF", "Export APNG", "Export sprite sheet", "Export video"];
  for (const button of buttons) {
    const r = await exportOnce(page, button);
    console.log(`${backend}: ${button}, 48 frames at 512×512: ${r.ms} ms, ${r.name} ${r.bytes} bytes, longest frame gap ${r.gap.toFixed(0)} ms`);
  }
  // The GIF again without its changed-area option (an older build has none).
  if ((await page.locator("#export-options").count()) > 0) {
    await page.locator("#export-options summary").click();
    await page.locator('[data-setting="gif.changed"]').uncheck();
    const whole = await exportOnce(page, "Export GIF");
    console.log(`${backend}: Export GIF without the changed-area option: ${whole.ms} ms, ${whole.bytes} bytes`);
    // Over a colour each frame need only hold what changed from the last.
    await page.locator("#export-transparent").uncheck();
    const opaque = await exportOnce(page, "Export GIF");
    await page.locator('[data-setting="gif.changed"]').check();
    const cut = await exportOnce(page, "Export GIF");
    console.log(`${backend}: Export GIF over white: ${opaque.bytes} bytes whole frames, ${cut.bytes} bytes changed areas (${opaque.ms} / ${cut.ms} ms)`);
    await page.locator("#export-transparent").check();
  }
  // SAVES=0 leaves out the autosave timings.
  if (process.env.SAVES === "0") throw new Error("done");
  // Autosave of a 1024² and a 12 MP picture: open it, then watch the frames while the save runs.
  for (const [w, h] of [[1024, 1024], [4000, 3000]]) {
    const big = new PNG({ width: w, height: h });
    for (let i = 0; i < big.data.length; i += 4) {
      const x = (i / 4) % w, y = Math.floor(i / 4 / w);
      const inside = Math.hypot(x - w / 2, y - h / 2) < 0.37 * Math.min(w, h);
      big.data[i] = inside ? (x * 7) & 255 : 255;
      big.data[i + 1] = inside ? (y * 5) & 255 : 255;
      big.data[i + 2] = inside ? 90 : 255;
      big.data[i + 3] = 255;
    }
    const name = `big-${w}x${h}.png`;
    await page.locator("#open-file").setInputFiles({ name, mimeType: "image/png", buffer: PNG.sync.write(big) });
    await page.waitForFunction((n) => document.body.dataset.saved !== undefined && window.skelanim.store.state.label === n, name, { timeout: 120_000 });
    // Now a save that writes the picture's bytes again (as after opening one), timed on its own:
    // the next change is saved with the picture, and the frame gaps are watched meanwhile.
    await page.waitForTimeout(500);
    await page.evaluate(() => { window.skelanim.autosave.savedPicture = -1; window.__gap = 0; });
    await page.locator('#frames [data-frame="3"]').click();
    const rev = await page.evaluate(() => window.skelanim.store.state.summary.revision);
    await page.waitForFunction((r) => document.body.dataset.saved === `${r}:3`, rev, { timeout: 60_000 });
    const gap = await page.evaluate(() => window.__gap);
    const saveMs = await page.evaluate(() => window.skelanim.autosave.lastSaveMs);
    console.log(`${backend}: autosave of a ${w}×${h} picture: ${saveMs.toFixed(1)} ms to prepare, longest frame gap ${gap.toFixed(0)} ms`);
  }
} catch (e) {
  if (e.message !== "done") throw e;
} finally {
  await browser.close();
}
