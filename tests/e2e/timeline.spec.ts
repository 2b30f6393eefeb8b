// The timeline as a new user meets it on both renderers: pose at one frame, pose again at
// another, and the frames between show in-betweens; playback with Space; onion skins; timing;
// moving a key by dragging it along the strip; keys.json saved and opened back.
import { expect, test, type Page } from "@playwright/test";
import { readFileSync } from "node:fs";
import { difference, drag, imageOnPage, jointOnPage, openPage, pixels, revision, revisionAbove } from "./helpers";

const RIGHT_HAND = 8;

const cell = (page: Page, f: number) => page.locator(`#frames [data-frame="${f}"]`);

async function frameNow(page: Page): Promise<number> {
  const text = (await page.locator("#frame-readout").textContent()) ?? "";
  return Number(/Frame (\d+)/.exec(text)?.[1] ?? NaN);
}

/** Poses the right hand at `x, y` (image pixels) on frame `f`, which keys it. */
async function poseAt(page: Page, f: number, x: number, y: number): Promise<void> {
  await cell(page, f).click();
  await expect(page.locator("#frame-readout")).toContainText(`Frame ${f} `);
  const rev = await revision(page);
  await drag(page, await jointOnPage(page, RIGHT_HAND), await imageOnPage(page, x, y), 10);
  await revisionAbove(page, rev);
  await expect(cell(page, f)).toHaveClass(/key/);
}

async function download(page: Page, button: string): Promise<string> {
  const [file] = await Promise.all([page.waitForEvent("download"), page.getByRole("button", { name: button }).click()]);
  return readFileSync(await file.path(), "utf8");
}

test("two posed frames become keys, a frame between shows an in-between, and Space plays and pauses", async ({ page }) => {
  await openPage(page);
  await poseAt(page, 0, 470, 140);
  const first = await pixels(page);
  await poseAt(page, 8, 470, 420);
  const second = await pixels(page);
  expect(difference(first, second)).toBeGreaterThan(0.003);

  await cell(page, 4).click();
  await expect(page.locator("#frame-readout")).toContainText("in-between");
  await expect(cell(page, 4)).toHaveClass(/between/);
  await expect.poll(async () => Math.min(difference(first, await pixels(page)), difference(second, await pixels(page)))).toBeGreaterThan(0.002);

  // Dragging along the strip scrubs through the frames.
  const c1 = await cell(page, 1).boundingBox();
  const c7 = await cell(page, 7).boundingBox();
  if (!c1 || !c7) throw new Error("no frame cells");
  await page.mouse.move(c1.x + c1.width / 2, c1.y + c1.height / 2);
  await page.mouse.down();
  await page.mouse.move(c7.x + c7.width / 2, c7.y + c7.height / 2, { steps: 6 });
  await expect(page.locator("#frame-readout")).toContainText("Frame 7 ");
  await page.mouse.up();
  await cell(page, 4).click();

  // Space plays (the frame moves on by itself) and pauses.
  await page.locator("#stage").click({ position: { x: 5, y: 5 } });
  await page.keyboard.press("Space");
  await expect(page.locator("body")).toHaveAttribute("data-playing", "1");
  const start = await frameNow(page);
  await expect.poll(async () => frameNow(page), { timeout: 5000 }).not.toBe(start);
  await page.keyboard.press("Space");
  await expect(page.locator("body")).toHaveAttribute("data-playing", "0");
  const stopped = await frameNow(page);
  await page.waitForTimeout(400);
  expect(await frameNow(page)).toBe(stopped);

  // A hold keeps the first key until the second.
  await cell(page, 4).click();
  await page.locator("#ease").selectOption("hold");
  await expect.poll(async () => difference(first, await pixels(page))).toBeLessThan(0.001);
  await page.locator("#ease").selectOption("linear");

  // Onion skins draw the neighbouring frames' outlines.
  const plain = await pixels(page);
  await page.locator("#onion").check();
  await expect.poll(async () => difference(plain, await pixels(page))).toBeGreaterThan(0.0005);
  await page.locator("#onion").uncheck();
  await expect.poll(async () => difference(plain, await pixels(page))).toBeLessThan(0.0005);
});

test("a key dragged along the strip moves, keys.json saves and opens back, and a wrong one is refused", async ({ page }) => {
  await openPage(page);
  await poseAt(page, 0, 470, 140);
  await poseAt(page, 6, 470, 420);
  const from = await cell(page, 6).boundingBox();
  const to = await cell(page, 10).boundingBox();
  if (!from || !to) throw new Error("no frame cells");
  await page.mouse.move(from.x + from.width / 2, from.y + from.height / 2);
  await page.mouse.down();
  await page.mouse.move(to.x + to.width / 2, to.y + to.height / 2, { steps: 5 });
  await page.mouse.up();
  await expect(cell(page, 10)).toHaveClass(/key/);
  await expect(cell(page, 6)).not.toHaveClass(/key/);

  const keys = JSON.parse(await download(page, "Save keys"));
  expect(keys.keys.map((k: { frame: number }) => k.frame)).toEqual([0, 10]);
  // Delete the second key, then open the saved keys: both are back.
  await page.getByRole("button", { name: "Delete key" }).click();
  await expect(cell(page, 10)).not.toHaveClass(/key/);
  await page.locator("#open-file").setInputFiles({ name: "keys.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(keys)) });
  await expect(page.locator("#hint")).toContainText("Opened the keys");
  await expect(cell(page, 10)).toHaveClass(/key/);
  // The timeline now ends at the last key, as `skelanim animate` renders the same keys.
  await expect(page.locator("#frames .frame")).toHaveCount(11);

  const wrong = { keys: [{ frame: 0, joints: [[1, 2]] }] };
  await page.locator("#open-file").setInputFiles({ name: "bad.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(wrong)) });
  await expect(page.locator("#message")).toContainText("Your work is kept");
  await expect(cell(page, 10)).toHaveClass(/key/);
});
