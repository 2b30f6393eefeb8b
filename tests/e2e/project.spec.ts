// Work that is never lost, as a new user would find it: a picture they opened, its rig and two
// keys come back after a reload without a prompt; a project saved to a file opens back; a
// corrupted or future project file gets a message and the work stays.
import { expect, test, type Page } from "@playwright/test";
import { readFileSync } from "node:fs";
import { difference, drag, imageOnPage, jointOnPage, look, magentaStar, openPage, pixels, revision, revisionAbove } from "./helpers";

const cell = (page: Page, f: number) => page.locator(`#frames [data-frame="${f}"]`);

/** Waits until the autosave has stored the document as it is now, showing `frame`. */
async function saved(page: Page, frame: number): Promise<void> {
  const rev = await revision(page);
  await expect(page.locator("body")).toHaveAttribute("data-saved", `${rev}:${frame}`, { timeout: 10_000 });
}

async function keyFrames(page: Page): Promise<number[]> {
  const cells = await page.locator("#frames .frame.key").all();
  return Promise.all(cells.map(async (c) => Number(await c.getAttribute("data-frame"))));
}

/** Opens the magenta star, rigs it in one click, and keys a pose at frames 0 and 6. */
async function starWithKeys(page: Page): Promise<void> {
  await page.locator("#open-file").setInputFiles({ name: "star.png", mimeType: "image/png", buffer: magentaStar() });
  await expect.poll(async () => (await look(page)).magenta).toBeGreaterThan(0.02);
  await page.getByRole("button", { name: "Auto rig" }).click();
  await expect(page.locator("#tool-pose")).toHaveAttribute("aria-pressed", "true");
  for (const [f, x] of [[0, 260], [6, 60]] as const) {
    await cell(page, f).click();
    const rev = await revision(page);
    // Joint 1 is the first arm tip the auto rig found: drag it somewhere new.
    await drag(page, await jointOnPage(page, 1), await imageOnPage(page, x, 40), 8);
    await revisionAbove(page, rev);
  }
  await expect.poll(() => keyFrames(page)).toEqual([0, 6]);
}

test("after a reload the opened picture, its rig and its keys are back as they were", async ({ page }) => {
  await openPage(page);
  await starWithKeys(page);
  await cell(page, 3).click();
  await saved(page, 3);
  const before = await pixels(page);
  const status = await page.locator("#status").textContent();
  await page.reload();
  await expect(page.locator("body")).toHaveAttribute("data-ready", "1", { timeout: 60_000 });
  await expect(page.locator("body")).toHaveAttribute("data-restored", "1");
  await expect.poll(() => keyFrames(page)).toEqual([0, 6]);
  await expect(page.locator("#frame-readout")).toContainText("Frame 3 ");
  // The same mesh and rig (the build time aside).
  const untimed = (t: string | null) => (t ?? "").replace(/built in [\d.]+ ms/, "");
  await expect.poll(async () => untimed(await page.locator("#status").textContent())).toBe(untimed(status));
  await expect.poll(async () => difference(before, await pixels(page))).toBeLessThan(0.001);
});

test("a saved project opens back, and corrupted or future project files are refused with the work kept", async ({ page }) => {
  await openPage(page);
  await starWithKeys(page);
  const [file] = await Promise.all([page.waitForEvent("download"), page.getByRole("button", { name: "Save project" }).click()]);
  const text = readFileSync(await file.path(), "utf8");
  const project = JSON.parse(text);
  expect(project.format).toBe("skelanim-project");
  expect(project.keys.length).toBe(2);
  expect(typeof project.picture).toBe("string");

  const open = (name: string, body: string) =>
    page.locator("#open-file").setInputFiles({ name, mimeType: "application/json", buffer: Buffer.from(body) });
  await open("cut.skelanim.json", text.slice(0, text.length / 2));
  await expect(page.locator("#message")).toContainText("broken");
  await expect(page.locator("#message")).toContainText("Your work is kept");
  await open("future.skelanim.json", JSON.stringify({ ...project, version: 99 }));
  await expect(page.locator("#message")).toContainText("newer skelanim");
  expect(await keyFrames(page)).toEqual([0, 6]);
  expect((await look(page)).magenta).toBeGreaterThan(0.02);

  // Back to the sample, then the saved project brings the star and its keys back.
  await page.getByRole("button", { name: "Sample", exact: true }).click();
  await expect.poll(() => keyFrames(page)).toEqual([]);
  await expect.poll(async () => (await look(page)).magenta).toBeLessThan(0.005);
  const rev = await revision(page);
  await open("star.skelanim.json", text);
  await revisionAbove(page, rev);
  await expect(page.locator("#hint")).toContainText("Opened the project");
  await expect.poll(() => keyFrames(page)).toEqual([0, 6]);
  await expect.poll(async () => (await look(page)).magenta).toBeGreaterThan(0.02);
});
