// Saves that are never lost, as a user would meet them: a save this page cannot restore (here,
// one written by a newer skelanim) is kept aside and offered for download rather than replaced by
// the next autosave; the page keeps the last few saves; a full storage is said on the page with the
// earlier saves kept; and a save from the one-slot layout of before still comes back.
import { expect, test, type Page } from "@playwright/test";
import { readFileSync } from "node:fs";
import { drag, imageOnPage, jointOnPage, look, makePng, openPage, revision, revisionAbove } from "./helpers";

interface Slot {
  key: number;
  version: number | null;
  aside: string | null;
  label: string;
}

/** The saves in the page's IndexedDB, oldest first, as the page's own origin reads them. */
async function slots(page: Page): Promise<Slot[]> {
  return page.evaluate(async () => {
    const db = await new Promise<IDBDatabase>((res, rej) => {
      const r = indexedDB.open("skelanim");
      r.onsuccess = () => res(r.result);
      r.onerror = () => rej(r.error);
    });
    const tx = db.transaction("saves", "readonly");
    const store = tx.objectStore("saves");
    const get = <T,>(r: IDBRequest<T>) => new Promise<T>((res, rej) => ((r.onsuccess = () => res(r.result)), (r.onerror = () => rej(r.error))));
    const [keys, values] = await Promise.all([get(store.getAllKeys()), get(store.getAll())]);
    db.close();
    return keys.map((k, i) => {
      const v = values[i] as { state: string; aside?: string; label: string };
      let version: number | null = null;
      try {
        version = JSON.parse(v.state).version ?? null;
      } catch {
        version = null;
      }
      return { key: Number(k), version, aside: v.aside ?? null, label: v.label };
    });
  });
}

/** Writes a save as a newer skelanim would: the newest save's record, with format version 99. */
async function plantFutureSave(page: Page): Promise<void> {
  await page.evaluate(async () => {
    const db = await new Promise<IDBDatabase>((res, rej) => {
      const r = indexedDB.open("skelanim");
      r.onsuccess = () => res(r.result);
      r.onerror = () => rej(r.error);
    });
    const get = <T,>(r: IDBRequest<T>) => new Promise<T>((res, rej) => ((r.onsuccess = () => res(r.result)), (r.onerror = () => rej(r.error))));
    const tx = db.transaction("saves", "readwrite");
    const store = tx.objectStore("saves");
    const keys = (await get(store.getAllKeys())).map(Number);
    const newest = keys.length ? Math.max(...keys) : 0;
    const base = newest ? ((await get(store.get(newest))) as { state: string; picture: number | null }) : null;
    const state = base ? JSON.parse(base.state) : { format: "skelanim-project", sample: true };
    state.version = 99;
    state.futureField = "from a newer skelanim";
    store.put({ state: JSON.stringify(state), label: "Future work", savedAt: Date.now(), picture: base?.picture ?? null }, newest + 1);
    await new Promise((res, rej) => ((tx.oncomplete = res), (tx.onerror = rej)));
    db.close();
  });
}

async function reloadReady(page: Page): Promise<void> {
  await page.reload();
  await expect(page.locator("body")).toHaveAttribute("data-ready", "1", { timeout: 60_000 });
}

/** Drags the sample's joint 1 somewhere new and waits until the autosave has stored it. */
async function editAndSave(page: Page, x: number): Promise<void> {
  const rev = await revision(page);
  await drag(page, await jointOnPage(page, 1), await imageOnPage(page, x, 120), 8);
  await revisionAbove(page, rev);
  const now = await revision(page);
  await expect.poll(async () => (await page.locator("body").getAttribute("data-saved")) ?? "").toMatch(new RegExp(`^${now}:`));
}

test("a save from a newer skelanim is kept aside, offered for download and never overwritten", async ({ page }) => {
  await openPage(page);
  await editAndSave(page, 300);
  await plantFutureSave(page);
  await reloadReady(page);
  const notice = page.locator("#save-notice");
  await expect(notice).toBeVisible();
  await expect(notice).toContainText("newer skelanim");
  await expect(notice).toContainText("kept aside");
  await expect(notice).toContainText("is open instead");
  // The older save opened in its place.
  await expect(page.locator("body")).toHaveAttribute("data-restored", "1");
  // A moment later, and after edits that are saved, the future save is still there, whole.
  await page.waitForTimeout(1000);
  await editAndSave(page, 200);
  await editAndSave(page, 260);
  await editAndSave(page, 320);
  await editAndSave(page, 280);
  const after = await slots(page);
  const future = after.filter((s) => s.version === 99);
  expect(future).toHaveLength(1);
  expect(future[0].aside).toContain("newer skelanim");
  // The newest three restorable saves are kept, besides the one kept aside.
  expect(after.filter((s) => s.aside === null)).toHaveLength(3);
  // The notice stays visible through tool changes, which clear the message line.
  await page.keyboard.press("j");
  await page.keyboard.press("p");
  await expect(notice).toBeVisible();
  const [file] = await Promise.all([page.waitForEvent("download"), page.getByRole("button", { name: "Download it" }).click()]);
  const kept = JSON.parse(readFileSync(await file.path(), "utf8"));
  expect(kept.version).toBe(99);
  expect(kept.futureField).toBe("from a newer skelanim");
  // Still there after another reload; Forget it is the only way it goes.
  await reloadReady(page);
  await expect(notice).toBeVisible();
  await page.getByRole("button", { name: "Forget it" }).click();
  await expect(notice).toBeHidden();
  await expect.poll(async () => (await slots(page)).filter((s) => s.version === 99)).toHaveLength(0);
});

