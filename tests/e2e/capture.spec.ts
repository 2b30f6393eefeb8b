// Motion capture as a user meets it (§4): Capture motion… opens an animated GIF of a stick figure
// shaped like the sample; the joints are marked (rectangles drawn, moved, resized and joined, and
// the rig's joints placed and dragged onto the figure), tracked in a worker, one frame corrected
// by dragging a joint, and the motion applied to the sample, which then plays. A broken GIF is
// refused with the work kept, and a built-in motion goes on in one click.
import { expect, test, type Page } from "@playwright/test";
import { GifWriter } from "omggif";
import { difference, drag, jointOnPage, openPage, pixels, revision, revisionAbove } from "./helpers";

// The sample's rig (assets/sample_rig.json), drawn at 0.4 of its size.
const RIG = [
  [256, 70], [256, 150], [256, 290], [215, 185], [148, 241], [90, 300], [297, 185], [364, 241],
  [422, 300], [230, 318], [205, 389], [189, 455], [282, 318], [307, 389], [323, 455],
];
const BONES = [[0, 1], [1, 2], [1, 3], [3, 4], [4, 5], [1, 6], [6, 7], [7, 8], [2, 9], [9, 10], [10, 11], [2, 12], [12, 13], [13, 14]];
const [W, H, FRAMES] = [200, 220, 12];
const PALETTE = [
  0xececec, 0x505058, 0x101010, 0xe6194b, 0x3cb44b, 0x0050e6, 0xffd700, 0xf032e6, 0x46d2f0, 0xf57814,
  0x781eb4, 0xaaff3c, 0x006e6e, 0x965000, 0x00006e, 0x6e9600, 0x5a0014, 0x005000, 0xffffff, 0xffffff,
  0xffffff, 0xffffff, 0xffffff, 0xffffff, 0xffffff, 0xffffff, 0xffffff, 0xffffff, 0xffffff, 0xffffff,
  0xffffff, 0xffffff,
];

/** The figure's joints at frame t: the right arm swings up about its shoulder, the left knee bends. */
function joints(t: number): [number, number][] {
  const p = RIG.map(([x, y]) => [x * 0.4 - 2, y * 0.4 + 8] as [number, number]);
  const turn = (j: number, about: [number, number], a: number) => {
    const [dx, dy] = [p[j][0] - about[0], p[j][1] - about[1]];
    p[j] = [about[0] + dx * Math.cos(a) - dy * Math.sin(a), about[1] + dx * Math.sin(a) + dy * Math.cos(a)];
  };
  const a = -0.7 * Math.sin((Math.PI * t) / (FRAMES - 1));
  const shoulder = p[6];
  turn(7, shoulder, a);
  turn(8, shoulder, a);
  turn(11, p[10], 0.4 * Math.sin((Math.PI * t) / (FRAMES - 1)));
  return p;
}

function gif(frames = FRAMES): Buffer {
  const buf = new Uint8Array(W * H * frames + 100_000);
  const writer = new GifWriter(buf, W, H, { loop: 0, palette: PALETTE });
  for (let t = 0; t < frames; t++) {
    const js = joints(t);
    const px = new Uint8Array(W * H);
    for (let y = 0; y < H; y++) {
      for (let x = 0; x < W; x++) {
        let c = 0;
        for (const [a, b] of BONES) {
          const [ax, ay] = js[a];
          const [bx, by] = js[b];
          const [vx, vy] = [bx - ax, by - ay];
          const u = Math.max(0, Math.min(1, ((x - ax) * vx + (y - ay) * vy) / (vx * vx + vy * vy)));
          if (Math.hypot(x - ax - u * vx, y - ay - u * vy) < 2.5) c = 1;
        }
        js.forEach(([jx, jy], j) => {
          const d = Math.hypot(x - jx, y - jy);
          if (d < 5.5) c = d < 4 ? 3 + j : 2;
        });
        px[y * W + x] = c;
      }
    }
    writer.addFrame(0, 0, W, H, Array.from(px), { delay: 8 });
  }
  return Buffer.from(buf.subarray(0, writer.end()));
}

