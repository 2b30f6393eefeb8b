// Helpers for the browser tests: pictures made on the fly, and reading what the canvas shows.
import { expect, type Page } from "@playwright/test";
import { readFileSync } from "node:fs";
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

/** Loads the page (with its test hook, and `query` such as "&watchdog=3000") and waits until
 * the renderer has drawn the sample. */
export async function openPage(page: Page, query = ""): Promise<void> {
  const errors: string[] = [];
  page.on("pageerror", (e) => errors.push(e.message));
  await page.goto(`/?test${query}`);
  await expect(page.locator("body")).toHaveAttribute("data-ready", "1", { timeout: 60_000 });
  expect(errors).toEqual([]);
  await expect.poll(async () => (await look(page)).drawn).toBeGreaterThan(0.05);
}

export function vertexCount(status: string): number {
  const m = /(\d+) vertices/.exec(status);
  return m ? Number(m[1]) : NaN;
}

/** The canvas as raw RGBA, from a real screenshot. */
export async function pixels(page: Page): Promise<PNG> {
  return PNG.sync.read(await page.locator("#view").screenshot());
}

/** Share of pixels that differ noticeably between two screenshots of the canvas. */
export function difference(a: PNG, b: PNG): number {
  if (a.width !== b.width || a.height !== b.height) return 1;
  let n = 0;
  for (let i = 0; i < a.data.length; i += 4) {
    const d = Math.abs(a.data[i] - b.data[i]) + Math.abs(a.data[i + 1] - b.data[i + 1]) + Math.abs(a.data[i + 2] - b.data[i + 2]);
    if (d > 40) n++;
  }
  return n / (a.width * a.height);
}

/** Where joint `j` is drawn now, in page pixels (asked of the page's test hook). */
export async function jointOnPage(page: Page, j: number): Promise<[number, number]> {
  const p = await page.evaluate((j) => {
    const e = (window as unknown as { skelanim: { engine: { joints(): [number, number][]; toCss(p: [number, number]): [number, number] } } }).skelanim.engine;
    return e.toCss(e.joints()[j]);
  }, j);
  const box = await page.locator("#view").boundingBox();
  if (!box) throw new Error("no canvas");
  return [box.x + p[0], box.y + p[1]];
}

/** Where an image point is on the page. */
export async function imageOnPage(page: Page, x: number, y: number): Promise<[number, number]> {
  const p = await page.evaluate(([x, y]) => {
    const e = (window as unknown as { skelanim: { engine: { toCss(p: [number, number]): [number, number] } } }).skelanim.engine;
    return e.toCss([x, y]);
  }, [x, y]);
  const box = await page.locator("#view").boundingBox();
  if (!box) throw new Error("no canvas");
  return [box.x + p[0], box.y + p[1]];
}

/** Presses the mouse at `from`, moves to `to` in `steps` events, and lets go (unless `hold`). */
export async function drag(page: Page, from: [number, number], to: [number, number], steps = 12, hold = false): Promise<void> {
  await page.mouse.move(from[0], from[1]);
  await page.mouse.down();
  for (let k = 1; k <= steps; k++) {
    await page.mouse.move(from[0] + ((to[0] - from[0]) * k) / steps, from[1] + ((to[1] - from[1]) * k) / steps);
  }
  if (!hold) await page.mouse.up();
}

/** The area readout as a percentage. */
export async function areaPercent(page: Page): Promise<number> {
  const t = (await page.locator("#area").textContent()) ?? "";
  const m = /Area ([\d.]+)%/.exec(t);
  return m ? Number(m[1]) : NaN;
}

/** Waits until the document's revision is past `rev`. */
export async function revisionAbove(page: Page, rev: number): Promise<void> {
  await expect.poll(async () => Number(await page.locator("body").getAttribute("data-revision"))).toBeGreaterThan(rev);
}

export async function revision(page: Page): Promise<number> {
  return Number(await page.locator("body").getAttribute("data-revision"));
}

/** Waits until the autosave has written the document as it is now. */
export async function savedNow(page: Page): Promise<void> {
  const now = await revision(page);
  await expect.poll(async () => (await page.locator("body").getAttribute("data-saved")) ?? "").toMatch(new RegExp(`^${now}:`));
}

