// Projects that are never lost: shortly after every change, and at once when the tab is hidden
// or closed, the document is written to IndexedDB, and it is read back when the page loads. The
// picture's bytes are written only when another picture came in; the rest (rig, keys, settings)
// is small. Each save is one transaction, so until it commits the previous save stands whole.
import type { Engine } from "./engine";

const DB_NAME = "skelanim";
const STORE = "project";
/** Wait this long after a change before saving, so a burst of edits is one write. */
const DELAY_MS = 300;

export interface Saved {
  state: string;
  picture: Uint8Array | null;
  label: string;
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

function openDb(): Promise<IDBDatabase> {
  const r = indexedDB.open(DB_NAME, 1);
  r.onupgradeneeded = () => r.result.createObjectStore(STORE);
  return request(r);
}

/** The last saved document, or null if there is none. */
export async function loadSaved(): Promise<Saved | null> {
  const db = await openDb();
  try {
    const tx = db.transaction(STORE, "readonly");
    const store = tx.objectStore(STORE);
    const [state, picture] = await Promise.all([request(store.get("state")), request(store.get("picture"))]);
    if (!state || typeof state.state !== "string") return null;
    const bytes = picture?.bytes instanceof Uint8Array ? picture.bytes : null;
    return { state: state.state, picture: bytes, label: String(state.label ?? "") };
  } finally {
    db.close();
  }
}

export class Autosave {
  private timer: number | null = null;
  private savedRevision = -1;
  private savedFrame = -1;
  private savedPicture = -1;
  private db: Promise<IDBDatabase> | null = null;
  private writing: Promise<void> = Promise.resolve();
  /** How long the last save took to prepare and hand over (ms), for the timing script. */
  lastSaveMs = 0;

  constructor(
    private readonly engine: Engine,
    private readonly label: () => string,
    private readonly fail: (message: string) => void,
  ) {
    const flush = () => {
      if (document.visibilityState === "hidden") this.flush();
    };
    document.addEventListener("visibilitychange", flush);
    window.addEventListener("pagehide", () => this.flush());
  }

  /** The document may have changed: save it soon. */
  schedule(): void {
    if (this.timer !== null) return;
    this.timer = window.setTimeout(() => {
      this.timer = null;
      this.flush();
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
    try {
      state = this.engine.projectState();
      if (serial !== this.savedPicture) picture = this.engine.pictureFile();
    } catch {
      return this.writing;
    }
    const newPicture = serial !== this.savedPicture;
    this.savedRevision = revision;
    this.savedFrame = frame;
    this.savedPicture = serial;
    const label = this.label();
    this.writing = this.writing.then(async () => {
      try {
        this.db ??= openDb();
        const db = await this.db;
        const tx = db.transaction(STORE, "readwrite");
        const store = tx.objectStore(STORE);
        if (newPicture) store.put({ bytes: picture ?? null }, "picture");
        store.put({ state, label, savedAt: Date.now() }, "state");
        await done(tx);
        // What is safely stored, for anyone watching (the browser tests wait on it).
        document.body.dataset.saved = `${revision}:${frame}`;
      } catch (e) {
        // Try again on the next change; the previous save is still whole.
        this.savedRevision = this.savedPicture = -1;
        this.fail(`Could not save your work in this browser: ${e instanceof Error ? e.message : String(e)}`);
      }
    });
    this.lastSaveMs = performance.now() - t0;
    return this.writing;
  }
}
