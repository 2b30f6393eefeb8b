// Times the editor in headless Chromium, the way a user works it: a joint dragged across the
// canvas on the built-in sample and on a ~20k-vertex mesh (each frame: Stage 1, the upload, the
// draw), and the time from release to the refined mesh (Stage 2, fine tuning, overlap check).
// Usage: node scripts/edit-bench.mjs [URL] (the page served by `vite preview`, see bench.sh).
import { chromium } from "playwright-core";
import { execSync } from "node:child_process";
import { PNG } from "pngjs";

const executablePath = process.env.CHROMIUM_PATH ?? execSync("command -v chromium", { encoding: "utf8" }).trim();
const url = process.argv[2] ?? "http://127.0.0.1:4173/?test";
const common = ["--no-sandbox", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--enable-unsafe-swiftshader"];
const backends = {
  webgpu: [...common, "--enable-unsafe-webgpu", "--enable-features=Vulkan", "--use-angle=swiftshader", "--use-vulkan=swiftshader"],
  webgl: common,
};

/** A big stick-figure picture (capsules on white), for a mesh of about 20k vertices. */
function bigFigure(size) {
  const png = new PNG({ width: size, height: size });
  const s = size / 512;
  const caps = [
    [256, 90, 256, 300, 60], [256, 160, 120, 300, 22], [256, 160, 392, 300, 22],
    [236, 300, 200, 470, 26], [276, 300, 312, 470, 26], [256, 70, 256, 80, 55],
  ].map((c) => c.map((v) => v * s));
  const dist = (px, py, [ax, ay, bx, by]) => {
    const dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy || 1;
    const t = Math.max(0, Math.min(1, ((px - ax) * dx + (py - ay) * dy) / l2));
    return Math.hypot(px - ax - t * dx, py - ay - t * dy);
  };
  for (let y = 0; y < size; y++) {
    for (let x = 0; x < size; x++) {
      const inside = caps.some((c) => dist(x, y, c) < c[4]);
      const i = (y * size + x) * 4;
      png.data[i] = inside ? 200 : 255;
      png.data[i + 1] = inside ? 90 : 255;
      png.data[i + 2] = inside ? 60 : 255;
      png.data[i + 3] = 255;
    }
  }
  return PNG.sync.write(png);
}

async function measure(page, label) {
  return page.evaluate(async (label) => {
    const { engine } = window.skelanim;
    const joints = engine.joints();
    // The joint furthest from the first (a limb's end), dragged along a circle about its start.
    let j = 0, far = -1;
    joints.forEach((p, k) => {
      const d = Math.hypot(p[0] - joints[0][0], p[1] - joints[0][1]);
      if (d > far) { far = d; j = k; }
    });
    const [x0, y0] = joints[j];
    const r = far * 0.25;
    const frame = () => new Promise((ok) => requestAnimationFrame(() => ok()));
    const work = [], intervals = [], refine = [], idle = [];
    // What this browser's frame loop gives with nothing to do: the ceiling for any page.
    let prev = performance.now();
    for (let k = 0; k < 60; k++) {
      await frame();
      const now = performance.now();
      idle.push(now - prev);
      prev = now;
    }
    for (let rep = 0; rep < 5; rep++) {
      engine.beginPose();
      let last = performance.now();
      for (let k = 1; k <= 40; k++) {
        // Half a turn, so the drag ends away from where it began.
        const a = (k / 40) * Math.PI;
        const t0 = performance.now();
        engine.dragJoint(j, x0 + r * Math.sin(a), y0 - r * (1 - Math.cos(a)) * 0.5, false);
        engine.render();
        work.push(performance.now() - t0);
        await frame();
        const now = performance.now();
        intervals.push(now - last);
        last = now;
      }
      const t0 = performance.now();
      engine.commitPose("drag");
      refine.push(performance.now() - t0);
      engine.undo();
    }
    const s = engine.stats();
    const med = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];
    const p95 = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length * 0.95)];
    const t = engine.timings();
    return `${label}: ${s.vertices} vertices · drag frame work median ${med(work).toFixed(2)} ms (p95 ${p95(work).toFixed(2)}) · ` +
      `frame interval median ${med(intervals).toFixed(1)} ms = ${(1000 / med(intervals)).toFixed(0)} fps ` +
      `(idle page ${med(idle).toFixed(1)} ms) · ` +
      `release → refined median ${med(refine).toFixed(1)} ms · live Stage 2 while dragging: ${t.live_stage2 ? "on" : "off"}`;
  }, label);
}

for (const [name, args] of Object.entries(backends)) {
  const browser = await chromium.launch({ executablePath, args });
  try {
    const [vw, vh] = (process.env.VIEWPORT ?? "1200x800").split("x").map(Number);
    const page = await browser.newPage({ viewport: { width: vw, height: vh } });
    await page.goto(url);
    await page.waitForSelector("body[data-ready='1']", { timeout: 120_000 });
    console.log(`[${name}] ${await measure(page, "sample, default density")}`);
    const bytes = [...bigFigure(1400)];
    const summary = await page.evaluate(async (bytes) => {
      const { engine } = window.skelanim;
      engine.openFile(new Uint8Array(bytes));
      engine.setDensity(6);
      engine.autoRig();
      engine.setMode("pose");
      return engine.stats().vertices;
    }, bytes);
    void summary;
    console.log(`[${name}] ${await measure(page, "1400 px figure at density 6")}`);
  } finally {
    await browser.close();
  }
}
