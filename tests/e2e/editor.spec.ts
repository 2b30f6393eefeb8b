// The editor as a user meets it, with the real pointer and keyboard on both renderers: rigging in
// one click and by hand, posing by dragging and by sketching (live preview, refinement on
// release), undo and redo, area preservation on and off, depth, rig and pose files, a background
// that can be fixed, bad files, and a page that survives a lost GPU device and a panic.
import { expect, test, type Page } from "@playwright/test";
import { readFileSync } from "node:fs";
import type { PNG } from "pngjs";
import {
  areaPercent,
  difference,
  drag,
  imageOnPage,
  jointOnPage,
  look,
  magentaStar,
  makePng,
  openPage,
  pixels,
  revision,
  revisionAbove,
} from "./helpers";

// The sample rig (assets/sample_rig.json): 5 is the left hand, 6–8 the right shoulder, elbow and
// hand, 2 the pelvis.
const RIGHT_ELBOW = 7;
const RIGHT_HAND = 8;
const RIGHT_SHOULDER = 6;

async function statusText(page: Page): Promise<string> {
  return (await page.locator("#status").textContent()) ?? "";
}

async function download(page: Page, button: string): Promise<string> {
  const [file] = await Promise.all([page.waitForEvent("download"), page.getByRole("button", { name: button }).click()]);
  const path = await file.path();
  return readFileSync(path, "utf8");
}

function closeJoints(a: number[][], b: number[][]): boolean {
  return a.length === b.length && a.every((p, i) => Math.abs(p[0] - b[i][0]) < 1e-3 && Math.abs(p[1] - b[i][1]) < 1e-3);
}

test("a dragged joint moves the character while the button is down, Stage 2 refines on release, and undo and redo restore both", async ({ page }) => {
  await openPage(page);
  const before = await pixels(page);
  const rev = await revision(page);
  const hand = await jointOnPage(page, RIGHT_HAND);
  const target = await imageOnPage(page, 470, 140);
  await drag(page, hand, target, 12, true);
  // Still pressed: Stage 1 has redrawn, nothing is committed yet.
  await expect.poll(async () => difference(before, await pixels(page))).toBeGreaterThan(0.003);
  expect(await revision(page)).toBe(rev);
  await page.mouse.up();
  await revisionAbove(page, rev);
  const after = await pixels(page);
  expect(difference(before, after)).toBeGreaterThan(0.003);
  await expect(page.locator("#undo")).toBeEnabled();

  await page.keyboard.press("Control+z");
  await expect.poll(async () => difference(before, await pixels(page))).toBeLessThan(0.001);
  await page.keyboard.press("Control+Shift+z");
  await expect.poll(async () => difference(after, await pixels(page))).toBeLessThan(0.001);
  await page.keyboard.press("Control+z");
  await page.keyboard.press("Control+y");
  await expect.poll(async () => difference(after, await pixels(page))).toBeLessThan(0.001);
  // Reset pose puts the rest pose back, as one more undoable step.
  await page.getByRole("button", { name: "Reset pose" }).click();
  await expect.poll(async () => difference(before, await pixels(page))).toBeLessThan(0.001);
});

test("a sketched stroke from the shoulder re-poses the arm along it", async ({ page }) => {
  await openPage(page);
  await page.keyboard.press("s");
  await expect(page.locator("#tool-sketch")).toHaveAttribute("aria-pressed", "true");
  const shoulder = await jointOnPage(page, RIGHT_SHOULDER);
  const end = await imageOnPage(page, 300, 30);
  const rev = await revision(page);
  await drag(page, shoulder, end, 20);
  await revisionAbove(page, rev);
  // The arm's chain ends at the hand, which lands at the end of the stroke.
  const hand = await jointOnPage(page, RIGHT_HAND);
  expect(Math.hypot(hand[0] - end[0], hand[1] - end[1])).toBeLessThan(6);
  const elbow = await jointOnPage(page, RIGHT_ELBOW);
  expect(elbow[1]).toBeLessThan(shoulder[1]);
  // A click is not a stroke: a message, and nothing changes.
  const rev2 = await revision(page);
  await page.mouse.click(shoulder[0], shoulder[1]);
  await expect(page.locator("#message")).toContainText("did not start on a joint or was too short");
  expect(await revision(page)).toBe(rev2);
});

