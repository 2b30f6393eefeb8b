// Privacy and offline, as a user meets them (issue 30): a session — the page, Auto rig, a pose, a
// GIF export, a picture of the user's own — asks nothing of any other origin and breaks none of
// the page's Content-Security-Policy; and after one visit the page installs, and with the network
// gone it reloads, edits, exports and opens a picture.
import { expect, test, type Page } from "@playwright/test";
import { drag, imageOnPage, jointOnPage, look, magentaStar, openPage, pixels, difference, revision, revisionAbove } from "./helpers";

test.use({ serviceWorkers: "allow" });

/** Collects the page's Content-Security-Policy violations from its first script on. */
async function watchPolicy(page: Page): Promise<void> {
  await page.addInitScript(() => {
    const seen: string[] = [];
    (window as unknown as { violations: string[] }).violations = seen;
    document.addEventListener("securitypolicyviolation", (e) => seen.push(`${e.violatedDirective} ${e.blockedURI}`));
  });
}

const violations = (page: Page) => page.evaluate(() => (window as unknown as { violations: string[] }).violations);

async function exportGif(page: Page): Promise<number> {
  await page.locator("#export-width").fill("96");
  await page.locator("#export-height").fill("96");
  const [file] = await Promise.all([page.waitForEvent("download"), page.getByRole("button", { name: "Export GIF" }).click()]);
  const { readFileSync } = await import("node:fs");
  return readFileSync(await file.path()).length;
}

/** Waits until the service worker controls the page (its files precached). */
async function controlled(page: Page): Promise<void> {
  await expect(page.locator("body")).toHaveAttribute("data-offline", "1");
  await page.evaluate(() => navigator.serviceWorker.ready);
  await expect.poll(() => page.evaluate(() => navigator.serviceWorker.controller !== null)).toBe(true);
  // Of the two wasm packages only the one the page runs is downloaded and kept.
  const kept = await page.evaluate(async () => {
    const urls: string[] = [];
    for (const key of await caches.keys()) for (const r of await (await caches.open(key)).keys()) urls.push(r.url);
    return urls.filter((u) => u.endsWith(".wasm")).length;
  });
  expect(kept).toBe(1);
}

test("a whole session asks nothing of another origin and keeps the page's security policy", async ({ page, context, baseURL }) => {
  const origin = new URL(baseURL ?? "http://127.0.0.1:4173").origin;
  const requests: string[] = [];
  context.on("request", (r) => requests.push(r.url()));
  await watchPolicy(page);
  await openPage(page);
  const policy = await page.locator('meta[http-equiv="Content-Security-Policy"]').getAttribute("content");
  expect(policy).toContain("default-src 'self'");
  await page.getByRole("button", { name: "Auto rig" }).click();
  await expect(page.locator("#message")).toBeHidden();
  const rev = await revision(page);
  await drag(page, await jointOnPage(page, 8), await imageOnPage(page, 470, 140), 8);
  await revisionAbove(page, rev);
  expect(await exportGif(page)).toBeGreaterThan(100);
  await page.locator("#open-file").setInputFiles({ name: "star.png", mimeType: "image/png", buffer: magentaStar() });
  await expect(page.locator("#status")).toContainText("star.png:");
  await expect.poll(async () => (await look(page)).magenta).toBeGreaterThan(0.05);
  await page.waitForTimeout(500);
  const foreign = requests.filter((u) => !u.startsWith(origin) && !u.startsWith("blob:") && !u.startsWith("data:"));
  expect(foreign).toEqual([]);
  expect(requests.length).toBeGreaterThan(3);
  expect(await violations(page)).toEqual([]);
});

test("after one visit the page installs, and offline it reloads, edits, opens a picture and exports", async ({ page, context }) => {
  await watchPolicy(page);
  await openPage(page);
  await controlled(page);
  // Chromium's own installability check: a manifest with its icons, and a service worker. The
  // test's browser context is a private one, which Chromium never installs from: that alone is
  // allowed.
  const cdp = await context.newCDPSession(page);
  const { installabilityErrors } = (await cdp.send("Page.getInstallabilityErrors")) as { installabilityErrors: { errorId: string }[] };
  expect(installabilityErrors.map((e) => e.errorId).filter((e) => e !== "in-incognito")).toEqual([]);

  await context.setOffline(true);
  await page.reload();
  await expect(page.locator("body")).toHaveAttribute("data-ready", "1", { timeout: 60_000 });
  await expect.poll(async () => (await look(page)).drawn).toBeGreaterThan(0.05);
  const before = await pixels(page);
  const rev = await revision(page);
  await drag(page, await jointOnPage(page, 8), await imageOnPage(page, 470, 140), 8);
  await revisionAbove(page, rev);
  expect(difference(before, await pixels(page))).toBeGreaterThan(0.003);
  expect(await exportGif(page)).toBeGreaterThan(100);
  // The model worker starts from the cache too.
  await page.locator("#open-file").setInputFiles({ name: "star.png", mimeType: "image/png", buffer: magentaStar() });
  await expect(page.locator("#status")).toContainText("star.png:");
  await expect(page.locator("#message")).toBeHidden();
  expect(await violations(page)).toEqual([]);
  await page.screenshot({ path: test.info().outputPath("offline.png") });
  await context.setOffline(false);
});
