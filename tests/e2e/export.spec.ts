// Export as a user meets it: two keys on the sample, a short timeline, then Export GIF and Export
// sprite sheet. The GIF must decode with one frame per timeline frame and moving content; the
// atlas must describe the sheet it came with; a size of zero is refused with the work kept.
import { expect, test, type Page } from "@playwright/test";
import { readFileSync } from "node:fs";
import { GifReader } from "omggif";
import { PNG } from "pngjs";
import { drag, imageOnPage, jointOnPage, openPage, revision, revisionAbove } from "./helpers";

const cell = (page: Page, f: number) => page.locator(`#frames [data-frame="${f}"]`);

async function twoKeys(page: Page): Promise<void> {
  await openPage(page);
  for (const [f, y] of [[0, 140], [6, 420]] as const) {
    await cell(page, f).click();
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

async function downloads(page: Page, button: string, count: number): Promise<Map<string, Buffer>> {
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

test("Export GIF downloads a looping GIF with a frame per timeline frame and moving content", async ({ page }) => {
  await twoKeys(page);
  const files = await downloads(page, "Export GIF", 1);
  const gif = new GifReader(new Uint8Array(files.get("animation.gif") ?? []));
  expect(gif.numFrames()).toBe(7);
  expect(gif.loopCount()).toBe(0);
  expect([gif.width, gif.height]).toEqual([160, 160]);
  const frame = (k: number) => {
    const px = new Uint8Array(160 * 160 * 4);
    gif.decodeAndBlitFrameRGBA(k, px);
    return px;
  };
  const [a, b] = [frame(0), frame(6)];
  let differ = 0;
  let opaque = 0;
  for (let i = 0; i < a.length; i += 4) {
    if (a[i + 3] > 0) opaque++;
    if (a[i] !== b[i] || a[i + 1] !== b[i + 1] || a[i + 2] !== b[i + 2] || a[i + 3] !== b[i + 3]) differ++;
  }
  // The character is drawn (over transparency) and the arm moves between the keys.
  expect(opaque).toBeGreaterThan(160 * 160 * 0.1);
  expect(opaque).toBeLessThan(160 * 160 * 0.9);
  expect(differ).toBeGreaterThan(200);
  expect(gif.frameInfo(1).delay).toBe(8);
  expect(gif.frameInfo(1).disposal).toBe(2);
});

test("Export sprite sheet downloads a sheet and an atlas that describes it; a zero size is refused", async ({ page }) => {
  await twoKeys(page);
  const files = await downloads(page, "Export sprite sheet", 2);
  const sheet = PNG.sync.read(files.get("sheet.png") ?? Buffer.alloc(0));
  const atlas = JSON.parse((files.get("sheet.json") ?? "{}").toString());
  expect(atlas.meta.size).toEqual({ w: sheet.width, h: sheet.height });
  expect(atlas.meta.image).toBe("sheet.png");
  const names = Object.keys(atlas.frames);
  expect(names.length).toBe(7);
  for (const n of names) {
    const f = atlas.frames[n];
    expect(f.frame.w).toBe(160);
    expect(f.frame.x + f.frame.w).toBeLessThanOrEqual(sheet.width);
    expect(f.frame.y + f.frame.h).toBeLessThanOrEqual(sheet.height);
    expect(f.duration).toBe(83);
  }
  expect(atlas.meta.frameTags[0]).toMatchObject({ from: 0, to: 6 });

  await page.locator("#export-width").fill("0");
  await page.getByRole("button", { name: "Export GIF" }).click();
  await expect(page.locator("#message")).toContainText("1 to 4096");
  await expect(page.locator("#message")).toContainText("Your work is kept");
  await expect(page.locator("#frames .frame.key")).toHaveCount(2);
});

/** The entries of a zip, read from its local file headers: name, compression method, data. */
function zipEntries(zip: Buffer): { name: string; method: number; data: Buffer }[] {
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

test("Export PNG frames downloads a zip of stored PNGs, one per timeline frame", async ({ page }) => {
  await twoKeys(page);
  const files = await downloads(page, "Export PNG frames", 1);
  const entries = zipEntries(files.get("frames.zip") ?? Buffer.alloc(0));
  expect(entries.map((e) => e.name)).toEqual([0, 1, 2, 3, 4, 5, 6].map((k) => `frame_000${k}.png`));
  for (const e of entries) {
    expect(e.method).toBe(0);
    const png = PNG.sync.read(e.data);
    expect([png.width, png.height]).toEqual([160, 160]);
  }
});

test("Export video downloads a WebM with VP8 or VP9 frames, or the button says the browser cannot", async ({ page }) => {
  await twoKeys(page);
  const button = page.locator("#export-video");
  await expect(button).toHaveAttribute("title", /WebCodecs|MediaRecorder|neither/);
  if (await button.isDisabled()) {
    await expect(button).toContainText("not in this browser");
    return;
  }
  const files = await downloads(page, "Export video", 1);
  const webm = files.get("animation.webm") ?? Buffer.alloc(0);
  // An EBML header whose document type is webm, and a VP8 or VP9 video track.
  expect([...webm.subarray(0, 4)]).toEqual([0x1a, 0x45, 0xdf, 0xa3]);
  expect(webm.includes(Buffer.from("webm"))).toBe(true);
  expect(webm.includes(Buffer.from("V_VP9")) || webm.includes(Buffer.from("V_VP8"))).toBe(true);
  expect(webm.length).toBeGreaterThan(2000);
  await expect(page.locator("#hint")).toContainText("Exported the video");
});