/** Where picture point (x, y) of the captured frames is on the page. */
async function onCapture(page: Page, x: number, y: number): Promise<[number, number]> {
  const box = await page.locator("#capture-canvas").boundingBox();
  if (!box) throw new Error("no capture canvas");
  const scale = Math.min(box.width / W, box.height / H) * 0.96;
  const [ox, oy] = [(box.width - W * scale) / 2, (box.height - H * scale) / 2];
  return [box.x + ox + x * scale, box.y + oy + y * scale];
}

const layer = (page: Page) => page.locator("#capture");

async function openGif(page: Page): Promise<void> {
  await page.locator("#capture-file").setInputFiles({ name: "figure.gif", mimeType: "image/gif", buffer: gif() });
  await expect(layer(page)).toBeVisible();
  await expect(page.locator("#capture-frame-label")).toHaveText(`Frame 1 / ${FRAMES}`);
}

test("rectangles are drawn, moved, resized and joined by bones on the first frame", async ({ page }) => {
  await openPage(page);
  await openGif(page);
  // Drag to draw one around the head, click to make another at the neck.
  await drag(page, await onCapture(page, 94, 30), await onCapture(page, 110, 46), 6);
  await expect(layer(page)).toHaveAttribute("data-rects", "1");
  // Escape in the middle of drawing one drops it.
  const [sx, sy] = await onCapture(page, 150, 120);
  await page.mouse.move(sx, sy);
  await page.mouse.down();
  await page.mouse.move(sx + 30, sy + 30, { steps: 4 });
  await page.keyboard.press("Escape");
  await page.mouse.up();
  await expect(layer(page)).toHaveAttribute("data-rects", "1");
  const neck = await onCapture(page, 100, 68);
  await page.mouse.click(neck[0], neck[1]);
  await expect(layer(page)).toHaveAttribute("data-rects", "2");
  // Move the second one down a little, then Shift-drag from the first to it for a bone.
  await drag(page, neck, await onCapture(page, 100, 70), 4);
  await page.keyboard.down("Shift");
  await drag(page, await onCapture(page, 102, 38), await onCapture(page, 100, 70), 6);
  await page.keyboard.up("Shift");
  await expect(layer(page)).toHaveAttribute("data-bones", "1");
  // Resize the first by its corner; Delete removes the selected one with its bone.
  await drag(page, await onCapture(page, 110, 46), await onCapture(page, 114, 50), 4);
  await page.keyboard.press("Delete");
  await expect(layer(page)).toHaveAttribute("data-rects", "1");
  await expect(layer(page)).toHaveAttribute("data-bones", "0");
  // A rectangle reaching out of the picture cannot be tracked: a message, the rectangles kept.
  await page.locator("#capture-clear").click();
  await drag(page, await onCapture(page, 2, 2), await onCapture(page, 30, 30), 4);
  await drag(page, await onCapture(page, 16, 16), await onCapture(page, 1, 1), 4);
  await page.locator("#capture-track").click();
  await expect(page.locator("#capture-hint")).toContainText("outside");
  await expect(layer(page)).toHaveAttribute("data-rects", "1");
});

