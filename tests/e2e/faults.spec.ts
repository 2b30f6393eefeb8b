// Faults as a user meets them (issue 30): a cancelled export writes nothing and keeps the work;
// closing or reloading the tab in the middle of a drag or of an export brings back the work as
// last saved, whole, and never the half-done gesture; a picture worker that died is replaced and
// the picture still opens.
import { expect, test, type Page } from "@playwright/test";
import { difference, drag, imageOnPage, jointOnPage, look, magentaStar, openPage, pixels, revision, revisionAbove } from "./helpers";

const RIGHT_HAND = 8;

/** Poses the sample's right hand and waits until that is saved. */
async function posedAndSaved(page: Page): Promise<void> {
  const rev = await revision(page);
  await drag(page, await jointOnPage(page, RIGHT_HAND), await imageOnPage(page, 470, 140), 8);
  await revisionAbove(page, rev);
  await expect(page.locator("#saved-at")).toContainText("Saved");
}

/** A long timeline at a big size, so an export is still running when the test acts. */
async function longExport(page: Page): Promise<void> {
  await page.locator("#length").fill("240");
  await page.locator("#length").press("Enter");
  await expect(page.locator("#frames .frame")).toHaveCount(240);
  await page.locator("#export-width").fill("512");
  await page.locator("#export-height").fill("512");
}

/** The pose as the document holds it (pose.json). */
const pose = (page: Page) => page.evaluate(() => (window as unknown as { skelanim: { engine: { poseJson(): string } } }).skelanim.engine.poseJson());

async function reloaded(page: Page): Promise<void> {
  await page.reload();
  await expect(page.locator("body")).toHaveAttribute("data-ready", "1", { timeout: 60_000 });
  await expect(page.locator("#message")).toBeHidden();
}

test("a cancelled export writes nothing and keeps the work; the next export runs", async ({ page }) => {
  await openPage(page);
  await posedAndSaved(page);
  await longExport(page);
  const posed = await pose(page);
  const rev = await revision(page);
  const downloads: string[] = [];
  page.on("download", (d) => downloads.push(d.suggestedFilename()));
  await page.getByRole("button", { name: "Export GIF" }).click();
  await expect(page.locator("#export-progress")).toBeVisible();
  await expect.poll(() => page.locator("#export-bar").evaluate((p: HTMLProgressElement) => p.value)).toBeGreaterThan(0);
  await page.locator("#export-cancel").click();
  await expect(page.locator("#message")).toContainText("Export cancelled");
  await expect(page.locator("#export-gif")).toBeEnabled();
  await page.waitForTimeout(500);
  expect(downloads).toEqual([]);
  expect(await revision(page)).toBe(rev);
  expect(await pose(page)).toBe(posed);
  await expect(page.locator("#undo")).toBeEnabled();
  // The next export is whole.
  await page.locator("#length").fill("6");
  await page.locator("#length").press("Enter");
  await page.locator("#export-width").fill("64");
  await page.locator("#export-height").fill("64");
  const [file] = await Promise.all([page.waitForEvent("download"), page.getByRole("button", { name: "Export GIF" }).click()]);
  expect(file.suggestedFilename()).toBe("animation.gif");
});

test("reloading in the middle of a drag brings back the pose as last saved, not the half-done drag", async ({ page }) => {
  await openPage(page);
  await posedAndSaved(page);
  const saved = await pixels(page);
  // A second drag, held down and moved but never let go.
  const hand = await jointOnPage(page, RIGHT_HAND);
  await page.mouse.move(hand[0], hand[1]);
  await page.mouse.down();
  await page.mouse.move(hand[0] - 120, hand[1] + 160, { steps: 10 });
  await expect.poll(async () => difference(saved, await pixels(page))).toBeGreaterThan(0.003);
  await reloaded(page);
  await expect.poll(async () => difference(saved, await pixels(page))).toBeLessThan(0.002);
  // And the editor works on it.
  const again = await jointOnPage(page, RIGHT_HAND);
  const rev = await revision(page);
  await drag(page, again, [again[0] + 20, again[1] + 20]);
  await revisionAbove(page, rev);
});

test("reloading in the middle of an export brings back the work as last saved", async ({ page }) => {
  await openPage(page);
  await posedAndSaved(page);
  await longExport(page);
  await expect(page.locator("#saved-at")).toContainText("Saved");
  await page.waitForTimeout(800);
  const saved = await pixels(page);
  await page.getByRole("button", { name: "Export GIF" }).click();
  await expect.poll(() => page.locator("#export-bar").evaluate((p: HTMLProgressElement) => p.value)).toBeGreaterThan(0);
  await reloaded(page);
  await expect.poll(async () => difference(saved, await pixels(page))).toBeLessThan(0.002);
  await expect(page.locator("#frames .frame")).toHaveCount(240);
});

test("a picture worker that died is noticed and replaced: the picture opens and the page says so", async ({ page }) => {
  await openPage(page, "&watchdog=3000");
  await expect.poll(() => page.workers().length).toBeGreaterThan(0);
  // The model worker (started with the page) ends itself, as one the browser stopped would.
  for (const w of page.workers()) await w.evaluate(() => self.close()).catch(() => undefined);
  await page.locator("#open-file").setInputFiles({ name: "star.png", mimeType: "image/png", buffer: magentaStar() });
  await expect(page.locator("#status")).toContainText("star.png:", { timeout: 15_000 });
  await expect(page.locator("#message")).toContainText("restarted");
  await expect.poll(async () => (await look(page)).magenta).toBeGreaterThan(0.05);
});
