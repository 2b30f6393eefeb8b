// Chromium 156 with WebGPU on SwiftShader's Vulkan but its compositor on ANGLE's SwiftShader GL
// (no --use-vulkan=swiftshader) offers a WebGPU adapter, but the first frame a WebGPU canvas
// presents destroys every device of the page within ~50 ms (lost reason "destroyed"), whether or
// not wgpu is involved: a plain `requestDevice` + `configure` + one cleared frame does it, while a
// device that never presents survives. The page must notice, restart its renderer (WebGPU once
// more, then WebGL2 on a fresh canvas) and keep the document.
import { expect, test } from "@playwright/test";
import { drag, jointOnPage, look, revision, revisionAbove } from "./helpers";

test("the page outlives a WebGPU device the browser destroys, and goes on in WebGL2", async ({ page }) => {
  const errors: string[] = [];
  page.on("pageerror", (e) => errors.push(e.message));
  await page.goto("/?test");
  await expect(page.locator("body")).toHaveAttribute("data-ready", "1", { timeout: 60_000 });
  await expect(page.locator("body")).toHaveAttribute("data-renderer", "WebGL2", { timeout: 15_000 });
  await expect(page.locator("#renderer")).toHaveText("WebGL2");
  // The character is drawn and can be posed.
  await expect.poll(async () => (await look(page)).skin).toBeGreaterThan(0.002);
  const hand = await jointOnPage(page, 8);
  const rev = await revision(page);
  await drag(page, hand, [hand[0] + 50, hand[1] - 80]);
  await revisionAbove(page, rev);
  await expect(page.locator("#banner")).toBeHidden();
  expect(errors).toEqual([]);
});
