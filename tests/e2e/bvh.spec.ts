// Motion-capture files as an artist brings them (§4.2): a BVH downloaded from Mixamo, a CMU
// take or a Rokoko export opens with Open… or a drop on the canvas and goes straight onto the
// rigged character, seen from the side for a walk and from the front for jumping jacks; it is
// kept in the project with the choices made for it; a skeleton whose names say nothing is read
// by its shape and its joints can be named by hand; a broken file changes nothing.
import { expect, test, type Page } from "@playwright/test";
import { readFileSync } from "node:fs";
import { difference, openPage, pencilPhoto, pixels, revision, revisionAbove, savedNow } from "./helpers";

const take = (name: string) => readFileSync(`tests/fixtures/bvh/${name}.bvh`);
const cell = (page: Page, f: number) => page.locator(`#frames [data-frame="${f}"]`);

async function openMotion(page: Page, name: string, bytes: Buffer = take(name)): Promise<void> {
  const rev = await revision(page);
  await page.locator("#open-file").setInputFiles({ name: `${name}.bvh`, mimeType: "application/octet-stream", buffer: bytes });
  await revisionAbove(page, rev);
}

/** Frames 0 and `f` of the timeline differ on the canvas; screenshots of both. */
async function moves(page: Page, f: number, shot: (name: string) => string, name: string): Promise<void> {
  await cell(page, 0).click();
  const first = await pixels(page);
  await page.screenshot({ path: shot(`${name}-0.png`) });
  await cell(page, f).click();
  await expect.poll(async () => difference(first, await pixels(page))).toBeGreaterThan(0.002);
  await page.screenshot({ path: shot(`${name}-${f}.png`) });
}

test("a Mixamo walk opens onto the rigged character, seen from the side, and is kept in the project", async ({ page }, info) => {
  await openPage(page);
  await openMotion(page, "mixamo_walk");
  await expect(page.locator("#message")).toBeHidden();
  await expect(page.locator("#hint")).toContainText("mixamo_walk.bvh is on the character");
  await expect(page.locator("#hint")).toContainText("seen from the side");
  await expect(page.locator("#library-motion")).toHaveValue("file:mixamo_walk.bvh");
  await expect(page.locator("#bvh-about")).toContainText("reads best from the side");
  // Two seconds at the timeline's rate, a key a frame.
  const fps = Number(await page.locator("#fps").inputValue());
  await expect(page.locator("#frames .frame.key")).toHaveCount(2 * fps + 1);
  await moves(page, Math.round(fps / 4), (n) => info.outputPath(n), "mixamo-walk-side");

  // Seen from the front instead, travelling: one Apply, the choices kept with the file.
  await page.locator("#bvh-view").selectOption("front");
  const rev = await revision(page);
  await page.locator("#apply-library").click();
  await revisionAbove(page, rev);
  await expect(page.locator("#hint")).toContainText("seen from the front");
  await expect(page.locator("#bvh-about")).toContainText("seen from the front");
  await moves(page, Math.round(fps / 4), (n) => info.outputPath(n), "mixamo-walk-front");

  // The file and its choices come back after a reload, and in a saved project.
  await savedNow(page);
  await page.reload();
  await expect(page.locator("body")).toHaveAttribute("data-ready", "1", { timeout: 60_000 });
  await expect(page.locator("#opened-motions option")).toHaveText(["mixamo_walk.bvh"]);
  await page.locator("#library-motion").selectOption("file:mixamo_walk.bvh");
  await expect(page.locator("#bvh-view")).toHaveValue("front");
  const download = page.waitForEvent("download");
  await page.getByRole("button", { name: "Save project" }).click();
  const project = JSON.parse(readFileSync(await (await download).path(), "utf8"));
  expect(project.motions.map((m: { name: string }) => m.name)).toEqual(["mixamo_walk.bvh"]);
  expect(project.motions[0].view).toBe("front");
  expect(project.motions[0].bvh.startsWith("HIERARCHY")).toBe(true);
});

test("CMU jumping jacks dropped on the canvas read from the front; a Rokoko walk from the side", async ({ page }, info) => {
  await openPage(page);
  const rev = await revision(page);
  const bytes = [...take("cmu_jacks")];
  const transfer = await page.evaluateHandle((data) => {
    const dt = new DataTransfer();
    dt.items.add(new File([new Uint8Array(data)], "cmu_jacks.bvh"));
    return dt;
  }, bytes);
  await page.dispatchEvent("#stage", "dragover", { dataTransfer: transfer });
  await page.dispatchEvent("#stage", "drop", { dataTransfer: transfer });
  await revisionAbove(page, rev);
  await expect(page.locator("#hint")).toContainText("cmu_jacks.bvh is on the character");
  await expect(page.locator("#hint")).toContainText("seen from the front");
  const fps = Number(await page.locator("#fps").inputValue());
  await moves(page, Math.round(fps / 2), (n) => info.outputPath(n), "cmu-jacks-front");

  await openMotion(page, "rokoko_walk");
  await expect(page.locator("#hint")).toContainText("rokoko_walk.bvh is on the character");
  await expect(page.locator("#hint")).toContainText("seen from the side");
  await expect(page.locator("#opened-motions option")).toHaveText(["cmu_jacks.bvh", "rokoko_walk.bvh"]);
  await moves(page, Math.round(fps / 4), (n) => info.outputPath(n), "rokoko-walk-side");
});