test("auto rig gives a picture a rig in one click, and a limb can then be posed", async ({ page }) => {
  await openPage(page);
  await page.locator("#open-file").setInputFiles({ name: "star.png", mimeType: "image/png", buffer: magentaStar() });
  await expect(page.locator("#status")).toContainText("star.png:");
  expect(await statusText(page)).not.toContain("joints");
  await expect(page.locator("#tool-pose")).toBeDisabled();
  await page.getByRole("button", { name: "Auto rig" }).click();
  await expect(page.locator("#status")).toContainText(/\d+ joints · \d+ bones/);
  await expect(page.locator("#tool-pose")).toHaveAttribute("aria-pressed", "true");
  const joints = await page.evaluate(() => (window as unknown as { skelanim: { engine: { joints(): number[][] } } }).skelanim.engine.joints());
  expect(joints.length).toBeGreaterThanOrEqual(6);
  // The last joint is a limb's end (joints run from the middle outwards).
  const before = await pixels(page);
  const tip = await jointOnPage(page, joints.length - 1);
  const rev = await revision(page);
  await drag(page, tip, [tip[0] + 40, tip[1] + 30]);
  await revisionAbove(page, rev);
  expect(difference(before, await pixels(page))).toBeGreaterThan(0.002);
  expect((await look(page)).magenta).toBeGreaterThan(0.05);
});

test("a rig can be built by hand: joints by clicking, a bone by dragging between them", async ({ page }) => {
  await openPage(page);
  await page.locator("#open-file").setInputFiles({ name: "star.png", mimeType: "image/png", buffer: magentaStar() });
  await expect(page.locator("#tool-joint")).toHaveAttribute("aria-pressed", "true");
  await expect(page.locator("#hint")).toContainText("suggested joints");
  const a = await imageOnPage(page, 150, 150);
  const b = await imageOnPage(page, 150, 60);
  await page.mouse.click(a[0], a[1]);
  await expect(page.locator("#status")).toContainText("1 joint · 0 bones");
  await page.keyboard.press("b");
  await drag(page, a, b);
  await expect(page.locator("#status")).toContainText("2 joints · 1 bone");
  await expect(page.locator("#tool-pose")).toBeEnabled();
  // Undo takes the bone and its new end joint away in one step.
  await page.keyboard.press("Control+z");
  await expect(page.locator("#status")).toContainText("1 joint · 0 bones");
});

test("the area readout stays near 100% while a bone stretches, and leaves it without area preservation", async ({ page }) => {
  await openPage(page);
  await expect(page.locator("#area")).toHaveText("Area 100.0%");
  const hand = await jointOnPage(page, RIGHT_HAND);
  const far = await imageOnPage(page, 500, 380);
  await drag(page, hand, far, 12, true);
  const live = await areaPercent(page);
  expect(Math.abs(live - 100)).toBeLessThan(2);
  await page.mouse.up();
  await expect.poll(async () => Math.abs((await areaPercent(page)) - 100)).toBeLessThan(2);
  await page.getByLabel("Keep the area").uncheck();
  await expect.poll(async () => Math.abs((await areaPercent(page)) - 100)).toBeGreaterThan(2);
  await expect(page.locator("#area")).toContainText("not kept");
  await page.getByLabel("Keep the area").check();
  await expect.poll(async () => Math.abs((await areaPercent(page)) - 100)).toBeLessThan(2);
});

test("after a pose that overlaps, a depth click changes which part is on top", async ({ page }) => {
  await openPage(page);
  // The right forearm and hand swung across the chest.
  const hand = await jointOnPage(page, RIGHT_HAND);
  const across = await imageOnPage(page, 240, 250);
  const rev = await revision(page);
  await drag(page, hand, across);
  await revisionAbove(page, rev);
  await expect(page.locator("#status")).toContainText("parts overlap");
  const armOnTop = await pixels(page);
  await page.keyboard.press("d");
  // Click the chest where the arm is not: the chest comes in front and hides the hand.
  const chest = await imageOnPage(page, 236, 200);
  const rev2 = await revision(page);
  await page.mouse.click(chest[0], chest[1]);
  await revisionAbove(page, rev2);
  await expect.poll(async () => difference(armOnTop, await pixels(page))).toBeGreaterThan(0.002);
});

