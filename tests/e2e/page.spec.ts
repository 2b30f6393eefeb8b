// The page as a new user meets it: the sample drawn at once, their own picture opened from the
// file input or dropped on the canvas, a broken file refused without losing the character.
import { expect, test } from "@playwright/test";
import { look, openPage, magentaStar, vertexCount } from "./helpers";

test("opens with the sample character drawn and names its renderer", async ({ page }, info) => {
  await openPage(page);
  const expected = info.project.name === "webgpu" ? "WebGPU" : "WebGL2";
  await expect(page.locator("#renderer")).toHaveText(expected);
  await expect(page.locator("#status")).toContainText(/Sample character: \d+ vertices · \d+ triangles/);
  const seen = await look(page);
  expect(seen.skin).toBeGreaterThan(0.002);
  expect(seen.magenta).toBeLessThan(0.001);
});

test("opening a picture from the file input draws it", async ({ page }) => {
  await openPage(page);
  await page.locator("#open-file").setInputFiles({ name: "star.png", mimeType: "image/png", buffer: magentaStar() });
  await expect(page.locator("#status")).toContainText("star.png:");
  await expect(page.locator("#message")).toBeHidden();
  await expect.poll(async () => (await look(page)).magenta).toBeGreaterThan(0.05);
  expect((await look(page)).skin).toBeLessThan(0.001);
});

test("an unreadable file shows a message and keeps the character", async ({ page }) => {
  await openPage(page);
  const before = await look(page);
  await page
    .locator("#open-file")
    .setInputFiles({ name: "broken.png", mimeType: "image/png", buffer: Buffer.from("\x89PNG\r\n\x1a\nthis is not really a picture") });
  await expect(page.locator("#message")).toBeVisible();
  await expect(page.locator("#message")).toContainText("Could not open “broken.png”");
  await expect(page.locator("#message")).toContainText("Your work is kept");
  await expect(page.locator("#status")).toContainText("Sample character:");
  const after = await look(page);
  expect(after.skin).toBeGreaterThan(before.skin * 0.8);
  expect(after.skin).toBeLessThan(before.skin * 1.25);
  expect(after.drawn).toBeGreaterThan(0.05);
});

test("a picture dropped on the canvas opens", async ({ page }) => {
  await openPage(page);
  const bytes = [...magentaStar()];
  const transfer = await page.evaluateHandle((data) => {
    const dt = new DataTransfer();
    dt.items.add(new File([new Uint8Array(data)], "dropped.png", { type: "image/png" }));
    return dt;
  }, bytes);
  await page.dispatchEvent("#stage", "dragover", { dataTransfer: transfer });
  await expect(page.locator("#drop-hint")).toBeVisible();
  await page.dispatchEvent("#stage", "drop", { dataTransfer: transfer });
  await expect(page.locator("#status")).toContainText("dropped.png:");
  await expect.poll(async () => (await look(page)).magenta).toBeGreaterThan(0.05);
});

test("the density slider re-meshes and the toggles change the view", async ({ page }) => {
  await openPage(page);
  const status = page.locator("#status");
  const dense = vertexCount((await status.textContent()) ?? "");
  await page.locator("#density").fill("30");
  await expect(page.locator("#density-value")).toHaveText("30 px");
  await expect.poll(async () => vertexCount((await status.textContent()) ?? "")).toBeLessThan(dense / 2);

  const textured = await look(page);
  await page.getByLabel("Texture").uncheck();
  await expect.poll(async () => (await look(page)).skin).toBeLessThan(textured.skin / 4);
  await page.getByLabel("Texture").check();
  await expect.poll(async () => (await look(page)).skin).toBeGreaterThan(textured.skin / 2);
});
