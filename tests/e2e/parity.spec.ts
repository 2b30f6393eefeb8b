// The page and the CLI give the same animation: a project saved from the page, exported there as
// PNG frames, and the same project through `skelanim animate --frames`, frame for frame. The two
// renderers differ (the browser's WebGPU or WebGL2 on SwiftShader, the CLI's native wgpu), so a
// pixel may differ a little along an edge; the frames must otherwise be the same.
import { expect, test } from "@playwright/test";
import { spawnSync } from "node:child_process";
import { existsSync, mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { PNG } from "pngjs";
import { downloads, twoKeys, zipEntries } from "./helpers";

/** The CLI `cargo test` built (SKELANIM_BIN to use another). */
const cli = process.env.SKELANIM_BIN ?? join(process.cwd(), "target/debug/skelanim");

test("skelanim animate renders a page's project as the page's export does, frame for frame", async ({ page }) => {
  expect(existsSync(cli), `${cli} is missing: build it with cargo build (npm test does)`).toBe(true);
  test.setTimeout(180_000);
  await twoKeys(page);
  const zip = (await downloads(page, "Export PNG frames", 1)).get("frames.zip") ?? Buffer.alloc(0);
  const fromPage = zipEntries(zip).map((e) => PNG.sync.read(e.data));
  const project = (await downloads(page, "Save project", 1)).get("character.skelanim.json") ?? Buffer.alloc(0);
  const dir = mkdtempSync(join(tmpdir(), "parity-"));
  writeFileSync(join(dir, "p.skelanim.json"), project);
  const run = spawnSync(cli, ["animate", join(dir, "p.skelanim.json"), "--frames", join(dir, "frames")], { encoding: "utf8" });
  expect(run.status, run.stderr).toBe(0);
  expect(fromPage.length).toBe(7);
  for (let k = 0; k < fromPage.length; k++) {
    const a = fromPage[k];
    const b = PNG.sync.read(readFileSync(join(dir, "frames", `frame_000${k}.png`)));
    expect([b.width, b.height]).toEqual([a.width, a.height]);
    let off = 0;
    let sum = 0;
    for (let i = 0; i < a.data.length; i += 4) {
      // Colour counts only where a pixel shows: a transparent pixel's colour is nothing.
      const alpha = Math.abs(a.data[i + 3] - b.data[i + 3]);
      const shown = Math.min(a.data[i + 3], b.data[i + 3]) / 255;
      const colour = Math.max(...[0, 1, 2].map((c) => Math.abs(a.data[i + c] - b.data[i + c]))) * shown;
      const d = Math.max(alpha, colour);
      sum += d;
      if (d > 24) off++;
    }
    const pixels = a.width * a.height;
    // Edges may round differently; the picture may not: the bounds sit well below what a
    // frame off by one gives (BENCHMARKS, "Exports through one pipeline").
    expect(off / pixels, `frame ${k}: ${off} pixels differ`).toBeLessThan(0.002);
    expect(sum / pixels, `frame ${k}`).toBeLessThan(0.6);
  }
});