test("rig and pose files open by their content and save back the same", async ({ page }) => {
  await openPage(page);
  const rigText = readFileSync("assets/sample_rig.json", "utf8");
  const poseText = readFileSync("assets/sample_pose.json", "utf8");
  await page.locator("#open-file").setInputFiles({ name: "rig.json", mimeType: "application/json", buffer: Buffer.from(rigText) });
  await expect(page.locator("#hint")).toContainText("Opened the rig from rig.json");
  await expect(page.locator("#tool-pose")).toHaveAttribute("aria-pressed", "true");
  const rev = await revision(page);
  await page.locator("#open-file").setInputFiles({ name: "pose.json", mimeType: "application/json", buffer: Buffer.from(poseText) });
  await revisionAbove(page, rev);
  await expect(page.locator("#message")).toBeHidden();
  const rig = JSON.parse(await download(page, "Save rig"));
  const wantRig = JSON.parse(rigText);
  expect(rig.bones).toEqual(wantRig.bones);
  expect(closeJoints(rig.joints, wantRig.joints)).toBe(true);
  const pose = JSON.parse(await download(page, "Save pose"));
  expect(closeJoints(pose.joints, JSON.parse(poseText).joints)).toBe(true);
});

test("files that do not fit are refused with a message and the work stays", async ({ page }) => {
  await openPage(page);
  const before = await statusText(page);
  const far = { joints: [[1e30, 0], [10, 10]], bones: [[0, 1]] };
  await page.locator("#open-file").setInputFiles({ name: "far.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(far)) });
  await expect(page.locator("#message")).toContainText("far outside");
  await expect(page.locator("#message")).toContainText("Your work is kept");
  const wrong = { joints: [[1, 2]] };
  await page.locator("#open-file").setInputFiles({ name: "pose.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(wrong)) });
  await expect(page.locator("#message")).toContainText("the rig has 15");
  await page.locator("#open-file").setInputFiles({ name: "x.json", mimeType: "application/json", buffer: Buffer.from("{ not json") });
  await expect(page.locator("#message")).toContainText("not valid JSON");
  // A rig whose roles name a joint it does not have.
  const rig = JSON.parse(readFileSync("assets/sample_rig.json", "utf8")) as Record<string, unknown>;
  rig.roles = { tail: [0, 99] };
  await page.locator("#open-file").setInputFiles({ name: "roles.json", mimeType: "application/json", buffer: Buffer.from(JSON.stringify(rig)) });
  await expect(page.locator("#message")).toContainText("names joint 99");
  await expect(page.locator("#message")).toContainText("Your work is kept");
  expect(await statusText(page)).toBe(before);
});

test("an opaque picture with stray translucent pixels is keyed, and the user can switch to alpha and back", async ({ page }) => {
  await openPage(page);
  // A black cross on white; a few half-transparent pixels in two corners.
  const png = makePng(240, 200, (x, y) => {
    if ((x < 2 && y < 2) || (x > 237 && y > 197)) return [255, 255, 255, 100];
    const inside = (Math.abs(x - 120) < 15 && y > 20 && y < 180) || (Math.abs(y - 100) < 15 && x > 20 && x < 220);
    return inside ? [0, 0, 0, 255] : [255, 255, 255, 255];
  });
  await page.locator("#open-file").setInputFiles({ name: "cross.png", mimeType: "image/png", buffer: png });
  await expect(page.locator("#status")).toContainText("(keyed)");
  await page.getByRole("button", { name: "Auto rig" }).click();
  // A cross: four arm ends and a centre, not a rectangle's two ends.
  await expect(page.locator("#status")).toContainText(/([5-9]|\d\d) joints/);
  await page.locator("#mask-mode").selectOption("alpha");
  await expect(page.locator("#status")).toContainText("(alpha)");
  await page.locator("#mask-mode").selectOption("key");
  await expect(page.locator("#status")).toContainText("(keyed)");
  // The eyedropper keys out the colour clicked.
  await page.getByRole("button", { name: "Pick colour" }).click();
  const corner = await imageOnPage(page, 10, 190);
  await page.mouse.click(corner[0], corner[1]);
  await expect(page.locator("#key-swatch")).toHaveAttribute("title", /rgb\(255, 255, 255\)/);
});

/** Raises the sample's right hand and gives the canvas as it then looks. */
async function raisedHand(page: Page): Promise<PNG> {
  const hand = await jointOnPage(page, RIGHT_HAND);
  const rev = await revision(page);
  await drag(page, hand, [hand[0] + 60, hand[1] - 120]);
  await revisionAbove(page, rev);
  return pixels(page);
}

/** Keeps every WebGPU device the page asks for, so the test can destroy them as a driver would. */
async function keepDevices(page: Page): Promise<void> {
  await page.addInitScript({
    content: `
      window.__devices = [];
      const original = GPUAdapter.prototype.requestDevice;
      GPUAdapter.prototype.requestDevice = async function (desc) {
        const d = await original.call(this, desc);
        window.__devices.push(d);
        return d;
      };`,
  });
}

/** Destroys every WebGPU device the page has made so far; returns how many. */
function destroyDevices(page: Page): Promise<number> {
  return page.evaluate(() => {
    const devices = (window as unknown as { __devices: { destroy(): void }[] }).__devices;
    const gone = devices.splice(0);
    gone.forEach((d) => d.destroy());
    return gone.length;
  });
}

/** The sizes of the wasm files the page itself has loaded. */
function wasmLoaded(page: Page): Promise<number[]> {
  return page.evaluate(() =>
    (performance.getEntriesByType("resource") as PerformanceResourceTiming[])
      .filter((e) => new URL(e.name).pathname.endsWith(".wasm"))
      .map((e) => e.decodedBodySize),
  );
}

/** pkg-webgpu/ is about 2.3 MB, pkg/ (with WebGL2) about 4.2 MB, before compression. */
const SMALL_WASM = 3_200_000;

test("the page loads one wasm package: the smaller WebGPU-only one where WebGPU works, else the one with WebGL2", async ({ page }, info) => {
  await openPage(page);
  const sizes = await wasmLoaded(page);
  expect(sizes).toHaveLength(1);
  if (info.project.name === "webgpu") expect(sizes[0]).toBeLessThan(SMALL_WASM);
  else expect(sizes[0]).toBeGreaterThan(SMALL_WASM);
});

test("a browser that never says whether it has a WebGPU adapter still gets a page, drawn with WebGL2", async ({ page }, info) => {
  test.skip(info.project.name !== "webgpu", "needs a browser with WebGPU");
  await page.addInitScript({ content: `navigator.gpu.requestAdapter = () => new Promise(() => {});` });
  await openPage(page);
  await expect(page.locator("#renderer")).toHaveText("WebGL2");
  const sizes = await wasmLoaded(page);
  expect(sizes).toHaveLength(1);
  expect(sizes[0]).toBeGreaterThan(SMALL_WASM);
});

test("a destroyed GPU device is replaced and the character is drawn again, work intact", async ({ page }, info) => {
  test.skip(info.project.name !== "webgpu", "only WebGPU devices can be destroyed from the page");
  await keepDevices(page);
  await openPage(page);
  const posed = await raisedHand(page);
  expect(await destroyDevices(page)).toBeGreaterThan(0);
  await expect(page.locator("body")).toHaveAttribute("data-recoveries", /[1-9]/, { timeout: 15_000 });
  await expect.poll(async () => difference(posed, await pixels(page))).toBeLessThan(0.002);
  await expect(page.locator("#undo")).toBeEnabled();
  // Still a working editor.
  await page.keyboard.press("Control+z");
  await expect.poll(async () => difference(posed, await pixels(page))).toBeGreaterThan(0.003);
});

test("a GPU device lost twice moves the work to the package that draws with WebGL2: the pose kept, still an editor", async ({ page }, info) => {
  test.skip(info.project.name !== "webgpu", "only WebGPU devices can be destroyed from the page");
  await keepDevices(page);
  await openPage(page);
  expect(await wasmLoaded(page)).toHaveLength(1);
  await raisedHand(page);
  const joints = () =>
    page.evaluate(() => (window as unknown as { skelanim: { engine: { joints(): number[][] } } }).skelanim.engine.joints());
  const posed = await joints();
  // Twice within 10 s: the page gives up on WebGPU, as after a GPU that keeps failing.
  expect(await destroyDevices(page)).toBeGreaterThan(0);
  await expect(page.locator("body")).toHaveAttribute("data-recoveries", "1", { timeout: 15_000 });
  expect(await destroyDevices(page)).toBeGreaterThan(0);
  await expect(page.locator("body")).toHaveAttribute("data-renderer", "WebGL2", { timeout: 20_000 });
  await expect(page.locator("#renderer")).toHaveText("WebGL2");
  await expect(page.locator("#hint")).toContainText("Your work is kept");
  const sizes = await wasmLoaded(page);
  expect(sizes).toHaveLength(2);
  expect(Math.max(...sizes)).toBeGreaterThan(SMALL_WASM);
  // The pose as it was, drawn (the stage may be a little taller: the hint line is shorter).
  expect(closeJoints(await joints(), posed)).toBe(true);
  await expect.poll(async () => (await look(page)).skin).toBeGreaterThan(0.002);
  await page.screenshot({ path: test.info().outputPath("moved-to-webgl.png") });
  // Still an editor, in the other package: a pose, undone.
  const hand = await jointOnPage(page, RIGHT_HAND);
  const rev = await revision(page);
  await drag(page, hand, [hand[0] + 30, hand[1] + 40]);
  await revisionAbove(page, rev);
  expect(closeJoints(await joints(), posed)).toBe(false);
  await page.keyboard.press("Control+z");
  await expect.poll(async () => closeJoints(await joints(), posed)).toBe(true);
});

test("a lost WebGL2 context is recovered like a lost device: drawn again, work intact", async ({ page }, info) => {
  test.skip(info.project.name !== "webgl", "the WebGL2 renderer's context");
  await openPage(page);
  const posed = await raisedHand(page);
  // As a GPU reset would: the context the renderer draws with is taken away.
  const lost = await page.evaluate(() => {
    const canvas = document.getElementById("view") as HTMLCanvasElement;
    const gl = canvas.getContext("webgl2");
    const ext = gl?.getExtension("WEBGL_lose_context");
    ext?.loseContext();
    return gl?.isContextLost() ?? false;
  });
  expect(lost).toBe(true);
  await expect(page.locator("body")).toHaveAttribute("data-recoveries", /[1-9]/, { timeout: 15_000 });
  await expect.poll(async () => difference(posed, await pixels(page))).toBeLessThan(0.002);
  // Still a working editor on the new canvas.
  await page.keyboard.press("Control+z");
  await expect.poll(async () => difference(posed, await pixels(page))).toBeGreaterThan(0.003);
  const again = await jointOnPage(page, RIGHT_HAND);
  const rev2 = await revision(page);
  await drag(page, again, [again[0] + 30, again[1]]);
  await revisionAbove(page, rev2);
});

test("a panic is told once with a banner, no call reaches the broken handle, and a reload brings the saved work back", async ({ page }) => {
  const errors: string[] = [];
  const stops: string[] = [];
  await openPage(page);
  page.on("pageerror", (e) => errors.push(e.message));
  page.on("console", (m) => {
    if (m.type() === "error" && m.text().startsWith("skelanim stopped")) stops.push(m.text());
  });
  // A pose, saved.
  const hand = await jointOnPage(page, RIGHT_HAND);
  const rev = await revision(page);
  await drag(page, hand, [hand[0] + 40, hand[1] - 30]);
  await revisionAbove(page, rev);
  await expect(page.locator("#saved-at")).toContainText("Saved");
  const posed = await pixels(page);
  await page.evaluate(() => {
    try {
      (window as unknown as { skelanim: { engine: { panicForTest(): void } } }).skelanim.engine.panicForTest();
    } catch {
      // The engine reports the panic through its banner.
    }
  });
  await expect(page.locator("#banner")).toBeVisible();
  await expect(page.locator("#banner")).toContainText("last saved is kept");
  await expect(page.locator("#banner")).toContainText("Reload");
  // Everything the user may still press: each call is refused at once, none reaches the wasm
  // (a call on the trapped handle would throw "recursive use of an object" as a page error).
  await page.getByRole("button", { name: "Auto rig" }).click();
  await page.keyboard.press("Control+z");
  await drag(page, [hand[0] + 40, hand[1] - 30], [hand[0], hand[1]]);
  await page.waitForTimeout(1500);
  expect(errors).toEqual([]);
  expect(stops).toHaveLength(1);
  // The autosave wrote nothing over the last good save.
  await page.reload();
  await expect(page.locator("body")).toHaveAttribute("data-ready", "1", { timeout: 60_000 });
  await expect.poll(async () => difference(posed, await pixels(page))).toBeLessThan(0.002);
});

test("fine tuning: a dragged point pulls its neighbourhood, a sketch curve reshapes the outline, both undoable", async ({ page }) => {
  await openPage(page);
  const start = await pixels(page);
  // Shortcuts still work after a checkbox was clicked.
  await page.getByLabel("Regions (by bone)").check();
  await page.getByLabel("Regions (by bone)").uncheck();
  await page.keyboard.press("g");
  await expect(page.locator("#tool-drag")).toHaveAttribute("aria-pressed", "true");
  await page.locator("#drag-radius").fill("40");
  await page.locator("#drag-radius").dispatchEvent("change");
  const cheek = await imageOnPage(page, 300, 110);
  const rev = await revision(page);
  await drag(page, cheek, [cheek[0] + 30, cheek[1]]);
  await revisionAbove(page, rev);
  const dragged = await pixels(page);
  expect(difference(start, dragged)).toBeGreaterThan(0.001);
  await expect(page.locator("#undo")).toHaveAttribute("title", /Drag a point/);

  await page.keyboard.press("c");
  // Along the right side of the trousers, bulging outwards.
  const pts: [number, number][] = [];
  for (let k = 0; k <= 12; k++) pts.push(await imageOnPage(page, 300 + 14 * Math.sin((Math.PI * k) / 12), 330 + 8 * k));
  const rev2 = await revision(page);
  await page.mouse.move(pts[0][0], pts[0][1]);
  await page.mouse.down();
  for (const p of pts.slice(1)) await page.mouse.move(p[0], p[1]);
  await page.mouse.up();
  await revisionAbove(page, rev2);
  expect(difference(dragged, await pixels(page))).toBeGreaterThan(0.0005);
  await expect(page.locator("#undo")).toHaveAttribute("title", /Reshape the outline/);
  await page.keyboard.press("Control+z");
  await page.keyboard.press("Control+z");
  await expect.poll(async () => difference(start, await pixels(page))).toBeLessThan(0.001);
});

test("the wheel zooms about the pointer and 0 fits the picture again", async ({ page }) => {
  await openPage(page);
  const fitted = await pixels(page);
  const face = await imageOnPage(page, 256, 110);
  await page.mouse.move(face[0], face[1]);
  await page.mouse.wheel(0, -600);
  await expect.poll(async () => difference(fitted, await pixels(page))).toBeGreaterThan(0.05);
  // The point under the pointer stays under it.
  const after = await imageOnPage(page, 256, 110);
  expect(Math.hypot(after[0] - face[0], after[1] - face[1])).toBeLessThan(3);
  await page.keyboard.press("0");
  await expect.poll(async () => difference(fitted, await pixels(page))).toBeLessThan(0.001);
});

test("the Parts tool names each chain on it, and renaming one is saved with the rig and undone", async ({ page }, info) => {
  await openPage(page);
  await page.locator("#tool-parts").click();
  await expect(page.locator("#tool-parts")).toHaveAttribute("aria-pressed", "true");
  await expect(page.locator("#sketch")).toBeVisible();
  await page.screenshot({ path: info.outputPath("parts.png") });
  // The sample's joints 3–5 are its right arm (on the viewer's left): click halfway along 3–4.
  const a = await jointOnPage(page, 3);
  const b = await jointOnPage(page, 4);
  await page.mouse.click((a[0] + b[0]) / 2, (a[1] + b[1]) / 2);
  await expect(page.locator("#part-chooser")).toBeVisible();
  await expect(page.locator("#part-role")).toHaveValue("arm_right");
  const rev = await revision(page);
  await page.locator("#part-role").selectOption("arm_left");
  await revisionAbove(page, rev);
  await expect(page.locator("#hint")).toContainText("left arm");
  const roles = await page.evaluate(() => {
    const e = (window as unknown as { skelanim: { engine: { rigJson(): string } } }).skelanim.engine;
    return (JSON.parse(e.rigJson()) as { roles?: Record<string, number[]> }).roles;
  });
  expect(roles?.arm_left).toEqual([1, 3, 4, 5]);
  expect(roles?.arm_right).toBeUndefined();
  await page.screenshot({ path: info.outputPath("parts-renamed.png") });
  // One undo step takes the name back.
  await page.evaluate(() => (document.activeElement as HTMLElement | null)?.blur());
  await page.keyboard.press("Control+z");
  await expect(page.locator("#part-role")).toHaveValue("arm_right");
  // Another tool hides the chooser and the names.
  await page.keyboard.press("j");
  await expect(page.locator("#part-chooser")).toBeHidden();
  await expect(page.locator("#sketch")).toBeHidden();
});
