// Projects that are never lost: shortly after every change, and at once when the tab is hidden
// or closed, the document is written to IndexedDB, and it is read back when the page loads.
//
// What holds:
// - every save goes to a new slot (an increasing key), so a write never replaces an earlier one;
//   the newest `KEEP` restorable saves stay, older ones are dropped in the same transaction that
//   writes the new one — until it commits, the previous saves stand whole;
// - a save the page cannot restore (from a newer skelanim, broken, a picture that no longer
//   decodes) is marked aside and never dropped by the pruning: only the user's "Forget it"
//   deletes it, and it can be downloaded as a project file;
// - the picture's bytes are written only when another picture came in, once, and shared by the
//   saves that show it; a picture no save refers to is deleted with the last save that did.
import type { Engine } from "./engine";

const DB_NAME = "skelanim";
/** Version 1 kept one save under the keys "state" and "picture" of the store "project". */
const DB_VERSION = 2;
const SAVES = "saves";
const PICTURES = "pictures";
const LEGACY = "project";
/** Restorable saves kept, newest first. */
export const KEEP = 3;
/** Wait this long after a change before saving, so a burst of edits is one write. */
const DELAY_MS = 300;

/** One save as stored: the document without its picture, and the key of its picture's bytes. */
interface SaveRecord {
  state: string;
  label: string;
  savedAt: number;
  /** Key in PICTURES, or null for the built-in sample. */
  picture: number | null;
  /** Why it could not be restored; set once, and then the pruning leaves it alone. */
  aside?: string;
}

export interface Saved {
  key: number;
  state: string;
  picture: Uint8Array | null;
  pictureKey: number | null;
  label: string;
  savedAt: number;
  aside?: string;
}

function request<T>(r: IDBRequest<T>): Promise<T> {
  return new Promise((resolve, reject) => {
    r.onsuccess = () => resolve(r.result);
    r.onerror = () => reject(r.error);
  });
}

function done(tx: IDBTransaction): Promise<void> {
  return new Promise((resolve, reject) => {
    tx.oncomplete = () => resolve();
    tx.onabort = tx.onerror = () => reject(tx.error ?? new Error("the save was aborted"));
  });
}

/** Moves a version 1 save into the slots, inside the upgrade's own transaction (all or nothing). */
function migrate(tx: IDBTransaction): void {
  const legacy = tx.objectStore(LEGACY);
  const saves = tx.objectStore(SAVES);
  const pictures = tx.objectStore(PICTURES);
  const state = legacy.get("state");
  state.onsuccess = () => {
    const s = state.result;
    if (!s || typeof s.state !== "string") return;
    const picture = legacy.get("picture");
    picture.onsuccess = () => {
      const bytes = picture.result?.bytes;
      const hasPicture = bytes instanceof Uint8Array;
      if (hasPicture) pictures.put({ bytes }, 1);
      const record: SaveRecord = {
        state: s.state,
        label: String(s.label ?? ""),
        savedAt: Number(s.savedAt ?? Date.now()),
        picture: hasPicture ? 1 : null,
      };
      saves.put(record, 1);
    };
  };
}

function openDb(): Promise<IDBDatabase> {
  if (typeof indexedDB === "undefined") return Promise.reject(new Error("this browser offers no IndexedDB"));
  const r = indexedDB.open(DB_NAME, DB_VERSION);
  r.onupgradeneeded = (e) => {
    const db = r.result;
    const tx = r.transaction;
    if (!db.objectStoreNames.contains(SAVES)) db.createObjectStore(SAVES);
    if (!db.objectStoreNames.contains(PICTURES)) db.createObjectStore(PICTURES);
    if (e.oldVersion === 1 && db.objectStoreNames.contains(LEGACY) && tx) migrate(tx);
  };
  const opened = request(r);
  return new Promise((resolve, reject) => {
    r.onblocked = () =>
      reject(new Error("another skelanim tab holds an older version of its storage open; close it and reload"));
    opened.then(resolve, reject);
  });
}

/** Every save, newest first, with its picture's bytes. */
async function readAll(db: IDBDatabase): Promise<Saved[]> {
  const tx = db.transaction([SAVES, PICTURES], "readonly");
  const saves = tx.objectStore(SAVES);
  const [keys, values] = await Promise.all([request(saves.getAllKeys()), request(saves.getAll())]);
  const pictures = tx.objectStore(PICTURES);
  const out: Saved[] = [];
  for (let i = 0; i < keys.length; i++) {
    const v = values[i] as Partial<SaveRecord> | undefined;
    if (!v || typeof v.state !== "string") continue;
    const pictureKey = typeof v.picture === "number" ? v.picture : null;
    const p = pictureKey === null ? null : await request(pictures.get(pictureKey));
    out.push({
      key: Number(keys[i]),
      state: v.state,
      picture: p?.bytes instanceof Uint8Array ? p.bytes : null,
      pictureKey,
      label: String(v.label ?? ""),
      savedAt: Number(v.savedAt ?? 0),
      aside: typeof v.aside === "string" ? v.aside : undefined,
    });
  }
  return out.sort((a, b) => b.key - a.key);
}