test("when the only save cannot be restored the sample opens and the save stays", async ({ page }) => {
  await openPage(page);
  await plantFutureSave(page);
  await reloadReady(page);
  await expect(page.locator("#save-notice")).toContainText("newer skelanim");
  await expect(page.locator("body")).not.toHaveAttribute("data-restored", "1");
  // The autosave that used to write over it 300 ms after loading: nothing is written until an edit...
  await page.waitForTimeout(1500);
  expect((await slots(page)).map((s) => s.version)).toEqual([99]);
  // ...and an edit goes to a new slot.
  await editAndSave(page, 300);
  const after = await slots(page);
  expect(after.map((s) => s.version)).toEqual([99, 1]);
  expect(after[0].aside).toContain("newer skelanim");
  await expect(page.locator("#saved-at")).toContainText("Saved");
});

test("a full storage is said on the page, the work stays, and saving resumes when there is room", async ({ page }) => {
  await openPage(page);
  const cdp = await page.context().newCDPSession(page);
  const origin = new URL(page.url()).origin;
  // Room for a little more, not for a picture. (Chromium holds a page to a new quota only while
  // its storage has not been written to yet, so nothing is saved before this.)
  const usage = await page.evaluate(async () => (await navigator.storage.estimate()).usage ?? 0);
  await cdp.send("Storage.overrideQuotaForOrigin", { origin, quotaSize: usage + 2000 });
  // A picture whose bytes do not compress: it cannot fit in what is left.
  let seed = 1;
  const noise = () => ((seed = (seed * 1103515245 + 12345) & 0x7fffffff) >> 16) & 63;
  const png = makePng(700, 700, (x, y) => (Math.hypot(x - 350, y - 350) < 300 ? [190 + noise(), noise(), 190 + noise(), 255] : [255, 255, 255, 255]));
  expect(png.length).toBeGreaterThan(200_000);
  await page.locator("#open-file").setInputFiles({ name: "noisy.png", mimeType: "image/png", buffer: png });
  await expect.poll(async () => (await look(page)).magenta).toBeGreaterThan(0.02);
  await expect(page.locator("#save-problem")).toContainText("storage for this page is full");
  await expect(page.locator("#saved-at")).toHaveText("Not saved");
  expect(await slots(page)).toEqual([]);
  // The picture is still being worked on; once there is room the next change saves it all.
  await cdp.send("Storage.overrideQuotaForOrigin", { origin });
  await page.getByRole("button", { name: "Auto rig" }).click();
  await expect(page.locator("#saved-at")).toContainText("Saved");
  await expect(page.locator("#save-problem")).toBeHidden();
  await reloadReady(page);
  await expect(page.locator("body")).toHaveAttribute("data-restored", "1");
  await expect.poll(async () => (await look(page)).magenta).toBeGreaterThan(0.02);
});

test("a save in the one-slot layout of earlier versions still comes back", async ({ page }) => {
  await page.route("**/blank.html", (r) => r.fulfill({ contentType: "text/html", body: "<!doctype html><title>blank</title>" }));
  await page.goto("/blank.html");
  await page.evaluate(async () => {
    const db = await new Promise<IDBDatabase>((res, rej) => {
      const r = indexedDB.open("skelanim", 1);
      r.onupgradeneeded = () => r.result.createObjectStore("project");
      r.onsuccess = () => res(r.result);
      r.onerror = () => rej(r.error);
    });
    const tx = db.transaction("project", "readwrite");
    const state = { format: "skelanim-project", version: 1, sample: true, timeline: { fps: 10, length: 40 }, frame: 0 };
    tx.objectStore("project").put({ state: JSON.stringify(state), label: "Work from before", savedAt: Date.now() }, "state");
    tx.objectStore("project").put({ bytes: null }, "picture");
    await new Promise((res, rej) => ((tx.oncomplete = res), (tx.onerror = rej)));
    db.close();
  });
  await openPage(page);
  await expect(page.locator("body")).toHaveAttribute("data-restored", "1");
  await expect(page.locator("#status")).toContainText("Work from before");
  await expect(page.locator("#frames .frame")).toHaveCount(40);
  expect((await slots(page)).map((s) => s.label)).toEqual(["Work from before"]);
});

test("a browser whose storage cannot be opened says so, and the page still works and downloads the project", async ({ page }) => {
  // As a browser with storage switched off, or one whose database another version holds: every
  // open of it fails.
  await page.addInitScript(() => {
    const failing = () => {
      const r = {} as IDBOpenDBRequest & { error: DOMException };
      Object.defineProperty(r, "error", { value: new DOMException("storage is switched off", "UnknownError") });
      setTimeout(() => r.onerror?.call(r, new Event("error")), 0);
      return r;
    };
    Object.defineProperty(IDBFactory.prototype, "open", { value: failing });
  });
  await openPage(page);
  await expect(page.locator("#save-problem")).toBeVisible();
  await expect(page.locator("#save-problem")).toContainText("cannot be saved in this browser");
  await expect(page.locator("#saved-at")).toHaveText("Not saved");
  // Still an editor, and the work can leave as a file.
  const rev = await revision(page);
  await drag(page, await jointOnPage(page, 8), await imageOnPage(page, 470, 140), 8);
  await revisionAbove(page, rev);
  const [file] = await Promise.all([page.waitForEvent("download"), page.getByRole("button", { name: "Save project" }).click()]);
  expect(JSON.parse(readFileSync(await file.path(), "utf8")).format).toBe("skelanim-project");
});
