// Export as a user meets it: two keys on the sample, a short timeline, then Export GIF, APNG,
// sprite sheet, PNG frames and video. The GIF must decode with one frame per timeline frame,
// moving content and the timeline's total time, and play as the timeline plays; the sheet's
// atlas must give Phaser's and PixiJS's loaders every frame and the animation; the settings are
// kept with the document; a size of zero is refused with the work kept.
import { expect, test } from "@playwright/test";
import { readFileSync } from "node:fs";
import { GifReader } from "omggif";
import { PNG } from "pngjs";
import { downloads, savedNow, twoKeys, zipEntries } from "./helpers";
import { phaserAseprite, phaserAtlas, phaserGrid, pixiSpritesheet } from "./loaders";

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
  expect(gif.frameInfo(1).disposal).toBe(2);
  // 7 frames at 12 fps last 58.3 cs: the delays carry their rounding (8, 9, 8, 8, 9, 8, 8).
  const delays = Array.from({ length: 7 }, (_, k) => gif.frameInfo(k).delay);
  expect(delays.reduce((a, b) => a + b, 0)).toBe(58);
  expect(Math.min(...delays)).toBe(8);
  expect(Math.max(...delays)).toBe(9);
});

test("A GIF plays as the timeline does: once without looping, ping-pong there and back", async ({ page }) => {
  await twoKeys(page);
  await page.locator("#loop").selectOption("once");
  const once = new GifReader(new Uint8Array((await downloads(page, "Export GIF", 1)).get("animation.gif") ?? []));
  expect(once.numFrames()).toBe(7);
  // No looping extension: a browser shows it once.
  expect(once.loopCount()).toBe(null);
  await page.locator("#loop").selectOption("pingpong");
  const files = await downloads(page, "Export GIF", 1);
  const pingpong = new GifReader(new Uint8Array(files.get("animation.gif") ?? []));
  // 0 … 6, then 5 … 1: the ends are not shown twice.
  expect(pingpong.numFrames()).toBe(12);
  expect(pingpong.loopCount()).toBe(0);
  // Over transparency every frame is cleared after it is shown, so each stands alone.
  const px = (k: number) => {
    const out = new Uint8Array(160 * 160 * 4);
    pingpong.decodeAndBlitFrameRGBA(k, out);
    return out;
  };
  expect(Buffer.from(px(7)).equals(Buffer.from(px(4)))).toBe(false);
  expect(Buffer.from(px(7)).equals(Buffer.from(px(5)))).toBe(true);
  // The playback is saved with the project: after a reload it is still ping-pong.
  await savedNow(page);
  await page.reload();
  await expect(page.locator("#loop")).toHaveValue("pingpong");
});

test("Export sprite sheet: Phaser's and PixiJS's loaders find every frame and the animation; a zero size is refused", async ({ page }) => {
  await twoKeys(page);
  await page.locator("#loop").selectOption("pingpong");
  const files = await downloads(page, "Export sprite sheet", 2);
  const sheet = PNG.sync.read(files.get("sheet.png") ?? Buffer.alloc(0));
  const atlas = JSON.parse((files.get("sheet.json") ?? "{}").toString());
  expect(atlas.meta.size).toEqual({ w: sheet.width, h: sheet.height });
  expect(atlas.meta.image).toBe("sheet.png");
  const names = ["0", "1", "2", "3", "4", "5", "6"];
  // Phaser: the atlas's frames, and the Aseprite tag's animation of all of them, yoyo.
  const texture = phaserAtlas(atlas);
  expect([...texture.keys()]).toEqual(names);
  const [anim] = phaserAseprite(atlas, texture);
  expect(anim.frames.map((f) => f.frame)).toEqual(names);
  expect(anim.yoyo).toBe(true);
  // 7 frames at 12 fps: 583 ms in all.
  expect(anim.duration).toBe(583);
  // PixiJS: a texture per frame and the animation in playback order (there and back).
  const pixi = pixiSpritesheet(atlas);
  expect(pixi.textures.size).toBe(7);
  expect(pixi.scale).toBe(1);
  const order = pixi.animations.get("animation") ?? [];
  expect(order.map((r) => [...texture.entries()].find(([, t]) => t.x === r.x && t.y === r.y)?.[0])).toEqual([...names, "5", "4", "3", "2", "1"]);
  // Phaser's grid loader cuts the same cells as the atlas gives.
  const grid = phaserGrid(atlas.meta.grid, sheet.width, sheet.height).slice(0, 7);
  expect(grid).toEqual(names.map((n) => texture.get(n)));
  for (const n of names) {
    const f = texture.get(n);
    if (!f) throw new Error(`no frame ${n}`);
    expect(f.w).toBe(160);
    // Inside the sheet with its 2 px of padding, which repeats the frame's edge.
    expect(f.x).toBeGreaterThanOrEqual(2);
    expect(f.x + f.w + 2).toBeLessThanOrEqual(sheet.width);
    expect(f.y + f.h + 2).toBeLessThanOrEqual(sheet.height);
    const at = (x: number, y: number) => sheet.data.readUInt32BE(4 * (y * sheet.width + x));
    for (let y = f.y; y < f.y + f.h; y += 7) expect(at(f.x - 2, y)).toBe(at(f.x, y));
  }

  // A size of zero is refused as it is typed: the last good size stays, and the work.
  await page.locator("#export-width").fill("0");
  await page.locator("#export-width").press("Enter");
  await page.locator("#export-width").blur();
  await expect(page.locator("#message")).toContainText("1 to 4096");
  await expect(page.locator("#message")).toContainText("last good ones are kept");
  await expect(page.locator("#export-width")).toHaveValue("160");
  await expect(page.locator("#frames .frame.key")).toHaveCount(2);
});

