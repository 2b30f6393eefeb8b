// Fixing the mask by hand, as a user would: a drawing whose arm was drawn apart opens with the
// arm left out; the brush paints it in (one undo step), the eraser cuts a piece off, and both
// strokes come back after a reload. Pictures open off the page's thread: a newer one chosen
// while an older one is still being built wins.
import { expect, test, type Page } from "@playwright/test";
import { drag, imageOnPage, makePng, openPage, revision, revisionAbove, vertexCount } from "./helpers";

/** A blue body and, 30 px to its right, an arm drawn apart from it, on white. */
function detachedArm(): Buffer {
  return makePng(400, 300, (x, y) => {
    const body = Math.hypot(x - 140, y - 150) < 80;
    const arm = x >= 250 && x < 360 && Math.abs(y - 150) < 14;
    return body || arm ? [40, 90, 200, 255] : [255, 255, 255, 255];
  });
}

async function status(page: Page): Promise<string> {
  await expect(page.locator("#status")).not.toHaveClass(/busy/);
  return (await page.locator("#status").textContent()) ?? "";
}

test("the brush paints a detached arm in, the eraser cuts, one undo step each, kept after a reload", async ({ page }, info) => {
  await openPage(page);
  await page.locator("#open-file").setInputFiles({ name: "arm-apart.png", mimeType: "image/png", buffer: detachedArm() });
  await expect(page.locator("#status")).toContainText("arm-apart.png:");
  await expect(page.locator("#status")).toContainText("kept the largest of 2 pieces");
  const alone = vertexCount(await status(page));

  // The brush (M), 24 px wide on screen, from the body across the gap to the arm.
  await page.keyboard.press("m");
  await expect(page.locator("#tool-brush")).toHaveAttribute("aria-pressed", "true");
  await page.locator("#brush-size").fill("24");
  let rev = await revision(page);
  await drag(page, await imageOnPage(page, 200, 150), await imageOnPage(page, 270, 150), 10);
  await revisionAbove(page, rev);
  await expect(page.locator("#status")).not.toContainText("pieces");
  const joined = vertexCount(await status(page));
  expect(joined).toBeGreaterThan(alone);
  await expect(page.locator("#undo")).toHaveAttribute("title", /Add to the mask/);
  await page.screenshot({ path: info.outputPath("arm-painted-in.png") });

  // The eraser (E) cuts the arm's tip off: it is a piece apart again, and dropped.
  await page.keyboard.press("e");
  rev = await revision(page);
  await drag(page, await imageOnPage(page, 330, 110), await imageOnPage(page, 330, 190), 10);
  await revisionAbove(page, rev);
  await expect(page.locator("#status")).toContainText("kept the largest of 2 pieces");
  const cut = vertexCount(await status(page));
  expect(cut).toBeLessThan(joined);
  expect(cut).toBeGreaterThan(alone);
  await page.screenshot({ path: info.outputPath("arm-tip-erased.png") });

  // One undo step per stroke.
  rev = await revision(page);
  await page.keyboard.press("Control+z");
  await revisionAbove(page, rev);
  expect(vertexCount(await status(page))).toBe(joined);

  // Redone, saved, and back after a reload with both strokes.
  rev = await revision(page);
  await page.keyboard.press("Control+Shift+z");
  await revisionAbove(page, rev);
  const saved = await revision(page);
  await expect(page.locator("body")).toHaveAttribute("data-saved", `${saved}:0`, { timeout: 10_000 });
  await page.reload();
  await expect(page.locator("body")).toHaveAttribute("data-ready", "1", { timeout: 60_000 });
  await expect(page.locator("body")).toHaveAttribute("data-restored", "1");
  expect(vertexCount(await status(page))).toBe(cut);
  const strokes = await page.evaluate(() => (window as unknown as { skelanim: { engine: { maskStrokes(): string } } }).skelanim.engine.maskStrokes());
  expect(JSON.parse(strokes).map((s: { add: boolean }) => s.add)).toEqual([true, false]);
});

test("a picture chosen while another is still opening wins", async ({ page }) => {
  await openPage(page);
  const big = makePng(2400, 1800, (x, y) => (Math.hypot(x - 1200, y - 900) < 600 ? [200, 0, 200, 255] : [255, 255, 255, 255]));
  await page.locator("#open-file").setInputFiles({ name: "first.png", mimeType: "image/png", buffer: big });
  await page.locator("#open-file").setInputFiles({ name: "second.png", mimeType: "image/png", buffer: detachedArm() });
  await expect(page.locator("#status")).toContainText("second.png:");
  // The first one never comes in after it.
  await page.waitForTimeout(3000);
  await expect(page.locator("#status")).toContainText("second.png:");
  await expect(page.locator("#message")).toBeHidden();
  const size = await page.evaluate(() => (window as unknown as { skelanim: { engine: { pictureWidth(): number } } }).skelanim.engine.pictureWidth());
  expect(size).toBe(400);
});