test("a captured GIF is tracked in a worker, corrected at one frame and applied to the sample, which plays", async ({ page }) => {
  await openPage(page);
  await openGif(page);
  // The rig's joints, fitted to the figure, then each dragged onto its joint in the first frame.
  await page.locator("#capture-from-rig").click();
  await expect(layer(page)).toHaveAttribute("data-rects", "15");
  await expect(layer(page)).toHaveAttribute("data-bones", "14");
  const truth = joints(0);
  const placed = await page.evaluate(() => document.querySelector("#capture-hint")?.textContent ?? "");
  expect(placed).toContain("15 rectangles");
  for (let j = 0; j < truth.length; j++) {
    // Grab each rectangle where Joints from rig put it: the figure's box fitted to the rig's.
    const at = await rectCentre(page, j);
    await drag(page, await onCapture(page, at[0], at[1]), await onCapture(page, truth[j][0], truth[j][1]), 4);
  }
  await page.locator("#capture-track").click();
  await expect(layer(page)).toHaveAttribute("data-tracked", String(FRAMES), { timeout: 30_000 });
  await expect(layer(page)).toHaveAttribute("data-busy", "0");
  await expect(page.locator("#capture-hint")).toContainText(`Tracked ${FRAMES} frames`);
  // Every joint of the last frame is where the figure's is.
  await page.locator("#capture-frame").fill(String(FRAMES - 1));
  const last = await shownJoints(page);
  joints(FRAMES - 1).forEach(([x, y], j) => expect(Math.hypot(last[j][0] - x, last[j][1] - y)).toBeLessThan(2));
  // Correct the right hand at frame 7 by dragging it 3 px; tracking resumes from there.
  await page.locator("#capture-frame").fill("6");
  await expect(page.locator("#capture-frame-label")).toHaveText(`Frame 7 / ${FRAMES}`);
  const hand = joints(6)[8];
  await drag(page, await onCapture(page, hand[0], hand[1]), await onCapture(page, hand[0] + 3, hand[1]), 4);
  await expect(page.locator("#capture-hint")).toContainText("Tracked", { timeout: 30_000 });
  await expect(layer(page)).toHaveAttribute("data-tracked", String(FRAMES));
  const corrected = await shownJoints(page);
  expect(Math.hypot(corrected[8][0] - (hand[0] + 3), corrected[8][1] - hand[1])).toBeLessThan(0.5);
  // Apply: the capture closes and the sample has one key a frame.
  const rev = await revision(page);
  await page.locator("#capture-apply").click();
  await expect(layer(page)).toBeHidden();
  await revisionAbove(page, rev);
  await expect(page.locator("#frames .frame")).toHaveCount(FRAMES);
  await expect(page.locator("#frames .frame.key")).toHaveCount(FRAMES);
  // It plays.
  await page.keyboard.press("Space");
  await expect(page.locator("#frame-readout")).not.toContainText("Frame 0 /", { timeout: 10_000 });
  await page.keyboard.press("Space");
  // The capture is kept: back to it, as it was left.
  await page.locator("#capture-resume").click();
  await expect(layer(page)).toBeVisible();
  await expect(layer(page)).toHaveAttribute("data-tracked", String(FRAMES));
  await page.locator("#capture-close").click();
  await expect(layer(page)).toBeHidden();
});

test("a broken GIF is refused with the work kept, and a built-in walk goes on in one click", async ({ page }) => {
  await openPage(page);
  const rev = await revision(page);
  await page.locator("#capture-file").setInputFiles({ name: "broken.gif", mimeType: "image/gif", buffer: Buffer.from("GIF89a\x01\x00") });
  await expect(page.locator("#message")).toContainText("Could not capture motion");
  await expect(layer(page)).toBeHidden();
  expect(await revision(page)).toBe(rev);
  await page.locator("#library-motion").selectOption("walk");
  await page.locator("#apply-library").click();
  await revisionAbove(page, rev);
  await expect(page.locator("#frames .frame.key")).toHaveCount(24);
});

test("a GIF of one frame cannot be tracked: the page says so and the marked joints stay", async ({ page }, info) => {
  await openPage(page);
  await page.locator("#capture-file").setInputFiles({ name: "still.gif", mimeType: "image/gif", buffer: gif(1) });
  await expect(layer(page)).toBeVisible();
  await page.locator("#capture-from-rig").click();
  await expect(layer(page)).toHaveAttribute("data-rects", "15");
  await page.locator("#capture-track").click();
  await expect(page.locator("#capture-hint")).toContainText("needs two or more");
  await expect(layer(page)).toBeVisible();
  await expect(layer(page)).toHaveAttribute("data-rects", "15");
  await expect(layer(page)).toHaveAttribute("data-busy", "0");
  await page.screenshot({ path: info.outputPath("one-frame.png") });
});

/** A walking figure seen from the side, its two legs alike in colour and crossing (the far
 * one behind the body): the joints at frame t, in the sample's numbering. */
function walker(t: number): [number, number][] {
  const p = joints(0);
  const pelvis = p[2];
  const a = 0.55 * Math.cos((2 * Math.PI * t) / (FRAMES - 1));
  const leg = (hip: [number, number], turn: number): [number, number][] => {
    const knee: [number, number] = [hip[0] + 30 * Math.sin(turn), hip[1] + 30 * Math.cos(turn)];
    const bend = turn - 0.25;
    return [hip, knee, [knee[0] + 28 * Math.sin(bend), knee[1] + 28 * Math.cos(bend)]];
  };
  const near = leg([pelvis[0] + 3, pelvis[1] + 4], a);
  const far = leg([pelvis[0] - 3, pelvis[1] + 4], -a);
  [9, 10, 11].forEach((j, k) => (p[j] = near[k]));
  [12, 13, 14].forEach((j, k) => (p[j] = far[k]));
  return p;
}