test("a skeleton with no telling names is read by its shape and its joints can be named by hand", async ({ page }, info) => {
  await openPage(page);
  // The CMU walk with every joint renamed J0, J1, …
  let k = 0;
  const blank = take("cmu_walk")
    .toString("utf8")
    .replace(/^(\s*(?:ROOT|JOINT)\s+)\S+/gm, (_, head: string) => `${head}J${k++}`);
  await openMotion(page, "blank_walk", Buffer.from(blank));
  await expect(page.locator("#hint")).toContainText("blank_walk.bvh is on the character");
  await expect(page.locator("#bvh-about")).toContainText("Told by the skeleton's shape");
  await expect(page.locator("#bvh-joints")).toHaveAttribute("open", "");
  await page.locator("#bvh-mapping").scrollIntoViewIfNeeded();
  await page.screenshot({ path: info.outputPath("mapping.png") });
  // The head named by hand: kept with the file and used.
  const head = page.getByLabel("Head joint");
  const neck = (await head.locator("option").allTextContents()).find((t) => t === "J5");
  expect(neck).toBe("J5");
  await head.selectOption("J5");
  const rev = await revision(page);
  await page.locator("#apply-library").click();
  await revisionAbove(page, rev);
  await expect(page.locator("#message")).toBeHidden();
  await expect(head).toHaveValue("J5");
  // A joint the file has not is refused with the work kept.
  const before = await revision(page);
  await page.evaluate(() => {
    const sel = document.querySelector<HTMLSelectElement>('select[data-end="left_hand"]');
    const o = document.createElement("option");
    o.value = o.textContent = "NoSuchJoint";
    sel?.append(o);
    if (sel) sel.value = "NoSuchJoint";
  });
  await page.locator("#apply-library").click();
  await expect(page.locator("#message")).toContainText("no joint called \"NoSuchJoint\"");
  expect(await revision(page)).toBe(before);
});

test("a Mixamo, a CMU and a Rokoko take go onto an auto-rigged drawing, from the side and the front", async ({ page }, info) => {
  await openPage(page);
  await page.locator("#open-file").setInputFiles({ name: "my-drawing.png", mimeType: "image/png", buffer: pencilPhoto() });
  await expect(page.locator("#status")).toContainText("drawing on paper");
  await page.getByRole("button", { name: "Auto rig" }).click();
  await expect(page.locator("#tool-pose")).toHaveAttribute("aria-pressed", "true");
  const fps = Number(await page.locator("#fps").inputValue());
  for (const [name, view] of [
    ["mixamo_walk", "side"],
    ["cmu_jacks", "front"],
    ["rokoko_walk", "side"],
  ] as const) {
    await openMotion(page, name);
    await expect(page.locator("#message")).toBeHidden();
    await expect(page.locator("#hint")).toContainText(`${name}.bvh is on the character`);
    await expect(page.locator("#hint")).toContainText(`seen from the ${view}`);
    await moves(page, Math.round(fps / (view === "front" ? 2 : 4)), (n) => info.outputPath(n), `drawing-${name}`);
  }
  // The walk seen from the front too.
  await page.locator("#library-motion").selectOption("file:mixamo_walk.bvh");
  await page.locator("#bvh-view").selectOption("front");
  const rev = await revision(page);
  await page.locator("#apply-library").click();
  await revisionAbove(page, rev);
  await expect(page.locator("#hint")).toContainText("seen from the front");
  await moves(page, Math.round(fps / 4), (n) => info.outputPath(n), "drawing-mixamo-walk-front");
});

test("a broken or truncated BVH file gets one message and the work stays", async ({ page }) => {
  await openPage(page);
  const rev = await revision(page);
  const whole = take("mixamo_walk").toString("utf8");
  for (const [name, text, says] of [
    ["cut", whole.slice(0, whole.indexOf("MOTION") + 30), "broken"],
    ["empty", "HIERARCHY\n", "broken"],
    ["nan", whole.replace(/\n0 95 0 /, "\n0 nan 0 "), "broken"],
  ] as const) {
    await page.locator("#open-file").setInputFiles({ name: `${name}.bvh`, mimeType: "application/octet-stream", buffer: Buffer.from(text) });
    await expect(page.locator("#message")).toContainText(`Could not open the motion “${name}.bvh”`);
    await expect(page.locator("#message")).toContainText(says);
    await expect(page.locator("#message")).toContainText("Your work is kept");
  }
  expect(await revision(page)).toBe(rev);
  await expect(page.locator("#opened-motions")).toBeHidden();
});
