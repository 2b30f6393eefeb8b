// A user's own drawing, as a new user would bring it: a photo of a pencil figure on a sheet of
// paper lying on a table opens as a drawing on paper (not the sheet), rigs in one click, and a
// built-in walk goes onto that automatic rig — shaped unlike the sample's — in one more, and
// comes out as a GIF of it walking.
import { expect, test, type Page } from "@playwright/test";
import { readFileSync } from "node:fs";
import { GifReader } from "omggif";
import { difference, openPage, pencilPhoto, pixels, revision, revisionAbove, sheetPhoto } from "./helpers";

/** Opens a photographed drawing as a user would and rigs it in one click. */
async function openAndRig(page: Page, name: string, photo: Buffer): Promise<void> {
  await openPage(page);
  await page.locator("#open-file").setInputFiles({ name, mimeType: "image/png", buffer: photo });
  await expect(page.locator("#status")).toContainText("drawing on paper");
  await page.getByRole("button", { name: "Auto rig" }).click();
  await expect(page.locator("#tool-pose")).toHaveAttribute("aria-pressed", "true");
}

/** Puts a built-in motion on the character from the Motion panel (one new revision). */
async function applyMotion(page: Page, motion: string): Promise<void> {
  const rev = await revision(page);
  await page.locator("#library-motion").selectOption(motion);
  await page.locator("#apply-library").click();
  await revisionAbove(page, rev);
}

test("a photographed pencil drawing opens as a drawing on paper, rigs in one click and walks", async ({ page }, info) => {
  await openAndRig(page, "my-drawing.png", pencilPhoto());
  await applyMotion(page, "walk");
  await expect(page.locator("#message")).toBeHidden();
  await expect(page.locator("#frames .frame.key")).toHaveCount(24);
  await expect(page.locator("#hint")).toContainText("The walk is on the character");
  // The character moves between frames of the walk.
  await page.locator('#frames [data-frame="0"]').click();
  const first = await pixels(page);
  await page.screenshot({ path: info.outputPath("walk-0.png") });
  await page.locator('#frames [data-frame="6"]').click();
  await expect.poll(async () => difference(first, await pixels(page))).toBeGreaterThan(0.002);
  await page.screenshot({ path: info.outputPath("walk-6.png") });
  // And out as a GIF of it walking: a frame per frame of the walk, the drawing moving in it.
  await page.locator("#export-width").fill("160");
  await page.locator("#export-height").fill("160");
  const download = page.waitForEvent("download");
  await page.getByRole("button", { name: "Export GIF" }).click();
  const gif = new GifReader(new Uint8Array(readFileSync(await (await download).path())));
  expect(gif.numFrames()).toBe(24);
  const frame = (k: number) => {
    const px = new Uint8Array(gif.width * gif.height * 4);
    gif.decodeAndBlitFrameRGBA(k, px);
    return px;
  };
  const [a, b] = [frame(0), frame(6)];
  let differ = 0;
  for (let i = 0; i < a.length; i += 4) if (a[i + 3] !== b[i + 3] || a[i] !== b[i]) differ++;
  expect(differ).toBeGreaterThan(100);
});

function animalPhoto(): Buffer {
  return sheetPhoto(
    [80, 60, 820, 660],
    (_x, y) => 244 - (50 * (y - 60)) / 600,
    [
      [[300, 330], [580, 330], 55],
      [[640, 230], [640, 230], 45],
      [[580, 310], [630, 250], 22],
      [[250, 310], [170, 260], 12],
      ...[310, 380, 500, 570].map((fx): [[number, number], [number, number], number] => [[fx, 370], [fx + 5, 540], 18]),
    ],
    2.5,
    0.35,
  );
}

test("a photographed four-legged animal rigs in one click and takes the four-legged walk", async ({ page }, info) => {
  await openAndRig(page, "my-dog.png", animalPhoto());
  await applyMotion(page, "animal_walk");
  await expect(page.locator("#message")).toBeHidden();
  await expect(page.locator("#hint")).toContainText("The four-legged walk is on the character");
  await expect(page.locator("#frames .frame.key")).toHaveCount(36);
  await page.locator('#frames [data-frame="0"]').click();
  const first = await pixels(page);
  await page.screenshot({ path: info.outputPath("animal-walk-0.png") });
  await page.locator('#frames [data-frame="9"]').click();
  await expect.poll(async () => difference(first, await pixels(page))).toBeGreaterThan(0.002);
  await page.screenshot({ path: info.outputPath("animal-walk-9.png") });
  // A humanoid motion goes onto the animal too: its arms drive the front legs.
  await applyMotion(page, "jacks");
  await expect(page.locator("#hint")).toContainText("The jumping jack is on the character");
});

test("bones can follow the motion's directions instead of its turns", async ({ page }, info) => {
  await openAndRig(page, "my-drawing.png", pencilPhoto());
  await applyMotion(page, "jacks");
  await page.locator('#frames [data-frame="12"]').click();
  const turns = await pixels(page);
  await page.screenshot({ path: info.outputPath("jacks-turns-12.png") });
  await page.locator("#motion-follow").selectOption("directions");
  await applyMotion(page, "jacks");
  await expect(page.locator("#message")).toBeHidden();
  await expect(page.locator("#hint")).toContainText("The jumping jack is on the character");
  await page.locator('#frames [data-frame="12"]').click();
  await expect.poll(async () => difference(turns, await pixels(page))).toBeGreaterThan(0.002);
  await page.screenshot({ path: info.outputPath("jacks-directions-12.png") });
});