/** Deletes the pictures no save refers to (`used` holds the keys of those that one does). */
async function dropUnused(pictures: IDBObjectStore, used: Set<number>): Promise<void> {
  for (const p of (await request(pictures.getAllKeys())).map(Number)) {
    if (!used.has(p)) pictures.delete(p);
  }
}

/** A save that cannot be restored, as a project file the user can keep (the picture inside). */
export function savedAsFile(s: Saved): string {
  try {
    const project = JSON.parse(s.state);
    if (project && typeof project === "object" && s.picture) {
      let bin = "";
      for (let i = 0; i < s.picture.length; i += 0x8000) {
        bin += String.fromCharCode(...s.picture.subarray(i, i + 0x8000));
      }
      project.picture = btoa(bin);
    }
    return JSON.stringify(project);
  } catch {
    // Not even JSON: the text as it was stored is still the user's.
    return s.state;
  }
}

/** What the page needs to know after the saves were read at load. */
export interface Restored {
  /** The save now open, if one could be restored. */
  open: Saved | null;
  /** Saves kept aside because they could not be restored, newest first (this load's and before). */
  aside: Saved[];
}

export class Autosave {
  private timer: number | null = null;
  private savedRevision = -1;
  private savedFrame = -1;
  private savedPicture = -1;
  /** Key of the stored bytes of the picture shown, once they are stored. */
  private pictureKey: number | null = null;
  private db: Promise<IDBDatabase> | null = null;
  private writing: Promise<void> = Promise.resolve();
  /** Set after a failure, so the next success can say the work is safe again. */
  private failing = false;
  /** How long the last save took to prepare and hand over (ms), for the timing script. */
  lastSaveMs = 0;

  constructor(
    private readonly engine: Engine,
    private readonly label: () => string,
    private readonly events: {
      fail(message: string): void;
      saved(at: Date, recovered: boolean): void;
    },
  ) {
    const flush = () => {
      if (document.visibilityState === "hidden") void this.flush();
    };
    document.addEventListener("visibilitychange", flush);
    window.addEventListener("pagehide", () => void this.flush());
  }

  private database(): Promise<IDBDatabase> {
    this.db ??= openDb();
    // A failed open is tried again next time (the user may have closed the other tab).
    this.db.catch(() => (this.db = null));
    return this.db;
  }

  /**
   * Reads the saves and restores the newest one `restore` accepts (it returns null, or why it
   * cannot). One it refuses is marked aside (kept, never pruned) and the next older one is tried.
   * Nothing else is written.
   */
  async restore(restore: (s: Saved) => string | null): Promise<Restored> {
    const db = await this.database();
    const all = await readAll(db);
    const aside = all.filter((s) => s.aside !== undefined);
    let open: Saved | null = null;
    for (const s of all) {
      if (s.aside !== undefined) continue;
      const refused = restore(s);
      if (refused === null) {
        open = s;
        break;
      }
      s.aside = refused;
      aside.push(s);
      const tx = db.transaction(SAVES, "readwrite");
      const record: SaveRecord = { state: s.state, label: s.label, savedAt: s.savedAt, picture: s.pictureKey, aside: s.aside };
      tx.objectStore(SAVES).put(record, s.key);
      await done(tx);
    }
    if (open) this.pictureKey = open.pictureKey;
    aside.sort((a, b) => b.key - a.key);
    return { open, aside };
  }

  /** The document as it is now counts as saved (just restored, or the sample shown at start). */
  markSaved(): void {
    try {
      const summary = this.engine.summary();
      this.savedRevision = summary.revision;
      this.savedFrame = Number(summary.frame);
      const serial = this.engine.pictureSerial();
      // The sample's picture needs no bytes; a restored one has them stored already.
      if (this.pictureKey !== null || this.engine.pictureFile() === undefined) this.savedPicture = serial;
    } catch {
      // Left unsaved: the next change saves everything.
    }
  }

  /** Deletes a save kept aside, on the user's word. */
  async forget(key: number): Promise<void> {
    const db = await this.database();
    const tx = db.transaction([SAVES, PICTURES], "readwrite");
    tx.objectStore(SAVES).delete(key);
    await done(tx);
    await this.collect(db);
  }