function walkerGif(): Buffer {
  const buf = new Uint8Array(W * H * FRAMES + 100_000);
  const writer = new GifWriter(buf, W, H, { loop: 0, palette: [0xececec, 0x3050a0, 0xe0b090, 0xb03c32, ...PALETTE.slice(4)] });
  // Back to front: the far leg, the body and head, the arms, the near leg; [from, to, half-width, colour].
  const parts: [number, number, number, number][] = [
    [2, 12, 5, 3], [12, 13, 5, 3], [13, 14, 4.5, 3],
    [1, 2, 11, 1], [0, 0, 10, 2],
    [1, 3, 3, 1], [3, 4, 3, 1], [4, 5, 3, 1], [1, 6, 3, 1], [6, 7, 3, 1], [7, 8, 3, 1],
    [2, 9, 5, 3], [9, 10, 5, 3], [10, 11, 4.5, 3],
  ];
  for (let t = 0; t < FRAMES; t++) {
    const js = walker(t);
    const px = new Uint8Array(W * H);
    for (let y = 0; y < H; y++) {
      for (let x = 0; x < W; x++) {
        let c = 0;
        for (const [a, b, r, colour] of parts) {
          const [ax, ay] = js[a];
          const [vx, vy] = [js[b][0] - ax, js[b][1] - ay];
          const len2 = vx * vx + vy * vy;
          const u = len2 > 0 ? Math.max(0, Math.min(1, ((x + 0.5 - ax) * vx + (y + 0.5 - ay) * vy) / len2)) : 0;
          if (Math.hypot(x + 0.5 - ax - u * vx, y + 0.5 - ay - u * vy) < r) c = colour;
        }
        px[y * W + x] = c;
      }
    }
    writer.addFrame(0, 0, W, H, Array.from(px), { delay: 8 });
  }
  return Buffer.from(buf.subarray(0, writer.end()));
}

test("the whole-figure mode tracks a walk whose legs look alike without merging them", async ({ page }, info) => {
  await openPage(page);
  await page.locator("#capture-file").setInputFiles({ name: "walker.gif", mimeType: "image/gif", buffer: walkerGif() });
  await expect(layer(page)).toBeVisible();
  await jointsFromRigOnto(page, walker(0));
  await page.locator("#capture-mode").selectOption("figure");
  await page.locator("#capture-track").click();
  await expect(layer(page)).toHaveAttribute("data-tracked", String(FRAMES), { timeout: 60_000 });
  await expect(layer(page)).toHaveAttribute("data-busy", "0");
  // The hint says the walker's one-colour backdrop was subtracted (§4.1).
  await expect(page.locator("#capture-hint")).toContainText("against a plain backdrop, subtracted");
  // At every frame where the legs are apart, each knee and ankle is on its own leg.
  for (let f = 1; f < FRAMES; f++) {
    await page.locator("#capture-frame").fill(String(f));
    const got = await shownJoints(page);
    const want = walker(f);
    for (const [a, b] of [[10, 13], [11, 14]]) {
      if (Math.hypot(want[a][0] - want[b][0], want[a][1] - want[b][1]) < 8) continue;
      const d = (j: number, k: number) => Math.hypot(got[j][0] - want[k][0], got[j][1] - want[k][1]);
      expect(d(a, a), `frame ${f} joint ${a}`).toBeLessThan(d(a, b));
      expect(d(b, b), `frame ${f} joint ${b}`).toBeLessThan(d(b, a));
      expect(d(a, a)).toBeLessThan(5);
      expect(d(b, b)).toBeLessThan(5);
    }
    if (f === 3) await page.screenshot({ path: info.outputPath("alike-legs-frame-4.png") });
  }
  await page.screenshot({ path: info.outputPath("alike-legs-last.png") });
});

/** The tracked joints the capture layer shows at its current frame. */
async function shownJoints(page: Page): Promise<[number, number][]> {
  return JSON.parse((await layer(page).getAttribute("data-joints")) ?? "[]") as [number, number][];
}

/** Where rectangle `j` sits now, read off the page's capture layer. */
async function rectCentre(page: Page, j: number): Promise<[number, number]> {
  const r = await page.evaluate((k) => {
    const rects = (document.querySelector("#capture") as HTMLElement).dataset.rectList ?? "[]";
    return (JSON.parse(rects) as { x: number; y: number }[])[k];
  }, j);
  return [r.x, r.y];
}

