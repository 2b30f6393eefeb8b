// Helpers for the browser tests: pictures made on the fly, and reading what the canvas shows.
import { expect, type Page } from "@playwright/test";
import { PNG } from "pngjs";

/** A PNG of `w`×`h` pixels coloured by `f` (RGBA). */
export function makePng(w: number, h: number, f: (x: number, y: number) => [number, number, number, number]): Buffer {
  const png = new PNG({ width: w, height: h });
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const i = (y * w + x) * 4;
      const [r, g, b, a] = f(x, y);
      png.data[i] = r;
      png.data[i + 1] = g;
      png.data[i + 2] = b;
      png.data[i + 3] = a;
    }
  }
  return PNG.sync.write(png);
}

/** A magenta star on a white background: nothing like the sample character. */
export function magentaStar(): Buffer {
  return makePng(300, 300, (x, y) => {
    const dx = x - 150;
    const dy = y - 150;
    const r = Math.hypot(dx, dy);
    const a = Math.atan2(dy, dx);
    const edge = 70 + 50 * Math.cos(5 * a);
    return r < edge ? [200, 0, 200, 255] : [255, 255, 255, 255];
  });
}

export interface CanvasLook {
  /** Share of pixels that are not the view's background. */
  drawn: number;
  /** Share of magenta pixels (the test picture's colour, absent from the sample and overlays). */
  magenta: number;
  /** Share of skin-coloured pixels (the sample character's face and hands). */
  skin: number;
}

/** What the canvas shows right now, from a real screenshot of it. */
export async function look(page: Page): Promise<CanvasLook> {
  const png = PNG.sync.read(await page.locator("#view").screenshot());
  let drawn = 0;
  let magenta = 0;
  let skin = 0;
  const n = png.width * png.height;
  for (let i = 0; i < n; i++) {
    const r = png.data[i * 4];
    const g = png.data[i * 4 + 1];
    const b = png.data[i * 4 + 2];
    // Background is (237, 240, 245).
    if (Math.abs(r - 237) + Math.abs(g - 240) + Math.abs(b - 245) > 30) drawn++;
    if (r > 150 && g < 70 && b > 150) magenta++;
    if (Math.abs(r - 244) < 18 && Math.abs(g - 204) < 22 && Math.abs(b - 166) < 22) skin++;
  }
  return { drawn: drawn / n, magenta: magenta / n, skin: skin / n };
}

/** Loads the page and waits until the renderer has drawn the sample. */
export async function openPage(page: Page): Promise<void> {
  const errors: string[] = [];
  page.on("pageerror", (e) => errors.push(e.message));
  await page.goto("/");
  await expect(page.locator("body")).toHaveAttribute("data-ready", "1", { timeout: 60_000 });
  expect(errors).toEqual([]);
  await expect.poll(async () => (await look(page)).drawn).toBeGreaterThan(0.05);
}

export function vertexCount(status: string): number {
  const m = /(\d+) vertices/.exec(status);
  return m ? Number(m[1]) : NaN;
}