  /** The document may have changed: save it soon. */
  schedule(): void {
    if (this.timer !== null) return;
    this.timer = window.setTimeout(() => {
      this.timer = null;
      void this.flush();
    }, DELAY_MS);
  }

  /** Saves now if anything changed since the last save; resolves when it is written. */
  flush(): Promise<void> {
    if (this.timer !== null) {
      clearTimeout(this.timer);
      this.timer = null;
    }
    let summary;
    try {
      summary = this.engine.summary();
    } catch {
      return this.writing;
    }
    const revision = summary.revision;
    const frame = Number(summary.frame);
    const serial = this.engine.pictureSerial();
    if (revision === this.savedRevision && frame === this.savedFrame && serial === this.savedPicture) {
      return this.writing;
    }
    const t0 = performance.now();
    let state: string;
    let picture: Uint8Array | undefined;
    const newPicture = serial !== this.savedPicture;
    try {
      state = this.engine.projectState();
      if (newPicture) picture = this.engine.pictureFile();
    } catch {
      return this.writing;
    }
    this.savedRevision = revision;
    this.savedFrame = frame;
    this.savedPicture = serial;
    const label = this.label();
    this.writing = this.writing.then(async () => {
      try {
        const db = await this.database();
        await this.write(db, { state, label, savedAt: Date.now(), picture: null }, newPicture, picture ?? null);
        // What is safely stored, for anyone watching (the browser tests wait on it).
        document.body.dataset.saved = `${revision}:${frame}`;
        this.events.saved(new Date(), this.failing);
        this.failing = false;
      } catch (e) {
        // Try again on the next change; the previous saves are still whole.
        this.savedRevision = this.savedPicture = -1;
        this.failing = true;
        this.events.fail(`Could not save your work in this browser: ${describe(e)}. Your earlier saves are kept; Save project downloads this one.`);
      }
    });
    this.lastSaveMs = performance.now() - t0;
    return this.writing;
  }

  /** One transaction: the new save in a new slot, its picture if new, and the pruning. */
  private async write(db: IDBDatabase, record: SaveRecord, newPicture: boolean, bytes: Uint8Array | null): Promise<void> {
    const tx = db.transaction([SAVES, PICTURES], "readwrite");
    const committed = done(tx);
    // A failed request aborts the transaction; `committed` carries the error.
    committed.catch(() => undefined);
    try {
      await this.fill(tx, record, newPicture, bytes);
      await committed;
    } catch (e) {
      // The transaction's own error says why (a full storage); a request's only that it ended.
      throw tx.error ?? e;
    }
  }

  private async fill(tx: IDBTransaction, record: SaveRecord, newPicture: boolean, bytes: Uint8Array | null): Promise<void> {
    const saves = tx.objectStore(SAVES);
    const pictures = tx.objectStore(PICTURES);
    const keys = (await request(saves.getAllKeys())).map(Number);
    const key = (keys.length > 0 ? Math.max(...keys) : 0) + 1;
    let pictureKey = newPicture ? null : this.pictureKey;
    if (newPicture && bytes) {
      pictureKey = key;
      pictures.put({ bytes }, key);
    }
    saves.put({ ...record, picture: pictureKey }, key);
    // The newest KEEP restorable saves stay (the new one among them); aside ones always stay.
    const [all, records] = await Promise.all([request(saves.getAllKeys()), request(saves.getAll())]);
    const slots = all.map((k, i) => ({ k: Number(k), r: records[i] as SaveRecord | undefined }));
    const restorable = slots.filter(({ r }) => r?.aside === undefined).sort((a, b) => b.k - a.k);
    const drop = new Set(restorable.slice(KEEP).map(({ k }) => k));
    const used = new Set<number>();
    for (const { k, r } of slots) {
      if (drop.has(k)) saves.delete(k);
      else if (typeof r?.picture === "number") used.add(r.picture);
    }
    await dropUnused(pictures, used);
    tx.addEventListener("complete", () => (this.pictureKey = pictureKey));
  }

  /** Drops pictures that no save refers to any more. */
  private async collect(db: IDBDatabase): Promise<void> {
    const tx = db.transaction([SAVES, PICTURES], "readwrite");
    const records = (await request(tx.objectStore(SAVES).getAll())) as SaveRecord[];
    const used = new Set(records.map((r) => r.picture).filter((p): p is number => typeof p === "number"));
    if (this.pictureKey !== null) used.add(this.pictureKey);
    await dropUnused(tx.objectStore(PICTURES), used);
    await done(tx);
  }
}

function describe(e: unknown): string {
  if (e instanceof DOMException && e.name === "QuotaExceededError") return "the browser's storage for this page is full";
  return e instanceof Error ? e.message : String(e);
}