test("Export APNG downloads an animated PNG with every frame, full alpha and exact delays", async ({ page }) => {
  await twoKeys(page);
  const png = (await downloads(page, "Export APNG", 1)).get("animation.png") ?? Buffer.alloc(0);
  // The chunks: acTL (frames, plays), then an fcTL (its delay) before each frame.
  const chunks: { type: string; data: Buffer }[] = [];
  for (let at = 8; at < png.length; ) {
    const length = png.readUInt32BE(at);
    chunks.push({ type: png.subarray(at + 4, at + 8).toString(), data: png.subarray(at + 8, at + 8 + length) });
    at += 12 + length;
  }
  const actl = chunks.find((c) => c.type === "acTL");
  expect(actl?.data.readUInt32BE(0)).toBe(7);
  expect(actl?.data.readUInt32BE(4)).toBe(0);
  const fctl = chunks.filter((c) => c.type === "fcTL");
  expect(fctl.length).toBe(7);
  for (const c of fctl) expect([c.data.readUInt16BE(20), c.data.readUInt16BE(22)]).toEqual([1, 12]);
  // The first frame is the PNG itself: over transparency, with soft (partly transparent) edges.
  const first = PNG.sync.read(png);
  let soft = 0;
  for (let i = 3; i < first.data.length; i += 4) if (first.data[i] > 0 && first.data[i] < 255) soft++;
  expect(soft).toBeGreaterThan(50);
});

test("Export settings are kept with the document and come back after a reload", async ({ page }) => {
  await twoKeys(page);
  await page.locator("#export-options summary").click();
  await page.locator('[data-setting="sheet.padding"]').fill("5");
  await page.locator('[data-setting="sheet.padding"]').dispatchEvent("change");
  await page.locator('[data-setting="sheet.pow2"]').check();
  await page.locator("#export-transparent").uncheck();
  const files = await downloads(page, "Export sprite sheet", 2);
  const atlas = JSON.parse((files.get("sheet.json") ?? "{}").toString());
  expect(atlas.meta.grid.margin).toBe(5);
  expect(atlas.meta.size.w & (atlas.meta.size.w - 1)).toBe(0);
  await savedNow(page);
  await page.reload();
  await expect(page.locator("#export-width")).toHaveValue("160");
  await expect(page.locator('[data-setting="sheet.padding"]')).toHaveValue("5");
  await expect(page.locator('[data-setting="sheet.pow2"]')).toBeChecked();
  await expect(page.locator("#export-transparent")).not.toBeChecked();
});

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
  await expect(button).toHaveAttribute("title", /MP4|neither/);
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

test("Export video as MP4 makes H.264 where the browser can, else WebM, and says which", async ({ page }) => {
  await twoKeys(page);
  const button = page.locator("#export-video");
  await expect(button).toHaveAttribute("title", /MP4|neither/);
  test.skip(await button.isDisabled(), "this browser makes no video");
  await page.locator("#export-options summary").click();
  await page.locator('[data-setting="video.format"]').selectOption("mp4");
  const got = new Promise<[string, Buffer]>((resolve) => page.once("download", async (d) => resolve([d.suggestedFilename(), readFileSync(await d.path())])));
  await button.click();
  const [name, file] = await got;
  const made = await page.evaluate(() => document.body.dataset.videoMade);
  if (made === "mp4") {
    expect(name).toBe("animation.mp4");
    // An ISO media file with an H.264 (avc1) track.
    expect(file.subarray(4, 8).toString()).toBe("ftyp");
    expect(file.includes(Buffer.from("avc1"))).toBe(true);
    await expect(page.locator("#hint")).toContainText("MP4, H.264");
  } else {
    expect(name).toBe("animation.webm");
    expect([...file.subarray(0, 4)]).toEqual([0x1a, 0x45, 0xdf, 0xa3]);
    await expect(page.locator("#hint")).toContainText("cannot encode MP4, so it is WebM");
  }
});