const frameCell = (page: Page, f: number) => page.locator(`#frames [data-frame="${f}"]`);

/** The sample with its right hand keyed up at frame 0 and down at frame 6, on a 7-frame
 * timeline, to export at 160×160. */
export async function twoKeys(page: Page): Promise<void> {
  await openPage(page);
  for (const [f, y] of [[0, 140], [6, 420]] as const) {
    await frameCell(page, f).click();
    const rev = await revision(page);
    await drag(page, await jointOnPage(page, 8), await imageOnPage(page, 470, y), 8);
    await revisionAbove(page, rev);
  }
  await page.locator("#length").fill("7");
  await page.locator("#length").press("Enter");
  await expect(page.locator("#frames .frame")).toHaveCount(7);
  await page.locator("#export-width").fill("160");
  await page.locator("#export-height").fill("160");
}

/** Clicks `button` and collects the `count` files it downloads, by name. */
export async function downloads(page: Page, button: string, count: number): Promise<Map<string, Buffer>> {
  const files = new Map<string, Buffer>();
  const got = new Promise<void>((resolve) => {
    page.on("download", async (d) => {
      files.set(d.suggestedFilename(), readFileSync(await d.path()));
      if (files.size === count) resolve();
    });
  });
  await page.getByRole("button", { name: button }).click();
  await got;
  return files;
}


/** The entries of a zip, read from its local file headers: name, compression method, data. */
export function zipEntries(zip: Buffer): { name: string; method: number; data: Buffer }[] {
  const out = [];
  let at = 0;
  while (zip.readUInt32LE(at) === 0x04034b50) {
    const method = zip.readUInt16LE(at + 8);
    const size = zip.readUInt32LE(at + 18);
    const nameLength = zip.readUInt16LE(at + 26);
    const extra = zip.readUInt16LE(at + 28);
    const name = zip.subarray(at + 30, at + 30 + nameLength).toString();
    const start = at + 30 + nameLength + extra;
    out.push({ name, method, data: zip.subarray(start, start + size) });
    at = start + size;
  }
  return out;
}

/** Distance from `p` to the capsule from `a` to `b` of radius `r` (negative inside). */
export function capsule(p: [number, number], a: [number, number], b: [number, number], r: number): number {
  const [abx, aby] = [b[0] - a[0], b[1] - a[1]];
  const t = Math.max(0, Math.min(1, ((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / Math.max(1e-6, abx * abx + aby * aby)));
  return Math.hypot(p[0] - a[0] - abx * t, p[1] - a[1] - aby * t) - r;
}

type Pt = [number, number];

/** A 900×700 phone photo of a pencil drawing on a sheet of paper (`sheet`: x0, y0, x1, y1)
 * lying on a table: the paper's shade at each pixel is `paper`, and the pencil lines, `line` px
 * wide each side and `ink` of the paper's shade, outline the capsules `[a, b, radius]`. */
export function sheetPhoto(sheet: [number, number, number, number], paper: (x: number, y: number) => number, capsules: [Pt, Pt, number][], line: number, ink: number): Buffer {
  const [x0, y0, x1, y1] = sheet;
  return makePng(900, 700, (x, y) => {
    if (!(x >= x0 && x < x1 && y >= y0 && y < y1)) return [95, 70, 45, 255];
    const shade = paper(x, y);
    const p: Pt = [x, y];
    const d = Math.min(...capsules.map(([a, b, r]) => capsule(p, a, b, r)));
    const v = Math.abs(d) < line ? shade * ink : shade;
    return [v, v, v - 6, 255];
  });
}

/** A phone photo of a pencil figure on a sheet of paper lying on a table, lit unevenly. */
export function pencilPhoto(): Buffer {
  return sheetPhoto(
    [150, 40, 750, 680],
    (x) => 246 - (60 * (x - 150)) / 600,
    [
      [[450, 150], [450, 150], 45],
      [[450, 230], [450, 400], 55],
      [[420, 250], [300, 340], 18],
      [[480, 250], [600, 340], 18],
      [[430, 420], [390, 620], 20],
      [[470, 420], [510, 620], 20],
    ],
    2,
    0.4,
  );
}