/** Joints from rig, then each rectangle dragged from where it was put onto `truth`'s joint. */
async function jointsFromRigOnto(page: Page, truth: [number, number][]): Promise<void> {
  await page.locator("#capture-from-rig").click();
  await expect(layer(page)).toHaveAttribute("data-rects", "15");
  for (let j = 0; j < truth.length; j++) {
    const at = await rectCentre(page, j);
    await drag(page, await onCapture(page, at[0], at[1]), await onCapture(page, truth[j][0], truth[j][1]), 4);
  }
}

/** Opens a long clip of the figure with its joints marked from the rig: ready to track. */
async function markedLongClip(page: Page, frames: number): Promise<void> {
  await page.locator("#capture-file").setInputFiles({ name: "long.gif", mimeType: "image/gif", buffer: gif(frames) });
  await expect(page.locator("#capture-frame-label")).toHaveText(`Frame 1 / ${frames}`);
  await jointsFromRigOnto(page, joints(0));
  // The slowest mode, so the run is still going when it is cancelled.
  await page.locator("#capture-mode").selectOption("figure");
}

test("cancelling a tracking run keeps the rectangles and the work, and tracking runs again", async ({ page }) => {
  await openPage(page);
  const rev = await revision(page);
  await markedLongClip(page, 240);
  await page.locator("#capture-track").click();
  await expect(layer(page)).toHaveAttribute("data-busy", "1");
  await expect.poll(() => page.locator("#capture-progress").evaluate((p: HTMLProgressElement) => p.value)).toBeGreaterThan(0);
  await page.locator("#capture-cancel").click();
  await expect(layer(page)).toHaveAttribute("data-busy", "0");
  await expect(page.locator("#capture-hint")).toContainText("Tracking cancelled");
  await expect(layer(page)).toHaveAttribute("data-rects", "15");
  await expect(layer(page)).toHaveAttribute("data-bones", "14");
  // Nothing reached the document.
  expect(await revision(page)).toBe(rev);
  await page.locator("#capture-mode").selectOption("robust");
  await page.locator("#capture-track").click();
  await expect(layer(page)).toHaveAttribute("data-tracked", "240", { timeout: 60_000 });
});

test("reloading while tracking brings back the work as last saved", async ({ page }) => {
  await openPage(page);
  const hand = await jointOnPage(page, 8);
  const rev = await revision(page);
  await drag(page, hand, [hand[0] + 40, hand[1] - 40]);
  await revisionAbove(page, rev);
  await expect(page.locator("#saved-at")).toContainText("Saved");
  const posed = await pixels(page);
  await markedLongClip(page, 240);
  await page.locator("#capture-track").click();
  await expect.poll(() => page.locator("#capture-progress").evaluate((p: HTMLProgressElement) => p.value)).toBeGreaterThan(0);
  await page.reload();
  await expect(page.locator("body")).toHaveAttribute("data-ready", "1", { timeout: 60_000 });
  await expect(page.locator("#message")).toBeHidden();
  await expect.poll(async () => difference(posed, await pixels(page))).toBeLessThan(0.002);
});

test("a tracking worker that dies mid-run is noticed: the page says so, keeps the rectangles and tracks again", async ({ page }) => {
  await openPage(page, "&watchdog=3000");
  await markedLongClip(page, 240);
  const [worker] = await Promise.all([page.waitForEvent("worker"), page.locator("#capture-track").click()]);
  await expect.poll(() => page.locator("#capture-progress").evaluate((p: HTMLProgressElement) => p.value)).toBeGreaterThan(0);
  // The worker ends itself, as one the browser stopped would: it says nothing more.
  await worker.evaluate(() => self.close()).catch(() => undefined);
  await expect(page.locator("#capture-hint")).toContainText("stopped answering", { timeout: 10_000 });
  await expect(layer(page)).toHaveAttribute("data-busy", "0");
  await expect(layer(page)).toHaveAttribute("data-rects", "15");
  await page.locator("#capture-mode").selectOption("robust");
  await page.locator("#capture-track").click();
  await expect(layer(page)).toHaveAttribute("data-tracked", "240", { timeout: 60_000 });
});
